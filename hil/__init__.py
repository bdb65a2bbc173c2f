"""powertrain-hil: the bench (network, buses, clocks, runtimes, traces, results, CLI).

`hil` knows nothing of engines; what runs on the bench lives in `ecus` and is
found through the entry-point group ``powertrain_hil.vehicles``. From Python:
``hil.run(vehicle, cycle=...)`` and ``hil.table(vehicle)`` (:mod:`hil.api`, docs/api.md),
imported when first used, so ``import hil`` stays cheap.
"""

from hil import compiled as _compiled

__version__ = "0.1.0"

_compiled.check()  # a compiled build (tools/compile) must match its source

#: the Python API (hil.api), loaded at first use
API = ("run", "table")


def __getattr__(name: str):
    if name in API:
        from hil import api
        return getattr(api, name)
    raise AttributeError(f"module 'hil' has no attribute {name!r}")
