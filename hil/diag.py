"""The HVSC's ``DiagCode`` (in ``HVSC_Status``) spelled out, from the network alone.

``DiagCode`` is DTC-like: the fault class in the high byte (0x10 timeout,
0x20 e2e, 0x30 range, 0x40 plausibility, 0x50 lost_frames, 0x60
brake_override; and 0x0101, the electric HVSCs' no_propulsion_power), the input in the low byte: 1, 2, ... in the sorted order of
the messages the HVSC receives. ``hil`` cannot import ``ecus`` (the layering
wall), so this reproduces ``ecus.hvsc.monitor.diag_name``; the test suite
checks the two agree on every code.

Which messages the HVSC *receives* depends on the vehicle: each HVSC variant
indexes its own ``rx`` (a conventional car's DRIVER_Pedals, ECM_Limits,
ECM_Status), not every message whose DBC receivers include HVSC. Pass the
vehicle's HVSC ``rx`` names as ``inputs`` (see :func:`vehicle_inputs`) when
they are known; without them the DBC's list is used, which names the class
right but may name the wrong input.
"""

from __future__ import annotations

from collections.abc import Iterable

from hil.network import Network

HVSC = "HVSC"
CLASS_NAMES = {0x10: "timeout", 0x20: "e2e", 0x30: "range", 0x40: "plausibility", 0x50: "lost_frames",
               0x60: "brake_override"}
DIAG_BRAKE_OVERRIDE = 0x60 << 8
#: the electric HVSCs' own code (``ecus.hvsc.electric.DIAG_NO_PROPULSION_POWER``): the battery allows
#: no propulsion. Outside the input monitor's scheme (``ecus.hvsc.monitor.diag_name`` calls it
#: ``0x1 <first input>``)
NO_PROPULSION_POWER = 0x0101


def dbc_inputs(network: Network, node: str = HVSC) -> list[str]:
    """The messages of the DBC with ``node`` among their receivers, sorted by name."""
    return sorted(m.name for m in network.by_name.values() if node in m.receivers)


def vehicle_inputs(vehicle, cycle, node: str = HVSC) -> list[str] | None:
    """The messages ``node`` of ``vehicle`` receives (its ECU's ``rx``), sorted; None without such an ECU."""
    ecu = next((e for e in vehicle.build_ecus(cycle) if e.node == node), None)
    return None if ecu is None else sorted(ecu.rx)


def diag_name(network: Network, code: int, inputs: Iterable[str] | None = None) -> str:
    """``0x1003`` → ``"timeout ECM_Status"``; ``inputs``: the HVSC's received messages (default: the DBC's)."""
    code = int(code)
    if code == 0:
        return "none"
    if code == DIAG_BRAKE_OVERRIDE:
        return "brake_override"
    if code == NO_PROPULSION_POWER:
        return "no_propulsion_power"
    names = sorted(inputs) if inputs is not None else dbc_inputs(network)
    cls, index = code >> 8, code & 0xFF
    target = names[index - 1] if 0 < index <= len(names) else f"input {index}"
    return f"{CLASS_NAMES.get(cls, hex(cls))} {target}"
