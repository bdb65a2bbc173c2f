"""Test automation: the cycle-following driver."""
