"""Shared fixtures for the hil tests: the project DBC, its network and the test fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.dbc import load_dbc
from hil.network import Network

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def dbc_path() -> Path:
    return ROOT / "dbc" / "powertrain.dbc"


@pytest.fixture(scope="session")
def fixtures_dir() -> Path:
    return ROOT / "tests" / "files" / "dbc"


@pytest.fixture(scope="session")
def network(dbc_path) -> Network:
    return Network.from_file(dbc_path)


@pytest.fixture(scope="session")
def db(dbc_path):
    """The DBC as cantools reads it (loaded strictly by hil.dbc): an oracle independent of hil.network."""
    return load_dbc(dbc_path)
