"""Drag events off viser's event loop, on one worker: previews coalesced (newest wins), releases in order.

A gizmo sends ~20 updates a second per dragging tab. Handled on viser's thread pool, each update slid
the thruster and re-analysed the layout on its own thread: they raced on the hull's R-tree (the server
died) and could finish out of order, so a preview computed before the release overwrote the numbers of
the committed drag (11 % of drags). Here the events are taken in arrival order (the gizmo callback is
``async`` and only records them) and handled by one thread: a release is always handled, in order; of
the previews only the newest per (tab, thruster) is, and none that a release overtook — such a preview
is stale (its numbers would never be shown), so it is dropped unseen, and one already being computed
when a release comes is reported stale.

A burst of releases (four tabs letting go at once) is committed back to back, and ``settle`` is called
once the last of them is done — before any preview — so the studio refreshes its tabs once for the
burst instead of once per release with each release waiting behind the refreshes of those before it
(the cause of the soak's 2 s stalls: a refresh computes the whole analysis report).

Previews are paced: together they take at most ``PREVIEW_SHARE`` of the worker's time. After a preview
that took ``c`` seconds (wall time, so a busy machine makes them slower and so rarer), the next preview
waits ``c·(1 − share)/share`` (at most ``MAX_REST_S``); a release never waits. Four tabs dragging at
20 Hz ask for more previews than a core computes (10–30 ms each): unpaced, the worker held the GIL back to
back and every other thread of the studio — the websocket loop sending the answers, the commits of
undo/redo, the report, and on a cold cache the simulator's compile process — got what was left. A drag's
previews coalesce to its newest, and the tabs take turns (oldest first).

The worker runs only while there is work: it is started by the first event and ends after ``IDLE_S``
without one (the next event starts another). Its thread holds the queue's callbacks — bound methods of
the browser tab's view — so a worker started when the queue is made and ended only by :meth:`close` kept
alive every view whose construction failed half-way (a tab that left while it was built: nobody closes a
view that was never returned) — 93 views for 2 open tabs after a burst of reloads.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "IDLE_S",
    "MAX_REST_S",
    "PREVIEW_SHARE",
    "DragQueue",
    "GizmoHold",
    "preview_rest_s",
    "submit_gizmo_drags",
]

log = logging.getLogger(__name__)

#: How long the worker waits for another event before it ends (s).
IDLE_S = 1.0
#: The share of the worker's time previews may take together (module doc); the rest is left to the
#: other threads of the studio, which share the GIL with the worker.
PREVIEW_SHARE = 0.5
#: The longest rest after one preview (s): a preview slowed by a stall elsewhere does not freeze the
#: following ones for as long.
MAX_REST_S = 0.25


def preview_rest_s(cost_s: float, share: float = PREVIEW_SHARE) -> float:
    """How long the worker rests after a preview that took ``cost_s`` seconds before the next preview, so
    that previews take ``share`` of its time: ``cost·(1 − share)/share``, at most ``MAX_REST_S`` (s)."""
    if not 0.0 < share <= 1.0:
        raise ValueError(f"share must be in (0, 1], got {share!r}")
    return min(MAX_REST_S, max(0.0, cost_s) * (1.0 - share) / share)


@dataclass(frozen=True)
class _Event:
    seq: int
    name: str
    point_m: np.ndarray
    release: bool
    owner: object = None


class DragQueue:
    """Handle drag events for the studio on one worker thread.

    Parameters
    ----------
    preview : callable(name, point_m, seq, owner)
        Show thruster ``name`` slid toward ``point_m`` without an undo step. It should ask
        :meth:`is_stale` with ``seq`` before showing what it computed.
    release : callable(name, point_m, owner)
        Commit the drag of ``name`` ending at ``point_m`` (one undo step).
    settle : callable(), optional
        Called after a release when no other release is queued (a burst of them is committed first).

    share : float
        The share of the worker's time previews may take (``PREVIEW_SHARE``; 1: unpaced).
    clock : callable() -> float
        The clock previews are timed with (s; ``time.monotonic``).

    ``owner`` is whatever the caller submitted with the event (the browser tab that drags); previews are
    coalesced per (owner, thruster).
    """

    def __init__(
        self,
        preview: Callable[[str, np.ndarray, int, object], object],
        release: Callable[[str, np.ndarray, object], object],
        settle: Callable[[], object] | None = None,
        *,
        share: float = PREVIEW_SHARE,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        preview_rest_s(0.0, share)  # checks the share
        self._preview = preview
        self._release = release
        self._settle = settle
        self._share = share
        self._clock = clock
        self._cond = threading.Condition()
        self._seq = 0
        self._last_release_seq = 0
        #: No preview starts before this time on ``clock`` (the rest after the last one).
        self._previews_from_s = float("-inf")
        self._previews: dict[tuple[int, str], _Event] = {}
        self._releases: deque[_Event] = deque()
        self._busy = False
        self._closed = False
        self._thread: threading.Thread | None = None  # started by the first event (module doc)

    def submit(self, name: str, point_m: np.ndarray, *, release: bool, owner: object = None) -> int:
        """Queue a drag event of thruster ``name`` at ``point_m`` (body frame, m); return its sequence number."""
        with self._cond:
            self._seq += 1
            event = _Event(self._seq, name, np.array(point_m, dtype=float), release, owner)
            key = (id(owner), name)
            if release:
                self._last_release_seq = event.seq
                # Every preview queued so far is now stale (``is_stale``): drop them all unseen, this
                # tab's own moves and other tabs' alike (a tab still dragging sends a newer one).
                self._previews.clear()
                self._releases.append(event)
            else:
                self._previews[key] = event  # this drag's newest: an older one is dropped unseen
            if self._thread is None and not self._closed:
                self._thread = threading.Thread(target=self._run, name="studio-drag", daemon=True)
                self._thread.start()
            self._cond.notify()
            return event.seq

    def is_stale(self, seq: int | None) -> bool:
        """Return True when a release was queued after the preview numbered ``seq`` (None: never stale)."""
        with self._cond:
            return seq is not None and seq < self._last_release_seq

    def wait_idle(self, timeout_s: float = 10.0) -> bool:
        """Block until every queued event has been handled; return False on timeout."""
        with self._cond:
            return self._cond.wait_for(
                lambda: not (self._busy or self._releases or self._previews), timeout_s
            )

    def close(self) -> None:
        """Stop the worker once the event it is handling (if any) is done; queued events are dropped and
        later ones ignored."""
        with self._cond:
            self._closed = True
            self._releases.clear()
            self._previews.clear()
            thread = self._thread
            self._cond.notify_all()
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=5.0)

    def queued_previews(self) -> int:
        """How many previews wait (at most one per tab and thruster)."""
        with self._cond:
            return len(self._previews)

    def _take(self, now_s: float) -> tuple[_Event | None, float]:
        """What the worker does at time ``now_s`` (call holding the lock): (the event to handle, 0), or
        (None, how long to wait for one, s; ``IDLE_S`` with nothing queued). A release first, in order;
        else the oldest tab's preview, unless previews rest (``preview_rest_s``)."""
        if self._releases:
            return self._releases.popleft(), 0.0
        if not self._previews:
            return None, IDLE_S
        if now_s < self._previews_from_s:
            return None, self._previews_from_s - now_s
        key = min(self._previews, key=lambda k: self._previews[k].seq)
        return self._previews.pop(key), 0.0

    def _next(self) -> _Event | None:
        with self._cond:
            self._busy = False
            self._cond.notify_all()
            idle_since_s = time.monotonic()  # real time: the worker's life is not the pacing clock's business
            while True:
                if self._closed:
                    event = None
                    break
                event, wait_s = self._take(self._clock())
                if event is not None:
                    break
                if not (self._releases or self._previews) and time.monotonic() - idle_since_s >= IDLE_S:
                    break  # idle: the worker ends (below)
                self._cond.wait(min(wait_s, IDLE_S))
            if event is None:
                # Closed, or idle: the worker ends (and with it its hold on the callbacks' owner); the
                # next event starts another. Decided under the lock, so no event is left without one.
                self._thread = None
                return None
            self._busy = True
            return event

    def _rest_after(self, started_s: float) -> None:
        """After a preview that started at ``started_s``: no other preview before its rest is over."""
        cost_s = self._clock() - started_s
        with self._cond:
            self._previews_from_s = self._clock() + preview_rest_s(cost_s, self._share)

    def _release_queued(self) -> bool:
        with self._cond:
            return bool(self._releases)

    def _run(self) -> None:
        while (event := self._next()) is not None:
            try:
                if event.release:
                    self._release(event.name, event.point_m, event.owner)
                else:
                    started_s = self._clock()
                    try:
                        self._preview(event.name, event.point_m, event.seq, event.owner)
                    finally:
                        self._rest_after(started_s)
            except Exception:
                log.exception("drag event for %r failed", event.name)
            if event.release and self._settle is not None and not self._release_queued():
                try:
                    self._settle()
                except Exception:
                    log.exception("settling the drags failed")
            del event  # while the worker waits, the last event must not keep its tab's view alive


class GizmoHold:
    """Whether a tab's browser holds a gizmo now — between its drag's start and end — where it last
    reported it, and the preview the tab last showed of it (``keep``). Written by the websocket loop
    (``submit_gizmo_drags``) and the drag's preview, read by a refresh on another thread: a refresh leaves a
    held gizmo under the pointer, with what its preview drew (another tab's commit refreshed every tab and
    put it back on the committed design while the mouse was down: it jumped under the pointer)."""

    def __init__(self) -> None:
        self._held = False
        self._reported: np.ndarray | None = None  # this drag's last position from the browser
        self._kept: tuple[int, object] | None = None  # (session revision, the preview shown on it)

    @property
    def held(self) -> bool:
        """True while the browser holds the gizmo (its drag started and has not ended)."""
        return self._held

    @property
    def reported_m(self) -> np.ndarray | None:
        """The held drag's last position from the browser (body frame, m); None when not held or none
        reported yet."""
        return self._reported if self._held else None

    def keep(self, revision: int, preview: object) -> None:
        """Remember ``preview``, shown of the drag held now, computed on the design of session ``revision``
        (ignored when no drag is held)."""
        self._kept = (revision, preview) if self._held else None

    def kept(self, revision: int | None = None) -> object | None:
        """The preview last kept of the drag held now — if ``revision`` is given, only if it was computed on
        that revision's design (an older one went with its design); None otherwise."""
        kept = self._kept
        if not self._held or kept is None or (revision is not None and kept[0] != revision):
            return None
        return kept[1]


def submit_gizmo_drags(handle, name: str, queue: DragQueue, owner: object) -> GizmoHold:
    """Send the drag of gizmo ``handle`` (moving ``name``) to ``queue``: each finite position a tab's
    browser reports after the drag's start as a preview, the last (phase ``end``) as the release. Updates
    the studio makes itself (no client) and non-finite positions are ignored. Returns the drag's
    :class:`GizmoHold` (whether the browser holds the gizmo now, and where).

    The release is where the browser last reported the gizmo: the release message carries no position,
    and the handle's own position may meanwhile have been put back on the committed design by a refresh
    (another tab's commit refreshes this tab mid-drag), which committed the drag where it started."""
    hold = GizmoHold()

    @handle.on_update
    async def _(event) -> None:
        if getattr(event, "client", None) is None:
            return
        if event.phase == "start":
            hold._reported, hold._kept = None, None
            hold._held = True
            return
        release = event.phase == "end"
        reported = hold._reported
        point = reported if release and reported is not None else np.array(handle.position, dtype=float)
        if release:
            hold._held = False
            hold._reported, hold._kept = None, None
        if point.shape != (3,) or not np.isfinite(point).all():
            return
        if not release:
            hold._reported = point
        queue.submit(name, point, release=release, owner=owner)

    return hold
