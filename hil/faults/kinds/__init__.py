"""The shipped fault kinds, registered on import in the order they are listed: message kinds, signal
kinds, node kinds. A new kind is one more :func:`hil.faults.registry.register`-ed class."""

from hil.faults.kinds import message, signal, node  # noqa: F401, I001  (registers them, in this order)

__all__ = ["message", "signal", "node"]
