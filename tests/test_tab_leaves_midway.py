"""A browser tab that leaves while the studio writes to it: the write to its closed connection raises (viser's
closed-connection warning, an error under this suite's warnings-as-errors). Neither the studio's fan-out to
the other tabs nor the departed tab's view may outlive it: a logged traceback keeps its frames' locals, and
a fan-out's frame holds every tab's view (the connection-churn test's "3 views for 2 open tabs": the report
thread's traceback, kept by the log capture, held a departed tab's view). Each test forces the interleaving
with a hook: the tab's socket is closed, and its connection seen closed, just before the studio writes to it.
Over real websockets."""

from __future__ import annotations

import dataclasses
import gc
import logging
import threading
import weakref

import numpy as np
from viser.infra._async_message_buffer import AsyncMessageBuffer

from studio.ui.panels.hull import HullPanel

from .viser_client import ViserClient, wait_for


def _released(ref: weakref.ref) -> bool:
    gc.collect()
    return ref() is None


def _buffer(view) -> AsyncMessageBuffer:
    """The message buffer of ``view``'s connection (its ``done`` is set once viser sees the socket closed)."""
    return view.client._websock_connection._state.message_buffer


def _open_tabs(studio, count: int) -> list[ViserClient]:
    """Open ``count`` tabs one after another, each once the one before has its view (so in that order)."""
    url = f"ws://127.0.0.1:{studio.server.get_port()}"
    clients = []
    for k in range(count):
        clients.append(ViserClient(url))
        assert wait_for(lambda k=k: len(studio.tabs) == k + 1, timeout_s=60.0)
    return clients


def test_a_tab_that_leaves_while_reports_are_shown_stops_no_other_tab_and_is_released(
    studio, monkeypatch, caplog
) -> None:
    clients = _open_tabs(studio, 3)
    first, leaving, last = studio.tabs.values()
    assert studio.report_shown(timeout_s=60.0)
    buffer = _buffer(leaving)
    leaving_ref = weakref.ref(leaving)
    del leaving
    closed = threading.Event()
    shown = first.analysis_panel.show

    def show_then_the_next_tab_leaves(a) -> None:
        # The report thread has listed the tabs and shows the first one's report: the second tab leaves
        # now, its connection closed before the studio comes to it.
        shown(a)
        if not closed.is_set():
            clients[1].close()
            wait_for(lambda: buffer.done, timeout_s=30.0)
            closed.set()

    monkeypatch.setattr(first.analysis_panel, "show", show_then_the_next_tab_leaves)
    with caplog.at_level(logging.INFO, logger="studio"):
        studio.edit(
            lambda d: dataclasses.replace(d, mass=dataclasses.replace(d.mass, mass_kg=d.mass.mass_kg * 1.01)),
            "heavier",
        )
        assert wait_for(closed.is_set, timeout_s=60.0)
        # The third tab still gets the new design's report, and the studio says every tab shows it.
        assert studio.report_shown(timeout_s=60.0), "the report stopped at the tab that left"
        assert last.analysis_panel.report.content == first.analysis_panel.report.content
        assert wait_for(lambda: len(studio.tabs) == 2, timeout_s=30.0)
        assert wait_for(lambda: _released(leaving_ref), timeout_s=30.0), "the departed tab's view is alive"
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR]
    for c in (clients[0], clients[2]):
        c.close()


def test_a_tab_that_leaves_as_its_view_is_registered_is_released(studio, monkeypatch, caplog) -> None:
    # A boundary-element solve under way (a mesh hull): the studio tells each new tab once its view is
    # registered — the last writes of the tab's build, after the build's own checks for a tab gone.
    studio.added_mass.status = "boundary-element added mass: solving…"
    url = f"ws://127.0.0.1:{studio.server.get_port()}"
    holder: dict[str, object] = {}
    shown = HullPanel.show_added_mass

    def leaves_first(panel: HullPanel, text: str) -> None:
        if threading.current_thread().name.startswith("studio-tab") and "ref" not in holder:
            assert wait_for(lambda: "ws" in holder, timeout_s=30.0)
            (view,) = studio.tabs.values()
            buffer = _buffer(view)
            holder["ref"] = weakref.ref(view)
            del view
            holder["ws"].close()  # type: ignore[union-attr]
            wait_for(lambda: buffer.done, timeout_s=30.0)
        shown(panel, text)

    monkeypatch.setattr(HullPanel, "show_added_mass", leaves_first)
    with caplog.at_level(logging.INFO, logger="studio"):
        holder["ws"] = ViserClient(url)
        assert wait_for(lambda: "ref" in holder, timeout_s=120.0)
        assert wait_for(lambda: not studio.tabs, timeout_s=30.0)
        ref = holder["ref"]
        assert isinstance(ref, weakref.ref)
        assert wait_for(lambda: _released(ref), timeout_s=30.0), "the departed tab's view is alive"
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR]
    # The next tab is built and greeted as before.
    fresh = ViserClient(url)
    assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0)
    (view,) = studio.tabs.values()
    assert view.hull.added_mass_note.content == studio.added_mass.status
    fresh.close()


def test_a_tab_that_leaves_before_its_drag_is_answered_stops_no_other_tabs_answer(
    studio, monkeypatch, caplog
) -> None:
    # Two tabs let go of a drag in one burst; the first to be answered leaves as the drags are delivered,
    # before its answer: the other still gets its own, and the departed tab's view is let go.
    clients = _open_tabs(studio, 2)
    leaving, staying = studio.tabs.values()
    design = studio.session.design
    first, second = design.thrusters[0], design.thrusters[-1]
    buffer = _buffer(leaving)
    studio._commit_release(first.name, np.array(first.position_m) + [0.0, 0.0, 0.02], leaving)
    studio._commit_release(second.name, np.array(second.position_m) + [0.01, 0.0, 0.0], staying)
    leaving_ref = weakref.ref(leaving)
    del leaving
    deliver = studio.session.deliver

    def deliver_then_the_first_tab_leaves() -> None:
        deliver()
        clients[0].close()
        assert wait_for(lambda: buffer.done, timeout_s=30.0)

    monkeypatch.setattr(studio.session, "deliver", deliver_then_the_first_tab_leaves)
    with caplog.at_level(logging.INFO, logger="studio"):
        studio._drags_settled()
        moved = studio.session.design.thrusters[-1]
        assert staying.verdict.status.content.startswith(f"dragged {second.name} to ")
        assert f"{moved.position_m[0]:.3f}" in staying.verdict.status.content
        assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=30.0)
        assert wait_for(lambda: _released(leaving_ref), timeout_s=30.0), "the departed tab's view is alive"
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR]
    clients[1].close()
