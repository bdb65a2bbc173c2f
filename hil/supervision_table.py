"""docs/supervision.md: each plant ECU of the shipped vehicles, the commands it supervises, their
timeouts (from the DBC) and its reaction, built from the ECUs themselves (``tools/supervision-table``)."""

from __future__ import annotations

from collections import defaultdict

from hil.cycles import load_cycle
from hil.network import TIMEOUT_ATTRIBUTE, TIMEOUT_CYCLES, Network
from hil.paths import DBC_DEFAULT
from hil.supervision import RESYNC_FRAMES
from hil.vehicles import load_vehicle, vehicle_names

#: plant nodes that act on no command of the shipped network, and why their table row says so
NO_COMMAND = {
    "TCM": "none: it picks its own gear from its shift schedule (no gear command on this network)",
    "BMS": "none: there is no contactor command on this network; the contactors stay as they are",
}

INTRO = f"""# Command supervision

Generated from the plant ECUs of the shipped vehicles by `tools/supervision-table`; a test checks
it is current. A plant ECU acts on a command only while it is **fresh and valid**
(`hil/supervision.py`):

- valid: the frame has the right length and CRC, its alive counter steps, and every value is
  within its signal's DBC minimum and maximum;
- fresh: the last valid frame is younger than the message's timeout: the smallest
  `{TIMEOUT_ATTRIBUTE}` (ms) of its signals, else {TIMEOUT_CYCLES} cycle times;
- after a loss, {RESYNC_FRAMES} valid frames in a row, counters stepping by one, before the ECU acts
  on the command again.

Otherwise the ECU reads its reaction's values instead of the frame's (signals not named hold their
last valid value), and the run's `dut` block lists the episode (docs/results.md). The bench's own
HVSC never trips a reaction in the study's runs.
"""


def rows(network: Network | None = None) -> list[tuple[str, str, str, str, str, str]]:
    """``(node, ECU class, command, timeout, reaction, vehicles)``, one per distinct reaction."""
    network = network or Network.from_file(DBC_DEFAULT)
    cycle = load_cycle("udds")
    seen: dict[tuple[str, str, str, str, str], list[str]] = defaultdict(list)
    for name in vehicle_names():
        for ecu in load_vehicle(name).build_ecus(cycle):
            for message, reaction in (getattr(ecu, "command_reactions", None) or {}).items():
                m = network.message(message)
                timeout = f"{m.timeout_ns / 1e6:g} ms" if m.timeout_ns else "—"
                detail = "; ".join(rule.describe(sig, m.signal_info[sig].unit) for sig, rule in reaction.signals.items())
                held = [s for s in m.signals if s not in reaction.signals and s in ecu.rx.get(message, ())]
                if held:
                    detail += f"; {', '.join(held)} hold"
                seen[(ecu.node, type(ecu).__name__, message, timeout, f"{reaction.summary} ({detail})")].append(name)
    return [(*key, ", ".join(names)) for key, names in sorted(seen.items())]


def markdown() -> str:
    lines = [INTRO, "| node | ECU | command | timeout | reaction while not fresh and valid | vehicles |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {node} | `{cls}` | `{msg}` | {timeout} | {reaction} | {vehicles} |"
              for node, cls, msg, timeout, reaction, vehicles in rows()]
    lines += [f"| {node} | | — | — | {why} | |" for node, why in NO_COMMAND.items()]
    return "\n".join(lines) + "\n"
