"""YAML scenario files (``faults:`` a list of specs or mappings) and the CLI's list of faults."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import yaml

from hil.faults.spec import FaultSpec, FaultSpecError, parse_fault
from hil.network import Network


def load_scenario(path: str | Path, network: Network) -> list[FaultSpec]:
    """The faults of a YAML scenario file (``faults:`` specs or mappings); errors name the file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise FaultSpecError(f"{path}: cannot read scenario file: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("faults"), list):
        raise FaultSpecError(f"{path}: expected a mapping with a list 'faults'")
    unknown = sorted(set(data) - {"faults", "description"})
    if unknown:
        raise FaultSpecError(f"{path}: unknown key {unknown[0]!r} (expected faults, description)")
    specs = []
    for i, item in enumerate(data["faults"]):
        try:
            specs.append(parse_fault(_spec_text(item), network))
        except FaultSpecError as exc:
            raise FaultSpecError(f"{path}: faults[{i}]: {exc}") from None
    return specs


def _spec_text(item: object) -> str:
    """A mapping ``{kind, target, at, for, ...options}`` as a spec string."""
    if isinstance(item, str):
        return item
    if not isinstance(item, dict) or not {"kind", "target", "at"} <= set(item):
        raise FaultSpecError(f"expected a spec string or a mapping with kind, target, at; got {item!r}")
    rest = {k: v for k, v in item.items() if k not in ("kind", "target", "at", "for")}
    dur = f"+{item['for']}" if "for" in item else ""
    return f"{item['kind']}:{item['target']}@{item['at']}{dur}" + "".join(f",{k}={v}" for k, v in rest.items())


def fault_specs(texts: Iterable[str], scenarios: Iterable[str | Path], network: Network) -> list[FaultSpec]:
    """``--fault`` specs and ``--scenario`` files, parsed and checked, in that order."""
    specs = [parse_fault(t, network) for t in texts]
    for path in scenarios:
        specs += load_scenario(path, network)
    return specs
