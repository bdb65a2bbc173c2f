"""Runtimes decide how time passes and how frames travel; ECUs are the same in all."""
