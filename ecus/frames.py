"""The shapes of what an ECU exchanges with the bench, for annotations: ``{message: {signal: value}}``."""

from __future__ import annotations

#: an ECU's messages as it hands them over (message → signal → physical value)
Frames = dict[str, dict[str, float]]
#: a class's ``tx`` or ``rx`` table (message → the signal names it sends or reads)
Layout = dict[str, tuple[str, ...]]
