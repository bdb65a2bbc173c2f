"""Runtimes: one tick loop (``loop.Run``) over a transport that decides how time passes and how values
travel (``lockstep``, ``direct``, ``realtime``); ECUs are the same in all."""
