"""Opening a python-can bus for a node: ``connect(node, rx_ids)``, the one door every real-time
runtime, ``hil ecu``, ``hil monitor`` and ``hil gateway`` go through."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import can

from hil.buses.channels import bus_kwargs
from hil.errors import HilError
from hil.own_frames import SentLog, log_sends


#: interfaces whose acceptance filters run in the kernel or hardware. Elsewhere python-can filters in
#: software, and ``recv(0)`` then returns None at the first rejected frame even with more waiting,
#: so those buses are opened unfiltered and the host ignores what it does not receive.
KERNEL_FILTERS = {"socketcan"}


def python_can_connect(interface: str, channel: str, sent: SentLog | None = None,
                       options: Mapping[str, Any] | None = None):
    """``connect(node, rx_ids)`` opening ``can.Bus(interface, channel, **options)``, filtered where the
    kernel filters; with ``sent``, each bus notes there every frame it sends
    (:func:`hil.own_frames.log_sends`). ``options``: python-can's other keyword arguments (``bitrate``,
    ``fd``, an interface's own settings)."""
    if interface not in can.interfaces.VALID_INTERFACES:
        raise HilError(f"unknown bus {interface!r}: expected a python-can interface "
                       f"({', '.join(sorted(can.interfaces.VALID_INTERFACES))})")

    kwargs = {**bus_kwargs(interface, channel), **(options or {})}

    def connect(node: str, rx_ids):
        filters = None if rx_ids is None or interface not in KERNEL_FILTERS else [
            {"can_id": i, "can_mask": 0x1FFFFFFF if i > 0x7FF else 0x7FF, "extended": i > 0x7FF} for i in sorted(rx_ids)]
        try:
            bus = can.Bus(interface=interface, can_filters=filters, **kwargs)
        except (can.CanError, OSError, ValueError, ImportError) as exc:
            raise HilError(f"cannot open bus {interface}:{channel} for {node}: {exc}") from None
        return bus if sent is None else log_sends(bus, sent)
    return connect
