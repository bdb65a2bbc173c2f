"""What the registry says about the kinds, for people: the ``--fault`` help, README's kinds sentence
and ``docs/faults.md`` (written by ``tools/fault-table``)."""

from __future__ import annotations

from hil.faults.registry import REGISTRY, TARGET_DOCS, Fault


def kind_names() -> str:
    """``drop delay ...``: every kind, in the registry's order (the ``--fault`` help)."""
    return " ".join(REGISTRY)


def kinds_sentence() -> str:
    """``\\`drop\\`, \\`delay\\` (\\`by=\\`), ...``: every kind with its options (README)."""
    return ", ".join(f"`{name}`" + _options_in_brackets(cls) for name, cls in REGISTRY.items())


def _options_in_brackets(cls: type[Fault]) -> str:
    return f" ({', '.join(f'`{o}=`' for o in cls.options)})" if cls.options else ""


def markdown() -> str:
    """docs/faults.md: the grammar, then one row per kind (kind, target, options, what it does)."""
    lines = ["# Fault kinds", "",
             "Generated from the registry (`hil/faults/kinds/`) by `tools/fault-table`; a test checks it is",
             "current. A spec is `KIND:TARGET@START[+DURATION][,key=value...]` (`hil run --fault`, a",
             "`--scenario` file, the pytest plugin's `faults`); times are seconds (`300`, `300s`) or",
             "milliseconds (`250ms`). Without a duration a `drop` takes one frame and every other fault",
             "lasts to the end of the run.", "",
             "With `--processes` each ECU process injects the specs that act at its own endpoint: a",
             "message or signal kind at the message's sender, a node kind at its node, `babble` at every",
             "node (the others lose arbitration to the flood); `hil ecu NODE --fault` takes those acting",
             "at NODE. `hil gateway` injects any spec on the frames it forwards between two buses, each",
             "frame as its DBC sender's.", "",
             "| kind | target | options | the bus carries, while active |", "|---|---|---|---|"]
    for name, cls in REGISTRY.items():
        aliases = "".join(f" (`{a}`)" for a in cls.aliases)
        options = "<br>".join(f"`{key}=`: {opt.doc}" for key, opt in cls.options.items()) or "—"
        lines.append(f"| `{name}`{aliases} | {TARGET_DOCS[cls.target]} | {options} | {cls.effect} |")
    lines += ["", "## Adding a kind", "",
              "One class in `hil/faults/kinds/` (its module imported by `hil/faults/kinds/__init__.py`):",
              "subclass `hil.faults.registry.Fault`, set `kind`, `target`, `options`, `effect`, implement",
              "`apply(frame)` (and `check`, `idle`, `release`, `offline` if it needs them) and decorate it",
              "with `@register`. Then `.venv/bin/python tools/fault-table` rewrites this file.", ""]
    return "\n".join(lines)
