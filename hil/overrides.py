"""``--set key.path=value`` parsing. What the keys mean is the vehicle loader's business."""

from __future__ import annotations

import yaml

from hil.errors import HilError


def parse_overrides(items: list[str] | None) -> dict[str, object]:
    """``["glider.mass_kg=1600"] -> {"glider.mass_kg": 1600}``; values are YAML scalars."""
    out: dict[str, object] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key or not raw.strip():
            raise HilError(f"--set {item!r}: expected key.path=value")
        try:
            out[key] = yaml.safe_load(raw)
        except yaml.YAMLError:
            out[key] = raw
    return out
