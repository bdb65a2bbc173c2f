"""hil.buses.wire_timing: classical CAN frame lengths, arbitration, carry-over, load and overload."""

from __future__ import annotations

import random

import pytest

from hil.buses.wire_timing import BusTimingModel, frame_bits, frame_time_ns

TICK_NS = 10_000_000  # 10 ms
T8_NS = 270_000  # 8-byte standard frame, worst-case stuffing, 500 kbit/s


@pytest.mark.parametrize("dlc, extended, stuffing, bits", [
    (8, False, "none", 111), (8, False, "worst", 135),
    (8, True, "none", 131), (8, True, "worst", 160),
    (0, False, "none", 47), (0, False, "worst", 55),
    (0, True, "none", 67), (0, True, "worst", 80),
])
def test_frame_bits_known_values(dlc, extended, stuffing, bits):
    assert frame_bits(dlc, extended, stuffing) == bits


def test_frame_bits_default_is_worst_case_and_grows_by_byte():
    assert frame_bits(8, False) == 135
    assert [frame_bits(n, False, "none") for n in range(9)] == [47 + 8 * n for n in range(9)]


@pytest.mark.parametrize("args", [(9, False), (-1, False), (8, False, "actual")])
def test_frame_bits_rejects_bad_input(args):
    with pytest.raises(ValueError):
        frame_bits(*args)


def test_frame_time_at_500_kbit():
    assert frame_time_ns(8, False, 500_000) == T8_NS
    assert frame_time_ns(8, False, 500_000, "none") == 222_000
    assert frame_time_ns(8, True, 500_000) == 320_000
    assert frame_time_ns(8, False, 1_000_000) == 135_000
    assert frame_time_ns(0, False, 300_000, "none") == 156_667  # 47 bits, rounded up
    with pytest.raises(ValueError):
        frame_time_ns(8, False, 0)


def test_arbitration_by_id_when_ready_together():
    bus = BusTimingModel()
    ids = [0x300, 0x100, 0x7FF, 0x200]
    done = bus.schedule([(0, i, 8, False) for i in ids])
    order = sorted(range(len(ids)), key=lambda i: done[i])
    assert [ids[i] for i in order] == [0x100, 0x200, 0x300, 0x7FF]
    assert sorted(done) == [T8_NS, 2 * T8_NS, 3 * T8_NS, 4 * T8_NS]


def test_standard_beats_extended_on_same_base_id_and_base_id_decides():
    bus = BusTimingModel()
    ext = 0x004 << 18  # base id 0x004
    assert bus.schedule([(0, ext, 8, True), (0, 0x004, 8, False)]) == [T8_NS + 320_000, T8_NS]
    bus = BusTimingModel()  # base id 0x004 < 0x010 although 0x100000 > 0x010
    assert bus.schedule([(0, 0x010, 8, False), (0, ext, 8, True)]) == [320_000 + T8_NS, 320_000]


def test_non_preemptive_low_id_waits_for_running_frame():
    bus = BusTimingModel()
    done = bus.schedule([(0, 0x7FF, 8, False), (1_000, 0x001, 8, False)])
    assert done == [T8_NS, 2 * T8_NS]
    assert bus.latency(0x001).max_ns == 2 * T8_NS - 1_000


def test_idle_bus_sends_at_ready_time():
    bus = BusTimingModel()
    assert bus.schedule([(5_000_000, 0x100, 2, False)]) == [5_000_000 + frame_time_ns(2, False, 500_000)]
    assert bus.busy_ns == frame_time_ns(2, False, 500_000)


def test_carry_over_between_calls_with_priority():
    bus = BusTimingModel()
    first = bus.schedule([(0, 0x500 + i, 8, False) for i in range(5)], until_ns=1_000_000)
    # arbitrations at 0, 270, 540, 810 us are decided; the last ends after the tick
    assert first == [T8_NS, 2 * T8_NS, 3 * T8_NS, 4 * T8_NS, None]
    assert bus.backlog() == [(0, 0x504, 8, False)]
    assert bus.free_ns == 1_080_000
    second = bus.schedule([(1_000_000, 0x050, 8, False)], until_ns=2_000_000)
    assert second == [5 * T8_NS]  # waits for the running frame, then beats the older 0x504
    assert bus.backlog() == []
    assert bus.latency(0x504).max_ns == 6 * T8_NS
    assert bus.latency(0x050).max_ns == 5 * T8_NS - 1_000_000


def test_arbitration_at_the_horizon_waits_for_the_next_call():
    bus = BusTimingModel()
    assert bus.schedule([(0, 0x100, 8, False), (0, 0x700, 8, False)], until_ns=T8_NS) == [T8_NS, None]
    assert bus.schedule([(T8_NS, 0x001, 8, False)]) == [2 * T8_NS]  # ready as the bus frees: competes
    assert bus.latency(0x700).max_ns == 3 * T8_NS


def test_advance_returns_transmissions_in_bus_order():
    bus = BusTimingModel()
    seqs = bus.offer([(0, 0x200, 8, False), (0, 0x100, 8, False)])
    txs = bus.advance()
    assert [(t.seq, t.arbitration_id, t.start_ns, t.end_ns) for t in txs] == [
        (seqs[1], 0x100, 0, T8_NS), (seqs[0], 0x200, T8_NS, 2 * T8_NS)]
    assert txs[1].latency_ns == 2 * T8_NS


def test_frames_before_the_horizon_are_rejected():
    bus = BusTimingModel()
    bus.schedule([(0, 0x100, 8, False)], until_ns=TICK_NS)
    with pytest.raises(ValueError, match="horizon"):
        bus.offer([(TICK_NS - 1, 0x100, 8, False)])
    bus.offer([(TICK_NS, 0x100, 8, False)])
    with pytest.raises(ValueError, match="out of range"):
        bus.offer([(TICK_NS, 0x800, 8, False)])


def test_load_pct_and_latency_stats():
    bus = BusTimingModel()
    for k in range(10):
        bus.schedule([(k * TICK_NS, 0x100, 8, False), (k * TICK_NS, 0x200, 8, False)],
                     until_ns=(k + 1) * TICK_NS)
    assert bus.busy_ns == 20 * T8_NS
    assert bus.load_pct(10 * TICK_NS) == pytest.approx(5.4)
    stats = bus.latency(0x200)
    assert (stats.count, stats.max_ns, stats.mean_ns) == (10, 2 * T8_NS, 2 * T8_NS)
    assert bus.latency(0x123).count == 0
    with pytest.raises(ValueError):
        bus.load_pct(0)


def run_ticks(bus, n_ticks, frames_at):
    """Offer ``frames_at(k)`` at each tick k and advance the bus to the next tick."""
    for k in range(n_ticks):
        bus.schedule([(k * TICK_NS, *f) for f in frames_at(k)], until_ns=(k + 1) * TICK_NS)


def glider_frames(k):
    fast = [(0x100 + i, 8, False) for i in range(6)]
    slow = [(0x400 + i, 8, False) for i in range(4)] if k % 10 == 0 else []
    return fast + slow


def test_glider_like_load_is_light_and_latency_bounded_by_one_tick():
    bus = BusTimingModel()
    run_ticks(bus, 1000, glider_frames)  # 10 s
    assert bus.load_pct(1000 * TICK_NS) == pytest.approx(6.4 * 135 / 5000 * 100)  # 17.28 %
    assert bus.backlog() == []
    worst = max(s.max_ns for s in bus.latencies.values())
    assert worst <= 10 * T8_NS  # the frame times of the busiest tick
    assert bus.latency(0x100).max_ns == T8_NS


def overload_frames(k):
    return [(0x100 + i, 8, False) for i in range(40)]  # 4000 frames/s x 135 bit = 108 %


def test_overload_backlog_and_highest_id_wait_grow_lowest_id_stays_bounded():
    bus = BusTimingModel()
    backlog, oldest_wait = [], []
    for k in range(100):
        bus.schedule([(k * TICK_NS, *f) for f in overload_frames(k)], until_ns=(k + 1) * TICK_NS)
        if k + 1 in (10, 50, 100):
            waiting = bus.backlog()
            backlog.append(len(waiting))
            oldest_wait.append((k + 1) * TICK_NS - min(r for r, i, _, _ in waiting if i == 0x127))
    assert backlog[0] < backlog[1] < backlog[2]
    grow_per_tick = (40 * T8_NS - TICK_NS) / T8_NS  # ~2.96 frames a tick more than the bus sends
    assert backlog[2] == pytest.approx(100 * grow_per_tick, abs=3)
    assert oldest_wait == [10 * TICK_NS, 50 * TICK_NS, 100 * TICK_NS]  # 0x127 is never sent
    assert bus.latency(0x127).count == 0
    assert bus.latency(0x100).max_ns <= 2 * T8_NS  # its own frame + one blocking frame
    assert bus.load_pct(100 * TICK_NS) == pytest.approx(100, abs=0.5)


@pytest.mark.parametrize("n_ticks", [20, 60])
def test_overload_latency_of_highest_id_grows_with_run_length(n_ticks):
    bus = BusTimingModel()
    run_ticks(bus, n_ticks, overload_frames)
    bus.advance()  # nothing more is offered: the backlog drains
    assert bus.backlog() == []
    assert bus.latency(0x127).max_ns > n_ticks * TICK_NS  # waited the whole run
    assert bus.latency(0x100).max_ns <= 2 * T8_NS


def test_overload_highest_id_latency_is_unbounded():
    maxima = []
    for n_ticks in (20, 40, 80):
        bus = BusTimingModel()
        run_ticks(bus, n_ticks, overload_frames)
        bus.advance()
        maxima.append(bus.latency(0x127).max_ns)
    assert maxima[0] < maxima[1] < maxima[2]
    assert maxima[2] - maxima[1] > 30 * TICK_NS


def random_frames(seed, n=60, span_ns=5 * TICK_NS):
    """``n`` frames with distinct ids (standard and extended), ready within ``span_ns``."""
    rng = random.Random(seed)
    ids = [(i, False) for i in rng.sample(range(0x800), n // 2)]
    ids += [(i, True) for i in rng.sample(range(1 << 29), n - n // 2)]
    return [(rng.randrange(span_ns), i, rng.randrange(9), ext) for i, ext in ids]


def test_deterministic_and_independent_of_offer_order():
    frames = random_frames(7)
    a, b = BusTimingModel(), BusTimingModel()
    da, db = a.schedule(frames), b.schedule(frames)
    assert da == db and a.busy_ns == b.busy_ns and a.latencies == b.latencies
    shuffled = frames[:]
    random.Random(1).shuffle(shuffled)
    c = BusTimingModel()
    dc = dict(zip(shuffled, c.schedule(shuffled)))
    assert [dc[f] for f in frames] == da


@pytest.mark.parametrize("n", [60, 300])  # light load; 300 frames in 50 ms is overload
def test_ticked_run_matches_one_batch(n):
    """Decisions use only frames already ready, so cutting the run into ticks changes nothing."""
    frames = sorted(random_frames(3, n))
    batch = BusTimingModel().schedule(frames)
    ticked = BusTimingModel()
    sent = []
    for k in range(5):  # the way the lockstep channel uses it: offer a tick's frames, advance
        ticked.offer(f for f in frames if k * TICK_NS <= f[0] < (k + 1) * TICK_NS)
        sent += ticked.advance((k + 1) * TICK_NS)
    assert (n == 300) == bool(ticked.backlog())
    sent += ticked.advance()
    assert [tx.start_ns for tx in sent] == sorted(tx.start_ns for tx in sent)
    got = {tx.seq: tx.end_ns for tx in sent}  # offered in time order: seq indexes ``frames``
    assert [got[i] for i in range(n)] == batch
    assert ticked.busy_ns == sum(frame_time_ns(f[2], f[3], 500_000) for f in frames)
