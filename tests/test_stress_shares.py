"""The stress benchmark's account of whose time a release's latency was: the studio's opt-in release trace
(written before any handler of the release runs, nothing installed without it), the client's stamps on
the window that carried the answer (in causal order on the one clock), and the split of a latency into
its shares from those times."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from viser import _messages as messages

from benchmarks.stress import AnswerTimes, Release, TimedClient, arrivals, shares, studio_answers
from studio.ui.origin_guard import guarded_server
from studio.ui.release_trace import TRACE_ENV, install_from_env, read_answers, read_trace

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
        trace.close()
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
    assert arrivals(releases, trace) == [(11.4, 1), (10.2, 1), (10.3, 2), None]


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


def test_each_release_takes_the_first_unused_answer_to_its_client_after_it_arrived() -> None:
    releases = [
        _release(10.0, "/g", "a", None),
        _release(10.1, "/h", "", None),
        _release(12.0, "/g", "a", None),
    ]
    arrived = [(10.05, 1), (10.15, 2), None]
    answers = [(9.0, 1, True), (10.5, 2, False), (11.0, 1, True), (11.5, 1, False)]
    got = studio_answers(releases, arrived, answers)
    assert got[0] == (pytest.approx(1.0), True)
    assert got[1] == (pytest.approx(0.4), False)
    assert got[2] is None


@pytest.fixture
def traced_studio(tmp_path, monkeypatch, simulator_compiled):
    """A Studio (as tests/conftest.py's) started with the release trace on."""
    from studio.io.presets import PRESETS_DIR, load_preset
    from studio.ui.session import DesignSession
    from studio.ui.studio import Studio

    monkeypatch.setenv(TRACE_ENV, str(tmp_path / "releases.trace"))
    server = guarded_server("127.0.0.1", 0)
    session = DesignSession(load_preset(), working_file=tmp_path / "work.yaml")
    st = Studio(server, session, presets_dir=PRESETS_DIR, user_presets_dir=tmp_path / "user", fps=50.0)
    yield st, tmp_path / "releases.trace"
    st.close()
    server.stop()


def test_the_studio_traces_each_answer_to_a_release_with_whether_it_changed_the_design(traced_studio) -> None:
    studio, path = traced_studio
    tab = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}", decode=True)
    changed: list[bool] = []
    try:
        assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0)
        (client_id,) = studio.tabs
        name = studio.session.design.thrusters[0].name
        owner = tab.select_thruster(name)
        start = np.array(studio.session.design.thrusters[0].position_m)
        for end in (start + [0.02, 0.0, 0.0], start + [0.02, 0.0, 0.0]):
            before = studio.session.design
            tab.drag(f"/vehicle/drag/{name}", [end], owner=owner)
            count = len(changed) + 1
            assert wait_for(lambda count=count: len(read_answers(path)) == count, timeout_s=60.0)
            changed.append(studio.session.design != before)
    finally:
        tab.close()
    arrived = read_trace(path)
    answers = read_answers(path)
    assert [(c, n) for _, c, _, n in arrived] == [(client_id, f"/vehicle/drag/{name}")] * 2
    assert [(c, flag) for _, c, flag in answers] == [(client_id, flag) for flag in changed]
    assert arrived[0][0] <= answers[0][0] <= arrived[1][0] <= answers[1][0]
