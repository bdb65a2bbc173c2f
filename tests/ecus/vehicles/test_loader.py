"""Vehicle files: validation on load and --set overrides."""

import pytest

from ecus.vehicles import catalog
from ecus.vehicles.loader import VehicleFileError, apply_overrides, build, load_file
from ecus.vehicles.params import VehicleParams


def test_glider_file_loads_into_dataclasses():
    p = catalog.params("glider")
    assert p.glider.mass_kg == 1500.0 and p.driver.kp == 250.0 and p.ideal_drive.max_force_n > 0


def test_every_shipped_vehicle_loads():
    for name in catalog.names():
        assert catalog.load(name).name == name


@pytest.mark.parametrize("overrides,match", [
    ({"glider.mas_kg": 1.0}, r"--set glider.mas_kg: unknown key 'mas_kg'"),
    ({"glider": 1.0}, r"'glider' is a section"),
    ({"glider.mass_kg.x": 1.0}, r"'mass_kg' is a value"),
    ({"glider.mass_kg": "heavy"}, r"glider.mass_kg: expected float, got 'heavy'"),
    ({"glider.mass_kg": -5}, r"glider.mass_kg: expected a value > 0, got -5"),
    ({"driver.kp": True}, r"driver.kp: expected float, got True"),
])
def test_bad_overrides_name_the_key(overrides, match):
    with pytest.raises(VehicleFileError, match=match):
        catalog.params("glider", overrides)


def test_override_is_applied_and_file_untouched():
    assert catalog.params("glider", {"glider.mass_kg": 1600}).glider.mass_kg == 1600.0
    assert catalog.params("glider").glider.mass_kg == 1500.0


def test_unknown_and_missing_keys_in_a_file(tmp_path):
    path = tmp_path / "v.yaml"
    path.write_text("name: v\ndescription: d\narchitecture: glider\nglider: {mass_kg: 1}\nbogus: 1\n")
    with pytest.raises(VehicleFileError, match=r"v.yaml: unknown key bogus"):
        load_file(VehicleParams, path)
    path.write_text("name: v\ndescription: d\narchitecture: glider\nglider: {mass_kg: 1}\n")
    with pytest.raises(VehicleFileError, match=r"v.yaml: missing key glider.gvwr_kg \(float\)"):
        load_file(VehicleParams, path)
    path.write_text("- not a mapping\n")
    with pytest.raises(VehicleFileError, match="mapping at the top level"):
        load_file(VehicleParams, path)


def test_unknown_architecture():
    data = {"name": "x", "description": "", "architecture": "warp",
            "glider": {"mass_kg": 1, "gvwr_kg": 1, "cda_m2": 1, "crr": 0, "f_rot": 1, "wheel_radius_m": 1}}
    with pytest.raises(VehicleFileError, match="architecture: expected one of glider"):
        build(VehicleParams, data)


def test_apply_overrides_creates_optional_sections():
    out = apply_overrides(VehicleParams, {"name": "x"}, {"ideal_drive.max_force_n": 5})
    assert out["ideal_drive"] == {"max_force_n": 5}


def test_field_types_of_a_compiled_class_come_from_its_source(tmp_path, monkeypatch):
    """mypyc leaves bare classes in a compiled dataclass's annotations (``tuple`` for ``tuple[float, ...]``):
    the loader reads the types from the module's source beside the extension instead."""
    import dataclasses
    import importlib
    import sys

    from ecus.vehicles.loader import field_types

    package = tmp_path / "fakepkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "params.py").write_text(
        "from __future__ import annotations\nfrom dataclasses import dataclass\n\n\n"
        "@dataclass(frozen=True)\nclass P:\n    ratios: tuple[float, ...] = (1.0,)\n    limit: float | None = None\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("fakepkg.params")
    try:
        assert field_types(module.P) == {"ratios": tuple[float, ...], "limit": float | None}
        compiled = dataclasses.make_dataclass("P", [("ratios", tuple), ("limit", type)])  # as mypyc leaves them
        compiled.__module__ = "fakepkg.params"
        monkeypatch.setattr(module, "__file__", str(package / "params.cpython-311-x86_64-linux-gnu.so"))
        assert field_types(compiled) == {"ratios": tuple[float, ...], "limit": float | None}
    finally:
        for name in ("fakepkg.params", "fakepkg"):
            sys.modules.pop(name, None)
