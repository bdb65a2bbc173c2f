"""What runs on the bench: the driver, the plant's ECUs, the HVSC strategies, the vehicles.

Nothing here imports ``hil``, ``can`` or ``cantools``: ECUs see only
``{message: {signal: value}}``.
"""
