"""Put on ``PYTHONPATH`` by ``tests/test_vcan_guest.py`` for the QEMU guest only: asammdf is not importable.

python-can's ``can.io`` imports ``can.io.mf4``, which imports asammdf (and through it pandas) whenever
it is installed. Under the guest's emulation that is about 20 s of every Python start that imports
``can`` (docs/vcan-guest.md). The socketcan tests write no MF4 log; MF4 is tested on the host
(tests/hil/traces). With this module first on the path, ``import asammdf`` fails as if it were not
installed, and python-can leaves MF4 out.
"""

raise ImportError("asammdf is blocked in the QEMU guest (tests/socketcan/without_asammdf)")
