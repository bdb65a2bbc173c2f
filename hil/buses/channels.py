"""A bus channel string as ``can.Bus`` keyword arguments.

``udp_multicast`` takes ``GROUP`` or ``GROUP:PORT`` (``[GROUP]:PORT`` for IPv6). On Linux a
socket bound to a port receives every group joined on that port in its network namespace
(``IP_MULTICAST_ALL``), so two separate udp_multicast buses need two ports, not just two groups.
Every other interface takes its channel as it is.
"""

from __future__ import annotations

import re

from hil.errors import HilError

UDP_MULTICAST = "udp_multicast"
#: the channel of a bus when none is given (hil run --realtime, hil ecu, hil monitor, hil gateway)
DEFAULT_CHANNELS = {"socketcan": "vcan0", "udp_multicast": "239.74.163.2"}
#: python-can's ``UdpMulticastBus`` default port
UDP_DEFAULT_PORT = 43113
_GROUP_PORT = re.compile(r"^(?:\[(?P<v6>[^\]]+)\]|(?P<v4>[0-9.]+)):(?P<port>[^:]*)$")


def bus_kwargs(interface: str, channel: str) -> dict:
    """``{"channel": ..., ["port": ...]}`` for ``can.Bus(interface=interface, **kwargs)``."""
    if interface != UDP_MULTICAST:
        return {"channel": channel}
    m = _GROUP_PORT.match(channel)
    if m is None:
        return {"channel": channel}
    port = m["port"]
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise HilError(f"udp_multicast channel {channel!r}: expected GROUP:PORT with a port 1-65535")
    return {"channel": m["v6"] or m["v4"], "port": int(port)}


def same_bus(interface_a: str, channel_a: str, interface_b: str, channel_b: str) -> bool:
    """Whether two (interface, channel) pairs reach each other's frames: the same channel, or for
    udp_multicast the same port (whatever the groups)."""
    if interface_a != interface_b:
        return False
    a, b = bus_kwargs(interface_a, channel_a), bus_kwargs(interface_b, channel_b)
    if interface_a == UDP_MULTICAST:
        return a.get("port", UDP_DEFAULT_PORT) == b.get("port", UDP_DEFAULT_PORT)
    return a == b
