"""The timing block of real-time runs: jitter per message, deadline misses judged per ECU period."""

from hil.runtime.realtime_timing import TimingRecorder


def test_a_miss_is_judged_against_the_ecus_own_period():
    rec = TimingRecorder()
    rec.activation("HVSC", 1_000_000, 10_000_000, 5_000_000)   # 1 ms late on a 10 ms ECU: fine
    rec.activation("BMS", 6_000_000, 100_000_000, 50_000_000)  # 6 ms late on a 100 ms ECU: fine
    rec.activation("ECM", 6_000_000, 20_000_000, 5_000_000)    # 6 ms late on a 10 ms ECU: a miss
    report = rec.report(frames_lost=0)
    assert report["deadline_misses"] == 1 and report["activations"] == 3
    [miss] = report["deadline_miss_list"]
    assert {k: miss[k] for k in ("t_s", "node", "late_ms")} == {"t_s": 0.02, "node": "ECM", "late_ms": 6.0}
    assert miss["cpu"] is None or miss["cpu"] >= 0  # the CPU it ran on, where the OS tells
    assert rec.misses[0].node == "ECM" and rec.misses[0].late_ns == 6_000_000


def test_jitter_is_the_period_error_of_each_send():
    rec = TimingRecorder()
    for t_ns in (0, 10_000_000, 20_500_000, 30_000_000):
        rec.sent("DRIVER_Pedals", 10_000_000, t_ns)
    m = rec.report(0)["messages"]["DRIVER_Pedals"]
    assert m["count"] == 4 and m["mean_period_ms"] == 10.0 and m["jitter_max_ms"] == 0.5
