"""powertrain-hil: the bench (network, buses, clocks, runtimes, traces, results, CLI).

`hil` knows nothing of engines; what runs on the bench lives in `ecus` and is
found through the entry-point group ``powertrain_hil.vehicles``.
"""

from hil import compiled as _compiled

__version__ = "0.1.0"

_compiled.check()  # a compiled build (tools/compile) must match its source
