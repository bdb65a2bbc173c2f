"""hil.faults.scenario: YAML scenario files and the CLI's list of faults."""

from __future__ import annotations

import pytest

from hil.faults import FaultSpecError, fault_specs, load_scenario


def test_mappings_and_strings_become_specs(network, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("description: two\nfaults:\n  - drop:ECM_Status@1s\n"
                    "  - {kind: delay, target: ECM_Status, at: 2s, for: 1s, by: 50ms}\n")
    assert [str(s) for s in load_scenario(path, network)] == ["drop:ECM_Status@1s", "delay:ECM_Status@2s+1s,by=50ms"]
    specs = fault_specs(["busoff:ECM@3s"], [path], network)
    assert [s.kind for s in specs] == ["busoff", "drop", "delay"]


@pytest.mark.parametrize("text,expected", [
    ("faults: []\nfoo: 1\n", "unknown key 'foo' (expected faults, description)"),
    ("faults: 3\n", "expected a mapping with a list 'faults'"),
    ("faults:\n  - {kind: drop}\n", "faults[0]: expected a spec string or a mapping with kind, target, at"),
    ("faults:\n  - drop:ECM_Status@1s\n  - drop:Nope@1s\n", "faults[1]: fault 'drop:Nope@1s': unknown message 'Nope'"),
])
def test_errors_name_the_file_and_the_entry(network, tmp_path, text, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(FaultSpecError) as err:
        load_scenario(path, network)
    assert str(err.value).startswith(f"{path}: ") and expected in str(err.value)
