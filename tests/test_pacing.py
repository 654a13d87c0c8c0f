"""The ROS skill node's tick pacing (place_skill/ros/pacing.py): the tree ticks on new pad images."""

from __future__ import annotations

import pytest

from place_skill.ros.pacing import FRAME_WAIT, PadPacer, TickCount


def _run(pacer: PadPacer, timer_rate: float, pad_rate: float, seconds: float, pads=(True, True)) -> TickCount:
    """Timer ticks at ``timer_rate`` against pads publishing at ``pad_rate`` (``pads``: which of the
    two publish at all); counts the ticks the pacer let through."""
    count = TickCount()
    for k in range(int(seconds * timer_rate)):
        now = k / timer_rate
        n = int(now * pad_rate) + 1  # images each pad has sent by now
        received = (n if pads[0] else 1, n if pads[1] else 1)
        if pacer.due(received, now):
            count.tick(received)
    return count


def test_a_tree_faster_than_the_pads_ticks_once_per_new_pair():
    p = PadPacer()
    c = _run(p, timer_rate=200.0, pad_rate=50.0, seconds=2.0)
    assert 95 <= c.ticks <= 101 and c.repeated == 0 == p.waited  # one tick per pair (50 Hz for 2 s), none re-read


def test_the_tick_count_sees_re_reads_of_an_unpaced_tree():
    c = TickCount()
    for k in range(400):  # 200 Hz ticks, 50 Hz pads
        c.tick((k // 4 + 1, k // 4 + 1))
    assert (c.ticks, c.repeated) == (400, 300)


def test_after_frame_wait_without_new_images_the_tree_ticks_at_its_rate_and_counts_it():
    p = PadPacer()
    c = _run(p, timer_rate=100.0, pad_rate=100.0, seconds=1.0, pads=(True, False))  # the right pad is silent
    silent = round(FRAME_WAIT * 100.0)  # timer ticks held back once, after the first
    assert abs(c.ticks - (100 - silent)) <= 1  # then every tick: the phases see the stale stream at the tree's rate
    assert c.repeated == c.ticks - 1 == p.waited  # every tick after the first re-read the right pad's old image


def test_a_new_pair_after_a_silence_paces_the_tree_again():
    p, c, repeated_at = PadPacer(), TickCount(), []
    for k in range(100):  # 100 Hz timer; pads at 100 Hz, silent after 0.2 s until 0.5 s
        now = k / 100.0
        n = min(k, 20) + 1 if k < 50 else k - 28
        if p.due((n, n), now):
            before = c.repeated
            c.tick((n, n))
            if c.repeated > before:
                repeated_at.append(now)
    assert repeated_at and min(repeated_at) >= 0.2 + FRAME_WAIT - 0.011 and max(repeated_at) < 0.5
    assert p.waited == len(repeated_at)  # the re-reads are exactly the ticks let through after the wait
    assert len(repeated_at) >= 0.3 * 100 - FRAME_WAIT * 100 - 2  # every silent tick after the wait


def test_a_new_run_ticks_at_once():
    p = PadPacer()
    assert p.due((5, 5), 0.0) and not p.due((5, 5), 0.01)
    p.reset()
    assert p.due((5, 5), 0.011)
    assert p.due((5, 5), 0.0)  # a clock that went back ticks rather than waits
    assert not p.due((5, 5), 0.01)


def test_the_wait_must_be_positive():
    with pytest.raises(ValueError, match="wait"):
        PadPacer(0.0)
