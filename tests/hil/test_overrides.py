"""``--set key.path=value``: values are YAML scalars, with the exponent floats of YAML 1.2 and Python."""

import math

import pytest

from hil.errors import HilError
from hil.overrides import load_yaml, parse_overrides


@pytest.mark.parametrize("text,value", [
    ("9e-3", 0.009), ("1.6e3", 1600.0), ("1.6e+3", 1600.0), ("-2.5E-1", -0.25), ("+1e0", 1.0), (".5e1", 5.0),
    ("1_000.5e-3", 1.0005), ("0.009", 0.009), ("1600", 1600), ("0x10", 16), ("E10", "E10"), ("e3", "e3"),
    ("1e", "1e"), ("true", True), ("lookup", "lookup"),
])
def test_values_are_yaml_scalars_and_exponents_need_no_dot_nor_sign(text, value):
    [got] = parse_overrides([f"glider.crr={text}"]).values()
    assert got == value and type(got) is type(value)


def test_non_finite_values_are_left_to_the_schema_to_refuse():
    got = parse_overrides(["a=.nan", "b=.inf", "c=1e400", "d=nan"])
    assert math.isnan(got["a"]) and got["b"] == got["c"] == math.inf and got["d"] == "nan"


def test_yaml_files_read_exponents_the_same_way():
    assert load_yaml("vary:\n  glider.crr: [9e-3, 1.0e-2, 8E-3]\n") == {"vary": {"glider.crr": [0.009, 0.01, 0.008]}}


def test_an_item_without_a_value():
    with pytest.raises(HilError, match="expected key.path=value"):
        parse_overrides(["glider.crr="])
