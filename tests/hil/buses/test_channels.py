"""Channel strings as can.Bus keyword arguments: udp_multicast GROUP:PORT, and when two sides are one bus."""

import pytest

from hil.buses.channels import bus_kwargs, same_bus
from hil.errors import HilError


@pytest.mark.parametrize("interface,channel,expected", [
    ("udp_multicast", "239.74.163.2", {"channel": "239.74.163.2"}),
    ("udp_multicast", "239.74.163.3:43114", {"channel": "239.74.163.3", "port": 43114}),
    ("udp_multicast", "[ff15::7079]:43115", {"channel": "ff15::7079", "port": 43115}),
    ("udp_multicast", "ff15::7079", {"channel": "ff15::7079"}),
    ("socketcan", "vcan0", {"channel": "vcan0"}),
    ("virtual", "a:1", {"channel": "a:1"}),
])
def test_bus_kwargs(interface, channel, expected):
    assert bus_kwargs(interface, channel) == expected


@pytest.mark.parametrize("channel", ["239.74.163.3:", "239.74.163.3:x", "239.74.163.3:0", "239.74.163.3:70000"])
def test_a_bad_port_is_one_clear_error(channel):
    with pytest.raises(HilError, match="expected GROUP:PORT with a port 1-65535"):
        bus_kwargs("udp_multicast", channel)


def test_udp_multicast_groups_on_one_port_are_one_bus():
    assert same_bus("udp_multicast", "239.74.163.2", "udp_multicast", "239.74.163.3")
    assert same_bus("udp_multicast", "239.74.163.2", "udp_multicast", "239.74.163.3:43113")
    assert not same_bus("udp_multicast", "239.74.163.2", "udp_multicast", "239.74.163.2:43114")
    assert same_bus("socketcan", "vcan0", "socketcan", "vcan0")
    assert not same_bus("socketcan", "vcan0", "socketcan", "vcan1")
    assert not same_bus("socketcan", "vcan0", "udp_multicast", "vcan0")
