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


def test_a_frame_is_charged_its_cpu_not_the_time_it_waited_for_a_core(monkeypatch) -> None:
    """A frame that waits (here: 60 ms asleep in its callback, as one waits for a core on a loaded
    machine) used no CPU for it: the pacing is charged what the frame's thread ran, so the run keeps its
    frame rate instead of resting as long again (9 frames a second at load 6, from 11 ms of CPU each)."""
    import threading
    import time

    import studio.ui.live as live_module
    from studio.io.presets import load_preset
    from studio.ui.live import LiveRunner, LiveSimulation
    from studio.vehicle.analysis import analyze

    charged: list[float] = []
    real = live_module.frame_wait_s

    def recording(due_s: float, now_s: float, cost_s: float, share: float = FRAME_SHARE) -> float:
        charged.append(cost_s)
        return real(due_s, now_s, cost_s, share)

    monkeypatch.setattr(live_module, "frame_wait_s", recording)
    live = LiveSimulation(analyze(load_preset()))
    done = threading.Event()
    asleep_s = 0.06

    def on_frame(_frame) -> None:
        time.sleep(asleep_s)  # wall time without CPU
        if len(charged) >= 4:
            done.set()

    runner = LiveRunner(live, on_frame, fps=30.0)
    runner.start()
    runner.play()
    # The bound is for a hang only: on a cold numba cache the first frame compiles the simulator.
    assert done.wait(timeout=600.0)
    runner.stop()
    later = charged[1:]  # the first frame prepares the run (its CPU is real, and long)
    assert later and all(cost < asleep_s for cost in later), charged
