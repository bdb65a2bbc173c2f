"""``--set key.path=value`` parsing. What the keys mean is the vehicle loader's business.

Values are YAML scalars, read as YAML 1.2 and Python read numbers: PyYAML's YAML 1.1 takes ``9e-3`` and
``1.6e3`` for strings (its floats need a dot and a signed exponent, ``1.6e+3``); here they are floats.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from hil.errors import HilError

_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also resolves exponent floats without a dot or a sign (``9e-3``)."""


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, list("-+0123456789."))


def load_yaml(text: str) -> Any:
    """``yaml.safe_load`` with exponent floats (``9e-3``, ``1.6e3``): for files of ``--set``-like values."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader)


def parse_overrides(items: list[str] | None) -> dict[str, object]:
    """``["glider.mass_kg=1600"] -> {"glider.mass_kg": 1600}``; values are YAML scalars (:func:`load_yaml`)."""
    out: dict[str, object] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key or not raw.strip():
            raise HilError(f"--set {item!r}: expected key.path=value")
        try:
            out[key] = load_yaml(raw)
        except yaml.YAMLError:
            out[key] = raw
    return out
