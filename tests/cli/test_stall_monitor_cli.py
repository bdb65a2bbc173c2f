"""`--no-stall-monitor` and the verdict on deadline misses: unexplained ones fail, explained ones pass."""

import pytest

from hil.cli.ecu import unexplained_misses_status
from hil.pytest_plugin import realtime_verdict


def test_no_stall_monitor_is_a_real_time_option(hil):
    result = hil("run", "glider", "--cycle", "udds", "--no-stall-monitor")
    assert result.code == 2 and "Traceback" not in result.err
    assert result.err.strip() == "hil: error: --no-stall-monitor needs --realtime: lockstep has no deadlines to miss"


@pytest.mark.parametrize("command", [["run"], ["ecu"]])
def test_help_says_misses_then_count_as_unexplained(hil, command):
    result = hil(*command, "--help")
    assert result.code == 0 and "--no-stall-monitor" in result.out
    assert "unexplained" in " ".join(result.out.split())


EXPLAINED = {"deadline_misses": 3, "deadline_misses_unexplained": 0, "stall_monitor": "2 canaries",
             "deadline_misses_explained": [{"stall": {"cpu": 0, "t_s": 17.453, "ms": 8.7}, "misses": 3,
                                            "nodes": ["ECM", "HVSC"], "late_max_ms": 8.9}]}


def test_explained_misses_pass_and_unexplained_ones_fail(capsys):
    assert unexplained_misses_status(EXPLAINED) == 0 and capsys.readouterr().err == ""
    assert unexplained_misses_status({**EXPLAINED, "deadline_misses_unexplained": 1}) == 1
    [line] = capsys.readouterr().err.splitlines()
    assert line.startswith("hil: error: 1 deadline miss(es) no machine stall explains (2 explained")


def test_the_plugin_reports_explained_misses_with_their_stalls_and_fails_on_the_others():
    assert realtime_verdict({"deadline_misses": 0}) is None
    failed, text = realtime_verdict(EXPLAINED)
    assert not failed and "3 miss(es) of ECM, HVSC, up to 8.9 ms late: stall of cpu0 at 17.453 s, 8.7 ms" in text
    assert realtime_verdict({**EXPLAINED, "deadline_misses_unexplained": 2})[0]
