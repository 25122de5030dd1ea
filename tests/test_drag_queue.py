"""Drag events: previews coalesce (only the newest is computed), releases are all handled and in order,
and a preview that a release overtook is reported stale."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from studio.ui.drag_queue import DragQueue


def test_a_burst_of_previews_is_coalesced_and_every_release_runs_in_order() -> None:
    gate, busy = threading.Event(), threading.Event()
    previews, releases = [], []

    def preview(name, point, seq, owner=None):
        busy.set()
        gate.wait(5.0)  # hold the worker so the burst piles up behind it
        previews.append((name, float(point[0])))

    q = DragQueue(preview, lambda name, point, owner=None: releases.append((name, float(point[0]))))
    try:
        q.submit("a", np.array([0.0, 0, 0]), release=False)  # the worker takes this one and blocks
        assert busy.wait(5.0)
        for k in range(1, 50):
            q.submit("a", np.array([float(k), 0, 0]), release=False)
        q.submit("b", np.array([7.0, 0, 0]), release=False)
        gate.set()
        assert q.wait_idle()
        # The first preview, then only the newest of the 49 queued behind it, and b's.
        assert previews == [("a", 0.0), ("a", 49.0), ("b", 7.0)]
        for k in range(5):
            q.submit("a", np.array([100.0 + k, 0, 0]), release=True)
        assert q.wait_idle()
        assert releases == [("a", 100.0 + k) for k in range(5)]
    finally:
        q.close()


def test_a_preview_overtaken_by_a_release_is_stale() -> None:
    started, finish = threading.Event(), threading.Event()
    verdicts = []

    def preview(name, point, seq, owner=None):
        started.set()
        finish.wait(5.0)
        verdicts.append(q.is_stale(seq))

    q = DragQueue(preview, lambda name, point, owner=None: None)
    try:
        q.submit("a", np.zeros(3), release=False)
        assert started.wait(5.0)
        q.submit("a", np.ones(3), release=True)  # released while the preview is still computing
        finish.set()
        assert q.wait_idle()
        assert verdicts == [True]
        assert not q.is_stale(None)
    finally:
        q.close()


def test_a_failing_event_does_not_stop_the_worker() -> None:
    done = []

    def release(name, point, owner=None):
        if name == "bad":
            raise ValueError("boom")
        done.append(name)

    q = DragQueue(lambda *a: None, release)
    try:
        q.submit("bad", np.zeros(3), release=True)
        q.submit("good", np.zeros(3), release=True)
        assert q.wait_idle()
        assert done == ["good"]
    finally:
        q.close()


def test_a_release_drops_every_queued_preview_and_releases_keep_their_order() -> None:
    gate, busy = threading.Event(), threading.Event()
    handled: list[tuple[str, str, float]] = []

    def preview(name, point, seq, owner=None):
        if not busy.is_set():
            busy.set()
            gate.wait(5.0)  # hold the worker so everything below queues behind it
        handled.append(("preview", name, float(point[0])))

    def release(name, point, owner=None):
        handled.append(("release", name, float(point[0])))

    tab_a, tab_b, tab_c = object(), object(), object()
    q = DragQueue(preview, release)
    try:
        q.submit("a", np.zeros(3), release=False, owner=tab_a)  # taken at once; the worker blocks in it
        assert busy.wait(5.0)
        q.submit("a", np.array([1.0, 0, 0]), release=False, owner=tab_a)
        stale = q.submit("b", np.array([2.0, 0, 0]), release=False, owner=tab_b)  # another tab, mid-drag
        q.submit("a", np.array([3.0, 0, 0]), release=True, owner=tab_a)
        q.submit("c", np.array([4.0, 0, 0]), release=True, owner=tab_c)
        q.submit("d", np.array([5.0, 0, 0]), release=False, owner=tab_b)  # after the releases: kept
        gate.set()
        assert q.wait_idle()
        # Both releases, in the order they came; of the previews queued behind the worker only the one
        # sent after the last release is computed: the others are stale (their numbers are never shown).
        assert handled == [
            ("preview", "a", 0.0),
            ("release", "a", 3.0),
            ("release", "c", 4.0),
            ("preview", "d", 5.0),
        ]
        assert q.is_stale(stale)
    finally:
        q.close()


def test_a_burst_of_releases_is_settled_once_after_the_last_and_before_any_preview() -> None:
    gate, busy = threading.Event(), threading.Event()
    log: list[str] = []

    def release(name, point, owner=None):
        if not busy.is_set():
            busy.set()
            gate.wait(5.0)
        log.append(f"release {name}")

    q = DragQueue(
        lambda name, point, seq, owner=None: log.append(f"preview {name}"),
        release,
        settle=lambda: log.append("settle"),
    )
    try:
        q.submit("a", np.zeros(3), release=True, owner=1)
        assert busy.wait(5.0)
        for name, owner in (("b", 2), ("c", 3), ("d", 4)):
            q.submit(name, np.zeros(3), release=True, owner=owner)
        q.submit("e", np.zeros(3), release=False, owner=5)
        gate.set()
        assert q.wait_idle()
        assert log == ["release a", "release b", "release c", "release d", "settle", "preview e"]
        q.submit("f", np.zeros(3), release=True)  # a lone release is settled at once
        assert q.wait_idle()
        assert log[-2:] == ["release f", "settle"]
    finally:
        q.close()


def test_a_failing_release_is_still_settled() -> None:
    settled = threading.Event()

    def release(name, point, owner=None):
        raise ValueError("boom")

    q = DragQueue(lambda *a: None, release, settle=settled.set)
    try:
        q.submit("bad", np.zeros(3), release=True)
        assert q.wait_idle()
        assert settled.is_set()
    finally:
        q.close()


def test_the_rest_after_a_preview_gives_previews_their_share_of_the_worker_at_most() -> None:
    from studio.ui.drag_queue import MAX_REST_S, PREVIEW_SHARE, preview_rest_s

    # cost / (cost + rest) == share: a 20 ms preview at half the worker rests 20 ms; capped; unpaced at 1.
    assert preview_rest_s(0.02, 0.5) == pytest.approx(0.02)
    assert preview_rest_s(0.01, 0.25) == pytest.approx(0.03)
    cost = 0.04
    rest = preview_rest_s(cost)
    assert cost / (cost + rest) == pytest.approx(PREVIEW_SHARE)
    assert preview_rest_s(10.0) == MAX_REST_S
    assert preview_rest_s(0.02, 1.0) == 0.0
    with pytest.raises(ValueError, match="share must be in"):
        DragQueue(lambda *a: None, lambda *a: None, share=0.0)


class _Clock:
    """A clock the test moves by hand (s)."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


def test_previews_rest_after_each_preview_and_a_release_does_not_wait() -> None:
    clock = _Clock()
    handled: list[str] = []
    released = threading.Event()

    def preview(name, point, seq, owner=None):
        clock.now_s += 0.1  # this preview "took" 0.1 s: previews rest 0.1 s (half the worker) after it
        handled.append(f"preview {name}")

    def release(name, point, owner=None):
        handled.append(f"release {name}")
        released.set()

    q = DragQueue(preview, release, clock=clock)
    tab_a, tab_b = object(), object()
    try:
        q.submit("a", np.zeros(3), release=False, owner=tab_a)
        assert wait_for_list(handled, 1)
        # The clock stands still inside the rest: a preview queued now is not computed…
        q.submit("b", np.zeros(3), release=False, owner=tab_b)
        # …but a release is, at once (and drops the resting preview, which it made stale).
        q.submit("a", np.ones(3), release=True, owner=tab_a)
        assert released.wait(10.0)
        q.submit("c", np.zeros(3), release=False, owner=tab_b)  # after the release: kept, still resting
        assert handled == ["preview a", "release a"]
        assert q.queued_previews() == 1
        clock.now_s += 0.1  # the rest is over
        q.submit("c", np.full(3, 2.0), release=False, owner=tab_b)  # (wakes the worker)
        assert q.wait_idle()
        assert handled == ["preview a", "release a", "preview c"]
    finally:
        q.close()


def test_four_dragging_tabs_queue_one_preview_each_and_take_turns() -> None:
    gate, busy = threading.Event(), threading.Event()
    handled: list[tuple[object, float]] = []

    def preview(name, point, seq, owner=None):
        if not busy.is_set():
            busy.set()
            gate.wait(5.0)
        handled.append((owner, float(point[0])))

    q = DragQueue(preview, lambda *a: None, share=1.0)
    try:
        q.submit("t0", np.zeros(3), release=False, owner=0)
        assert busy.wait(5.0)
        for k in range(1, 21):  # 20 gizmo updates from each of four tabs while the worker is busy
            for tab in (1, 2, 3, 0):
                q.submit(f"t{tab}", np.array([float(k), 0, 0]), release=False, owner=tab)
        assert q.queued_previews() == 4
        gate.set()
        assert q.wait_idle()
        # Each tab's newest, oldest first: the tab whose last update came first goes first.
        assert handled == [(0, 0.0), (1, 20.0), (2, 20.0), (3, 20.0), (0, 20.0)]
    finally:
        q.close()


def wait_for_list(items: list, n: int, timeout_s: float = 10.0) -> bool:
    """Wait until ``items`` holds ``n`` entries (state, not time: the bound only ends a broken run)."""
    done = threading.Event()
    deadline = threading.Timer(timeout_s, done.set)
    deadline.start()
    try:
        while len(items) < n and not done.is_set():
            done.wait(0.01)
        return len(items) >= n
    finally:
        deadline.cancel()
