"""Supervisory control strategies (the device under test)."""
