"""Where the project's data lives (the repository is installed in editable mode)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DBC_DEFAULT = ROOT / "dbc" / "powertrain.dbc"
CYCLES_DIR = ROOT / "cycles"
TARGETS = ROOT / "docs" / "targets.yaml"
DESIGN_TARGETS = ROOT / "docs" / "design_targets.yaml"
