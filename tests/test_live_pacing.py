"""The live run's frames take at most ``FRAME_SHARE`` of the time: on a machine too busy for its frame rate
it slows down instead of running frames back to back (holding the GIL every other studio thread needs)."""

from __future__ import annotations

import pytest

from studio.ui.live import FRAME_SHARE, frame_wait_s


def test_a_cheap_frame_waits_until_the_next_is_due() -> None:
    # 30 frames a second, a 2 ms frame: the wait is what is left of the 33 ms period.
    assert frame_wait_s(due_s=10.0 + 1 / 30, now_s=10.002, cost_s=0.002) == pytest.approx(1 / 30 - 0.002)


def test_a_frame_that_fell_behind_still_leaves_the_other_threads_their_share() -> None:
    # A 50 ms frame, already late: unpaced the next would start at once (back to back); it waits as long
    # as the frame took, so frames take half the time.
    wait = frame_wait_s(due_s=9.99, now_s=10.0, cost_s=0.05)
    assert wait == pytest.approx(0.05)
    assert 0.05 / (0.05 + wait) == pytest.approx(FRAME_SHARE)
    assert frame_wait_s(due_s=9.99, now_s=10.0, cost_s=0.05, share=0.25) == pytest.approx(0.15)
    assert frame_wait_s(due_s=9.99, now_s=10.0, cost_s=0.05, share=1.0) == 0.0  # unpaced: at once


def test_a_bad_share_is_refused() -> None:
    with pytest.raises(ValueError, match="share must be in"):
        frame_wait_s(1.0, 0.0, 0.01, share=0.0)
