"""hil.faults.injector: node kinds before message kinds, in spec order; a taken frame ends the walk."""

from __future__ import annotations

TICKS = range(5, 15)


def _sent(w, node="ECM", name="ECM_Status"):
    for k in TICKS:
        w.send(node, name, k)
    return [(t // 10_000_000, m.arbitration_id) for t, m in w.frames]


def test_a_frame_taken_by_a_node_fault_reaches_no_message_fault(wire):
    w = wire("busoff:ECM@0.08s+0.03s", "duplicate:ECM_Status@0s")
    sent = _sent(w)
    assert [k for k, _ in sent] == [5, 5, 6, 6, 7, 7, 11, 11, 12, 12, 13, 13, 14, 14]
    assert [f.frames_affected for f in w.injector.faults] == [3, 7]


def test_message_faults_apply_in_spec_order_until_one_takes_the_frame(wire):
    w = wire("duplicate:ECM_Status@0.07s+0.03s", "drop:ECM_Status@0.08s+0.01s")
    sent = _sent(w)
    assert [k for k, _ in sent] == [5, 6, 7, 7, 9, 9, 10, 11, 12, 13, 14]
    assert [f.frames_affected for f in w.injector.faults] == [3, 1]


def test_a_delay_holds_frames_and_flushes_them_when_its_window_closes(wire):
    w = wire("delay:ECM_Status@0.07s+0.02s,by=50ms")
    sent = _sent(w)
    assert [k for k, _ in sent] == [5, 6, 9, 9, 9, 10, 11, 12, 13, 14]


def test_frames_a_delay_still_holds_at_the_end_are_lost(wire):
    w = wire("delay:ECM_Status@0.12s,by=50ms")
    assert [k for k, _ in _sent(w)] == [5, 6, 7, 8, 9, 10, 11]
    assert len(w.injector.faults[0].held) == 3
    w.injector.finish()
    assert len(w.injector.faults[0].held) == 0


def test_other_frames_pass_untouched(wire):
    w, clean = wire("corrupt:DRIVER_Pedals@0s"), wire()
    _sent(w), _sent(clean)
    assert [bytes(m.data) for _, m in w.frames] == [bytes(m.data) for _, m in clean.frames]
    assert w.injector.faults[0].frames_affected == 0
