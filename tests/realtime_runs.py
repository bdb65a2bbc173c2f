"""What the real-time tests share: a private network namespace for udp_multicast, and the bench's JSON
held to function, not to timing.

A real-time run exits 1 when a deadline miss has no machine stall to explain it (the CLI's verdict,
``hil.runtime.stall_monitor``; tests/cli/test_stall_monitor_cli.py holds it). On this shared 2-core VM
such misses come now and then whatever the test does: TCM 6.3 ms late at 0.144 s in a burst of six
stalls (CI 2026-12-22); 4 unexplained misses in a 16 s udp_multicast run beside the other worker
(fresh clone, 2026-12-22). Timing is measured by benchmarks/, not asserted in tests, so a test about
what a run does accepts that exit 1, and fails if the unexplained misses pass 1 in 1000 activations
(the explained ones may be many: a 50 ms stall makes five ECUs miss five ticks each).
"""

from __future__ import annotations

import json
import shutil
import subprocess

#: a private network namespace, multicast on its own loopback (nothing leaves it)
NETNS = "ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec \"$@\""
MISS_LINE = "deadline miss(es) no machine stall explains"


def in_netns(*argv: str) -> list[str]:
    """The command line that runs ``argv`` in a private network namespace of its own (:data:`NETNS`)."""
    return ["unshare", "-n", "sh", "-c", NETNS, "sh", *argv]


def netns_available() -> bool:
    if shutil.which("unshare") is None:
        return False
    return subprocess.run(in_netns("true"), capture_output=True).returncode == 0


def run_in_netns(script: str, timeout_s: float, cwd=None) -> subprocess.CompletedProcess:
    """Run the shell ``script`` in a private network namespace; its exit code and text output."""
    return subprocess.run(in_netns("sh", "-c", script), cwd=cwd, capture_output=True, text=True, timeout=timeout_s)


def bench_json(proc: subprocess.CompletedProcess, context: str = "") -> dict:
    """The bench's JSON from a finished ``hil run --realtime --json``: exit 0, or exit 1 with the CLI's
    miss line, no Traceback, and at most 1 unexplained miss in 1000 activations. ``context`` goes into a
    failure's message, with the run's misses and stalls."""
    def why() -> str:  # an assert's message is built only when it fails
        return proc.stderr + context + misses_summary(proc.stdout)
    assert proc.returncode in (0, 1) and "Traceback" not in proc.stderr, why()
    assert proc.returncode == 0 or MISS_LINE in proc.stderr, why()
    result = json.loads(proc.stdout)
    timing = result["timing"]
    unexplained = timing.get("deadline_misses_unexplained", timing["deadline_misses"])
    assert unexplained <= timing["activations"] / 1000, why()
    return result


def misses_summary(stdout: str) -> str:
    """The run's deadline misses and stalls, for a failure's message."""
    try:
        timing = json.loads(stdout)["timing"]
    except (ValueError, KeyError, TypeError):
        return stdout[-2000:]
    return json.dumps({k: timing.get(k) for k in ("deadline_miss_list", "deadline_misses_explained", "stalls")})
