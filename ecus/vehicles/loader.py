"""Vehicle files: YAML → frozen parameter dataclasses, validated on load.

Unknown keys, missing keys, wrong types, non-finite floats and out-of-range values are
``VehicleFileError`` (a ``ValueError``) naming the file, the key path and
what was expected. ``--set key.path=value`` overrides are applied to the
YAML before validation and must name a key of the schema.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import math
import sys
import types
import typing
from collections.abc import Mapping
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path
from typing import Any

import yaml


class VehicleFileError(ValueError):
    """Bad vehicle data; the message is ready for the user."""


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _unwrap_optional(tp: Any) -> tuple[Any, bool]:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _type_name(tp: Any) -> str:
    if typing.get_origin(tp) is tuple:
        return f"a list of {_type_name(typing.get_args(tp)[0])}"
    return "a mapping" if _is_dataclass_type(tp) else getattr(tp, "__name__", str(tp))


@functools.cache
def field_types(cls: type) -> dict[str, Any]:
    """The annotated types of a parameter dataclass, as ``typing.get_type_hints``. A class compiled by mypyc
    (``tools/compile``) keeps only bare classes in its annotations (``tuple`` for ``tuple[float, ...]``), so
    its annotations are read from the module's source beside the extension, in the module's namespace."""
    module = sys.modules[cls.__module__]
    compiled = getattr(module, "__file__", None)
    if compiled is None or not compiled.endswith(tuple(EXTENSION_SUFFIXES)):
        return typing.get_type_hints(cls)
    package = Path(sys.modules[cls.__module__.partition(".")[0]].__file__ or "").parent  # never compiled
    source = package.parent.joinpath(*cls.__module__.split(".")).with_suffix(".py")
    node = next(n for n in ast.parse(source.read_text()).body
                if isinstance(n, ast.ClassDef) and n.name == cls.__name__)
    return {st.target.id: eval(ast.unparse(st.annotation), vars(module))  # noqa: S307 (our own source)
            for st in node.body if isinstance(st, ast.AnnAssign) and isinstance(st.target, ast.Name)}


def _convert(tp: Any, value: Any, key: str) -> Any:
    tp, optional = _unwrap_optional(tp)
    if value is None and optional:
        return None
    if _is_dataclass_type(tp):
        if not isinstance(value, Mapping):
            raise VehicleFileError(f"{key}: expected a mapping, got {value!r}")
        return build(tp, value, key)
    if tp is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):  # YAML's .nan and .inf: no parameter is either
            raise VehicleFileError(f"{key}: expected a finite number, got {value!r}")
        return float(value)
    if typing.get_origin(tp) is tuple and typing.get_args(tp)[1:] == (Ellipsis,):
        if not isinstance(value, list):
            raise VehicleFileError(f"{key}: expected a list, got {value!r}")
        return tuple(_convert(typing.get_args(tp)[0], x, f"{key}[{i}]") for i, x in enumerate(value))
    if tp in (int, bool, str) and type(value) is tp:
        return value
    raise VehicleFileError(f"{key}: expected {_type_name(tp)}, got {value!r}")


def build(cls: type, data: Mapping[str, Any], prefix: str = "") -> Any:
    """Instantiate dataclass ``cls`` from ``data``, checking keys, types and ranges."""
    hints = field_types(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    dot = f"{prefix}." if prefix else ""
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise VehicleFileError(f"unknown key {dot}{unknown[0]!s} (expected one of: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        if name in data:
            kwargs[name] = _convert(hints[name], data[name], f"{dot}{name}")
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise VehicleFileError(f"missing key {dot}{name} ({_type_name(_unwrap_optional(hints[name])[0])})")
    try:
        return cls(**kwargs)
    except ValueError as exc:
        if isinstance(exc, VehicleFileError):
            raise
        raise VehicleFileError(f"{dot}{exc}") from None


def _check_path(cls: type, path: list[str], full: str) -> None:
    hints = field_types(cls)
    head, rest = path[0], path[1:]
    if head not in hints:
        raise VehicleFileError(f"--set {full}: unknown key {head!r} (expected one of: {', '.join(hints)})")
    tp, _ = _unwrap_optional(hints[head])
    if rest:
        if not _is_dataclass_type(tp):
            raise VehicleFileError(f"--set {full}: {head!r} is a value, not a section")
        _check_path(tp, rest, full)
    elif _is_dataclass_type(tp):
        raise VehicleFileError(f"--set {full}: {head!r} is a section; name one of its keys")


def apply_overrides(cls: type, data: dict, overrides: Mapping[str, Any]) -> dict:
    """A copy of ``data`` with each ``key.path`` set, after checking the path against ``cls``."""
    out = yaml.safe_load(yaml.safe_dump(data))  # deep copy of plain data
    for key, value in overrides.items():
        path = key.split(".")
        _check_path(cls, path, key)
        node = out
        for part in path[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise VehicleFileError(f"--set {key}: {part!r} is not a section in the file")
        node[path[-1]] = value
    return out


def load_file(cls: type, path: Path, overrides: Mapping[str, Any] | None = None) -> Any:
    """Read ``path`` and build ``cls`` from it; every error names the file."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise VehicleFileError(f"{path}: cannot read vehicle file: {exc}") from None
    if not isinstance(data, dict):
        raise VehicleFileError(f"{path}: expected a mapping at the top level")
    try:
        return build(cls, apply_overrides(cls, data, overrides or {}))
    except VehicleFileError as exc:
        raise VehicleFileError(f"{path}: {exc}") from None
