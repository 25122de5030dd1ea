"""Drag events: previews coalesce (only the newest is computed), releases are all handled and in order,
and a preview that a release overtook is reported stale."""

from __future__ import annotations

import threading

import numpy as np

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
