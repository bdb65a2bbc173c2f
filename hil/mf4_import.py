"""python-can's MF4 support, loaded when an MF4 trace is used rather than at ``import can``.

python-can imports asammdf (and with it pandas) at ``import can`` whenever it is installed, for its
``MF4Reader`` and ``MF4Writer``: 0.43 s of CPU in every ``hil`` process on the host (20 s under QEMU's
software emulation), whatever the command. the ``hil`` command imports python-can through
:func:`import_can_without_asammdf`, which makes python-can take asammdf for missing; the MF4 paths
(``hil.traces``) call :func:`load_mf4` first, which imports python-can's MF4 module again, with
asammdf. A program that imports python-can itself (a pytest session with the plugin) is left alone.
This module imports nothing of python-can at its own import.
"""

from __future__ import annotations

import importlib
import importlib.abc
import sys

_held_back = False


class _WithholdAsammdf(importlib.abc.MetaPathFinder):
    """A finder that answers every ``asammdf`` import with ModuleNotFoundError (python-can catches it)."""

    def find_spec(self, fullname, path, target=None):
        global _held_back
        if fullname.partition(".")[0] == "asammdf":
            _held_back = True
            raise ModuleNotFoundError(f"{fullname} held back while python-can is imported", name=fullname)
        return None


def import_can_without_asammdf() -> None:
    """Import python-can with asammdf held back, unless it is imported already. Only python-can's own
    import is affected: ``import asammdf`` works as usual afterwards."""
    if "can" in sys.modules:
        return
    finder = _WithholdAsammdf()
    sys.meta_path.insert(0, finder)
    try:
        import can  # noqa: F401
    finally:
        sys.meta_path.remove(finder)


def load_mf4() -> None:
    """Give python-can its MF4 reader and writer if :func:`import_can_without_asammdf` held asammdf
    back: ``can.io.mf4`` is executed again, now with asammdf. Its classes' methods read the module's
    globals, so python-can's suffix tables, which hold the classes of the first import, work too.
    Without asammdf installed nothing changes (python-can's MF4 classes say it is missing)."""
    global _held_back
    if not _held_back:
        return
    _held_back = False
    mf4 = sys.modules.get("can.io.mf4")
    if mf4 is not None and getattr(mf4, "asammdf", None) is None:
        importlib.reload(mf4)
