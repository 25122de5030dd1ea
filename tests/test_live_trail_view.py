"""The live run's trail is sent to the tabs only when it changed: a hovering vehicle used to resend all 600
points every frame (~230 kB/s to each tab, ``benchmarks/live_traffic.py``)."""

from __future__ import annotations

import numpy as np

from .viser_client import wait_for


class _CountingHandle:
    """The studio's real trail node, counting the assignments of its points (each one is a message to
    every tab when the points differ)."""

    def __init__(self, handle) -> None:
        self.__dict__["handle"] = handle
        self.__dict__["sets"] = 0

    def __getattr__(self, name):
        return getattr(self.__dict__["handle"], name)

    def __setattr__(self, name, value) -> None:
        if name == "points":
            self.__dict__["sets"] += 1
        setattr(self.__dict__["handle"], name, value)


def test_the_trail_node_is_redrawn_only_in_frames_that_changed_the_trail(studio) -> None:
    assert wait_for(studio.sim_ready.is_set, timeout_s=600.0)
    counting = _CountingHandle(studio.trail)
    studio.trail = counting
    changed = frames = 0

    def frame() -> None:
        nonlocal changed, frames
        revision = studio.live.trail_revision
        studio._on_frame(studio.live.advance(1.0 / 30.0))
        frames += 1
        if studio.live.trail_revision != revision and len(studio.live.trail) >= 2:
            changed += 1

    studio.live.drive_wrench(np.zeros(6))
    for _ in range(60):  # hovering
        frame()
    studio.live.drive_wrench(np.array([30.0, 0, 0, 0, 0, 0]))
    for _ in range(30):  # a surge: a new point nearly every frame
        frame()
    assert changed > 0
    assert counting.sets == changed
    assert counting.sets < frames
    trail = np.array(studio.live.trail)
    np.testing.assert_allclose(counting.points[:, 1], trail[1:], atol=1e-6)  # the node shows the whole trail
