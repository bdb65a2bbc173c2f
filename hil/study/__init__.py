"""The study application on the bench: tables, validation, targets, report, sweeps."""
