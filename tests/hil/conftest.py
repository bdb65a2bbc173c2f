"""Shared fixtures for the hil tests: the project DBC, its network and the test fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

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
def db(network):
    """The cantools database behind ``network`` (loaded strictly by hil.dbc)."""
    return network.db
