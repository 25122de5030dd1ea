"""The shared design session: all-or-nothing changes, undo/redo, autosave, resume, meshes, listeners, threads."""

from __future__ import annotations

import logging
import threading
from dataclasses import replace
from pathlib import Path

import pytest
import trimesh

from studio.errors import DesignError
from studio.io.design_yaml import dumps, load_design
from studio.io.presets import load_preset
from studio.ui.session import MAX_UNDO_STEPS, DesignSession
from studio.vehicle.design import Design, Thruster

from .export_cases import mesh_bytes


@pytest.fixture(scope="module")
def paper() -> Design:
    return load_preset()


@pytest.fixture
def session(paper: Design, tmp_path: Path) -> DesignSession:
    return DesignSession(paper, working_file=tmp_path / "work" / "design.yaml")


def moved(design: Design, index: int, dx_m: float) -> Design:
    """Return ``design`` with thruster ``index`` moved ``dx_m`` along body x."""
    t = design.thrusters[index]
    x, y, z = t.position_m
    thrusters = list(design.thrusters)
    thrusters[index] = replace(t, position_m=(x + dx_m, y, z))
    return replace(design, thrusters=tuple(thrusters))


def snapshot(s: DesignSession) -> tuple:
    """Everything a failed change must leave untouched."""
    return (s.design, s.revision, s.history_labels, s.redo_labels, s.working_file.read_bytes())


def test_new_session_saves_and_analyses(session: DesignSession, paper: Design) -> None:
    assert session.design is paper
    assert session.revision == 0
    assert not session.can_undo and not session.can_redo
    assert session.history_labels == ()
    assert load_design(session.working_file) == paper
    assert session.analysis.design == paper


def test_analysis_is_cached_per_change(session: DesignSession, paper: Design) -> None:
    first = session.analysis
    assert session.analysis is first
    session.apply(moved(paper, 0, 0.01), label="nudge")
    assert session.analysis is not first
    assert session.analysis.design == session.design


def test_apply_undo_redo_restore_exact_designs(session: DesignSession, paper: Design) -> None:
    d1 = moved(paper, 0, 0.01)
    d2 = moved(d1, 1, 0.02)
    assert session.apply(d1, label="move h-front-starboard") is d1
    session.apply(d2, label="move h-front-port")
    assert session.revision == 2
    assert session.history_labels == ("move h-front-starboard", "move h-front-port")

    assert session.undo() and session.design == d1
    assert session.undo() and session.design == paper
    assert not session.undo()
    assert session.revision == 4
    assert session.redo_labels == ("move h-front-starboard", "move h-front-port")
    assert load_design(session.working_file) == paper

    assert session.redo() and session.design == d1
    assert session.redo() and session.design == d2
    assert not session.redo()
    assert session.revision == 6
    assert not session.can_redo and session.can_undo
    assert load_design(session.working_file) == d2


def test_new_edit_after_undo_clears_redo(session: DesignSession, paper: Design) -> None:
    session.apply(moved(paper, 0, 0.01), label="a")
    session.apply(moved(paper, 0, 0.02), label="b")
    session.undo()
    assert session.can_redo
    session.edit(lambda d: moved(d, 2, -0.01), label="c")
    assert not session.can_redo and not session.redo()
    assert session.history_labels == ("a", "c")
    assert session.design == moved(moved(paper, 0, 0.01), 2, -0.01)


def test_apply_of_equal_design_is_not_a_change(session: DesignSession, paper: Design) -> None:
    calls: list[str] = []
    session.subscribe(lambda s, label: calls.append(label))
    assert session.apply(replace(paper), label="same") == paper
    assert session.revision == 0 and not session.can_undo and calls == []


def test_undo_history_is_bounded(paper: Design, tmp_path: Path) -> None:
    s = DesignSession(paper, working_file=tmp_path / "d.yaml", autosave=False)
    for i in range(MAX_UNDO_STEPS + 5):
        s.edit(lambda d: moved(d, 0, 0.001), label=f"step {i}")
    assert len(s.history_labels) == MAX_UNDO_STEPS
    assert s.history_labels[0] == "step 5"
    assert not (tmp_path / "d.yaml").exists()  # autosave off: nothing written


def test_thruster_inside_hull_changes_nothing(session: DesignSession, paper: Design) -> None:
    session.apply(moved(paper, 0, 0.01), label="ok")
    session.undo()  # leave something on both stacks
    session.redo()
    session.undo()
    before = snapshot(session)
    inside = list(paper.thrusters)
    inside[3] = replace(inside[3], position_m=(0.0, 0.0, 0.0))
    with pytest.raises(DesignError) as err:
        session.apply(replace(paper, thrusters=tuple(inside)), label="bad")
    assert err.value.field == "thrusters[3].position_m"
    assert "inside the hull" in str(err.value)
    assert snapshot(session) == before


def test_edit_raising_at_construction_changes_nothing(session: DesignSession, paper: Design) -> None:
    session.apply(moved(paper, 0, 0.01), label="ok")
    before = snapshot(session)
    calls: list[str] = []
    session.subscribe(lambda s, label: calls.append(label))

    def negative_thrust(d: Design) -> Design:
        t = d.thrusters[0]
        bad = Thruster(
            name=t.name,
            position_m=t.position_m,
            direction=t.direction,
            max_forward_n=-3.0,
            max_reverse_n=t.max_reverse_n,
        )
        return replace(d, thrusters=(bad, *d.thrusters[1:]))

    with pytest.raises(DesignError) as err:
        session.edit(negative_thrust, label="bad")
    assert err.value.field == "max_forward_n"
    assert snapshot(session) == before
    assert calls == []


def test_autosave_loads_back_after_each_step(session: DesignSession, paper: Design) -> None:
    steps = [
        lambda: session.edit(lambda d: moved(d, 4, 0.01), label="a"),
        lambda: session.edit(lambda d: replace(d, name="renamed"), label="b"),
        session.undo,
        session.undo,
        session.redo,
    ]
    for step in steps:
        step()
        assert load_design(session.working_file) == session.design
    assert not session.working_file.with_name("design.yaml.tmp").exists()


def test_resume_from_saved_file(session: DesignSession, paper: Design) -> None:
    edited = session.edit(lambda d: moved(d, 5, -0.02), label="move")
    session.close()  # the studio stops; a new one resumes
    resumed = DesignSession.resume(session.working_file, fallback=paper)
    assert resumed.design == edited
    assert resumed.revision == 0 and not resumed.can_undo


def test_resume_from_missing_file_uses_fallback(paper: Design, tmp_path: Path) -> None:
    path = tmp_path / "none" / "design.yaml"
    s = DesignSession.resume(path, fallback=paper)
    assert s.design is paper
    assert load_design(path) == paper


def test_resume_from_corrupt_file_keeps_a_copy(
    paper: Design, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "design.yaml"
    (tmp_path / "design.corrupt-1.yaml").write_text("an older corrupt file")
    garbage = "schema_version: 1\nname: [unclosed\n"
    path.write_text(garbage)
    with caplog.at_level(logging.WARNING, logger="studio.ui.session"):
        s = DesignSession.resume(path, fallback=paper)
    assert s.design is paper
    assert (tmp_path / "design.corrupt-2.yaml").read_text() == garbage
    assert (tmp_path / "design.corrupt-1.yaml").read_text() == "an older corrupt file"
    assert load_design(path) == paper
    assert "not valid YAML" in caplog.text and "design.corrupt-2.yaml" in caplog.text


def test_resume_from_invalid_design_uses_fallback(paper: Design, tmp_path: Path) -> None:
    path = tmp_path / "design.yaml"
    path.write_text(dumps(paper).replace("max_depth_m: 50.0", "max_depth_m: 50.0\n  salinity: 35"))
    s = DesignSession.resume(path, fallback=paper)
    assert s.design is paper
    assert "salinity" in (tmp_path / "design.corrupt-1.yaml").read_text()


def test_load_text_opens_as_one_undoable_step(session: DesignSession, paper: Design, tmp_path: Path) -> None:
    other = replace(moved(paper, 6, 0.01), name="uploaded")
    session.load_text(dumps(other).encode("utf-8"), base_dir=tmp_path)
    assert session.design == other
    assert session.history_labels == ("open uploaded",)
    assert session.undo() and session.design == paper


@pytest.mark.parametrize(
    ("upload", "field"),
    [
        ("schema_version: 1\nname: [unclosed\n", ""),
        ("schema_version: 2\n", "schema_version"),
        (b"\xff\xfe not utf-8", "upload"),
    ],
)
def test_load_text_bad_upload_changes_nothing(
    session: DesignSession, tmp_path: Path, upload: str | bytes, field: str
) -> None:
    before = snapshot(session)
    with pytest.raises(DesignError) as err:
        session.load_text(upload, base_dir=tmp_path)
    assert err.value.field == field
    assert snapshot(session) == before


def box_stl(size_m: float) -> bytes:
    return mesh_bytes(trimesh.creation.box(extents=(size_m, size_m, size_m)), "stl")


def test_replace_hull_mesh_is_undoable_and_resumable(session: DesignSession, paper: Design) -> None:
    # A 0.1 m cube fits inside the paper vehicle's thrusters (the nearest sits 0.075 m below the centre).
    design = session.replace_hull_mesh(box_stl(0.1), file_name="uploads/box.stl", scale_m_per_unit=1.0)
    hull = design.hull
    assert hull.shape == "mesh" and hull.scale_m_per_unit == 1.0 and hull.centre_m == paper.hull.centre_m
    stored = Path(hull.mesh_file[0])
    assert stored.is_absolute() and stored.parent == session.working_file.parent / "meshes"
    assert stored.name.startswith("box-") and stored.suffix == ".stl"
    assert stored.read_bytes() == box_stl(0.1)
    assert session.analysis.hull.volume_m3 == pytest.approx(1e-3, rel=1e-6)
    assert session.history_labels == ("replace hull with box.stl",)
    # What a restarted studio would resume (read directly: this session still holds the working file).
    assert load_design(session.working_file) == design

    assert session.undo() and session.design == paper
    assert session.redo() and session.design == design


def test_replace_hull_mesh_with_thruster_inside_changes_nothing(session: DesignSession) -> None:
    before = snapshot(session)
    with pytest.raises(DesignError) as err:
        session.replace_hull_mesh(box_stl(0.3), file_name="big.stl", scale_m_per_unit=1.0)
    assert err.value.field.startswith("thrusters[")
    assert snapshot(session) == before
    assert not any((session.working_file.parent / "meshes").glob("*"))


@pytest.mark.parametrize(
    ("data", "name"), [(b"not a mesh at all" * 10, "hull.stl"), (box_stl(0.1), "hull.txt")]
)
def test_replace_hull_mesh_garbage_changes_nothing(session: DesignSession, data: bytes, name: str) -> None:
    before = snapshot(session)
    with pytest.raises(DesignError) as err:
        session.replace_hull_mesh(data, file_name=name, scale_m_per_unit=1.0)
    assert err.value.field == "hull.file"
    assert snapshot(session) == before
    assert not (session.working_file.parent / "meshes").exists()


def test_listeners_called_once_per_change_and_isolated(
    session: DesignSession, paper: Design, caplog: pytest.LogCaptureFixture
) -> None:
    seen: list[tuple[int, str]] = []
    later: list[str] = []

    def broken(s: DesignSession, label: str) -> None:
        raise RuntimeError("panel bug")

    session.subscribe(lambda s, label: seen.append((s.revision, label)))
    session.subscribe(broken)
    unsubscribe = session.subscribe(lambda s, label: later.append(label))
    with caplog.at_level(logging.ERROR, logger="studio.ui.session"):
        session.apply(moved(paper, 0, 0.01), label="move")
    session.undo()
    unsubscribe()
    session.redo()
    assert seen == [(1, "move"), (2, "undo move"), (3, "redo move")]
    assert later == ["move", "undo move"]
    assert session.design == moved(paper, 0, 0.01)
    assert "panel bug" in caplog.text


def test_concurrent_edits_are_serialised(paper: Design, tmp_path: Path) -> None:
    s = DesignSession(paper, working_file=tmp_path / "design.yaml")
    n_threads, n_edits, step_m = 8, 20, 1e-4
    start = threading.Barrier(n_threads)
    errors: list[BaseException] = []

    def worker(k: int) -> None:
        start.wait()
        try:
            for i in range(n_edits):
                s.edit(lambda d: moved(d, k, step_m), label=f"t{k}-{i}")
        except BaseException as err:  # noqa: BLE001 - reported by the assertion below
            errors.append(err)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert s.revision == n_threads * n_edits
    labels = s.history_labels
    assert len(labels) == n_threads * n_edits
    for k in range(n_threads):  # each thread's edits appear in its own order
        assert [x for x in labels if x.startswith(f"t{k}-")] == [f"t{k}-{i}" for i in range(n_edits)]
    for k in range(n_threads):  # no edit was lost
        got = s.design.thrusters[k].position_m[0]
        assert got == pytest.approx(paper.thrusters[k].position_m[0] + n_edits * step_m, abs=1e-12)
    assert load_design(s.working_file) == s.design
    while s.undo():
        pass
    assert s.design == paper


def test_a_slow_listener_does_not_hold_up_other_edits(paper: Design, tmp_path: Path) -> None:
    """Listeners run after the session lock is released: while one tab's refresh is stuck, another tab's edit
    is made, and every change still reaches every listener once, in order."""
    s = DesignSession(paper, working_file=tmp_path / "design.yaml")
    inside, release = threading.Event(), threading.Event()
    seen: list[str] = []

    def slow(_s: DesignSession, label: str) -> None:
        seen.append(label)
        if label == "first":
            inside.set()
            release.wait(60.0)

    s.subscribe(slow)
    first = threading.Thread(target=lambda: s.edit(lambda d: moved(d, 0, 0.001), label="first"))
    first.start()
    assert inside.wait(60.0)
    second = threading.Thread(target=lambda: s.edit(lambda d: moved(d, 1, 0.001), label="second"))
    second.start()
    second.join(60.0)
    made = not second.is_alive() and s.revision == 2  # made while the first listener still runs
    release.set()
    first.join(60.0)
    second.join(60.0)
    assert made
    assert seen == ["first", "second"]  # the stuck thread delivered the second change after its own
    assert load_design(s.working_file) == s.design


def test_edits_committed_without_delivery_are_told_in_order_at_the_next_delivery(
    session: DesignSession, paper: Design
) -> None:
    seen: list[tuple[str, int]] = []
    session.subscribe(lambda s, label: seen.append((label, s.revision)))
    for k in range(3):
        session.edit(lambda d, k=k: moved(d, 0, 0.01 * (k + 1)), label=f"drag {k}", deliver=False)
    # Committed: current, saved and undoable, but nobody told yet.
    assert session.revision == 3 and session.history_labels == ("drag 0", "drag 1", "drag 2")
    assert load_design(session.working_file) == session.design
    assert seen == []
    session.deliver()
    # Each change is told, oldest first; each listener reads the state as it is now (the latest).
    assert seen == [("drag 0", 3), ("drag 1", 3), ("drag 2", 3)]
    session.deliver()  # nothing left to tell
    assert len(seen) == 3
    assert session.undo() and seen[-1] == ("undo drag 2", 4)  # an undo right after keeps the order


def test_undo_and_redo_reuse_the_analysis_of_a_recent_design(session: DesignSession, paper: Design) -> None:
    first = session.analysis
    session.apply(moved(paper, 0, 0.01), label="nudge")
    nudged = session.analysis
    assert session.undo() and session.analysis is first  # its costly report parts are computed once
    assert session.redo() and session.analysis is nudged
    assert session.analysis.design == session.design


def test_undo_analyses_afresh_when_the_hull_model_changed_since(
    session: DesignSession, paper: Design, monkeypatch: pytest.MonkeyPatch
) -> None:
    import studio.ui.session as module
    from studio.vehicle.analysis import analyze

    first = session.analysis
    session.apply(moved(paper, 0, 0.01), label="nudge")
    # A new hull model for the same hull (as when a boundary-element added mass lands in the cache): the
    # kept analysis is of the old one, so undo must not reuse it.
    fresh = analyze(paper).hull
    newer = replace(fresh, volume_m3=fresh.volume_m3)
    monkeypatch.setattr(module, "vehicle_hull", lambda design: newer)
    monkeypatch.setattr(module, "analyze", lambda design: replace(analyze(design), hull=newer))
    assert session.undo()
    assert session.analysis is not first and session.analysis.hull is newer
    assert session.analysis.design == paper
