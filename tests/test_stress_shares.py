"""The stress benchmark's account of whose time a release's latency was: the studio's opt-in release trace
(written before any handler of the release runs, nothing installed without it), the client's stamps on
the window that carried the answer (in causal order on the one clock), and the split of a latency into
its shares from those times."""

from __future__ import annotations

import threading

import pytest
from viser import _messages as messages

from benchmarks.stress import AnswerTimes, Release, TimedClient, arrivals, shares
from studio.ui.origin_guard import guarded_server
from studio.ui.release_trace import TRACE_ENV, install_from_env, read_trace

from .viser_client import ViserClient, wait_for


@pytest.fixture
def server():
    server = guarded_server("127.0.0.1", 0)
    yield server
    server.stop()


def test_without_the_variable_no_trace_is_installed(server, monkeypatch) -> None:
    monkeypatch.delenv(TRACE_ENV, raising=False)
    handlers = server._websock_server._incoming_handlers.get(messages.TransformControlsDragEndMessage, [])
    before = list(handlers)
    assert install_from_env(server) is None
    after = server._websock_server._incoming_handlers.get(messages.TransformControlsDragEndMessage, [])
    assert list(after) == before


def test_a_release_is_traced_before_the_studio_handles_it(server, monkeypatch, tmp_path) -> None:
    path = tmp_path / "releases.trace"
    monkeypatch.setenv(TRACE_ENV, str(path))
    gizmo = server.scene.add_transform_controls("/vehicle/drag/port fwd")
    seen_in_trace: list[list] = []
    done = threading.Event()

    @gizmo.on_update
    def _(event) -> None:
        if event.phase == "end":
            seen_in_trace.append(read_trace(path))
            done.set()

    trace = install_from_env(server)  # installed after the gizmo's own handler, yet it runs first
    assert trace is not None
    tab = ViserClient(f"ws://127.0.0.1:{server.get_port()}")
    try:
        assert wait_for(lambda: len(server.get_clients()) == 1)
        tab.drag("/vehicle/drag/port fwd", [(0.1, 0.0, 0.0)])
        assert wait_for(done.is_set)
    finally:
        tab.close()
    rows = read_trace(path)
    assert [(owner, name) for _, _, owner, name in rows] == [("", "/vehicle/drag/port fwd")]
    assert seen_in_trace == [rows], "the release was not in the trace when the studio's handler ran"


def test_read_trace_skips_a_line_cut_short(tmp_path) -> None:
    path = tmp_path / "t"
    path.write_text("12.5 3 - /vehicle/drag/a\n13.0 4 o /vehi")
    assert read_trace(path) == [(12.5, 3, "", "/vehicle/drag/a")]
    assert read_trace(tmp_path / "absent") == []


def test_the_client_stamps_a_window_in_causal_order(server) -> None:
    """Server stamp (as viser handed the window to the websocket) ≤ the client's socket reader had it ≤
    the drain thread got it ≤ the hook handled it, on the one clock."""
    tab = TimedClient(f"ws://127.0.0.1:{server.get_port()}", decode=True)
    got: list[AnswerTimes] = []
    try:
        assert wait_for(lambda: len(server.get_clients()) == 1)
        tab.on_message = lambda m: (
            got.append(tab.answer_times()) if m.get("type") == "GuiMarkdownMessage" else None
        )
        server.gui.add_markdown("hello")
        assert wait_for(lambda: bool(got))
    finally:
        tab.close()
    a = got[0]
    assert a.server_s is not None and a.socket_s is not None
    assert a.server_s <= a.socket_s <= a.got_s <= a.handled_s


def _release(sent_s: float, gizmo: str, owner: str, answer: AnswerTimes | None, latency_s=None) -> Release:
    return Release(sent_s, 0, latency_s, gizmo=gizmo, owner=owner, sent_s=sent_s, answer=answer)


def test_each_release_takes_the_first_unused_arrival_of_its_gizmo_and_owner_after_it_was_sent() -> None:
    trace = [
        (9.0, 1, "a", "/g"),  # before anything was sent: another run's
        (10.2, 1, "a", "/g"),
        (10.3, 2, "b", "/g"),  # the other tab's release of the same gizmo
        (11.4, 1, "a", "/g"),
    ]
    releases = [
        _release(11.0, "/g", "a", None),
        _release(10.0, "/g", "a", None),
        _release(10.1, "/g", "b", None),
        _release(12.0, "/g", "a", None),  # never reached the studio
    ]
    assert arrivals(releases, trace) == [11.4, 10.2, 10.3, None]


def test_shares_add_up_to_the_latency_and_say_where_a_time_is_missing() -> None:
    answer = AnswerTimes(server_s=10.5, socket_s=10.6, got_s=12.6, handled_s=12.7)
    r = _release(10.0, "/g", "a", answer, latency_s=2.7)
    s = shares(r, 10.1)
    assert s.to_studio_s == pytest.approx(0.1)
    assert s.studio_s == pytest.approx(0.4)
    assert s.wire_s == pytest.approx(0.1)
    assert s.queued_s == pytest.approx(2.0)
    assert s.decode_s == pytest.approx(0.1)
    assert s.back_s == pytest.approx(2.2)
    assert s.to_studio_s is not None and s.studio_s is not None and s.back_s is not None
    assert s.to_studio_s + s.studio_s + s.back_s == pytest.approx(2.7)
    unanswered = shares(_release(10.0, "/g", "a", None), None)
    assert (unanswered.to_studio_s, unanswered.studio_s, unanswered.back_s) == (None, None, None)
    no_stamp = shares(_release(10.0, "/g", "a", AnswerTimes(None, None, 12.6, 12.7)), 10.1)
    assert (no_stamp.studio_s, no_stamp.wire_s, no_stamp.queued_s) == (None, None, None)
    assert no_stamp.decode_s == pytest.approx(0.1)
