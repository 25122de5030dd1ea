"""The studio's logic driven from Python through one real tab (a websocket client, no browser): edits,
drags, undo, mirror mode, the verdict, presets and uploads, and the live animation moving the vehicle."""

from __future__ import annotations

import dataclasses
import html
import math
import threading
from pathlib import Path

import numpy as np
import pytest
import trimesh

from studio.io.presets import PRESETS_DIR
from studio.physics.bem import bem_available
from studio.ui.panels.analysis import problems_html
from studio.ui.panels.verdict import verdict_html
from studio.vehicle.verdict import verdict

from .viser_client import ViserClient, wait_for


def _thruster(tab, name):
    return tab.design.thrusters[tab.design.thruster_names.index(name)]


def test_dragging_slides_on_the_hull_and_updates_the_verdict(studio, tab) -> None:
    name = "v-top-front"
    t0 = _thruster(tab, name)
    offset = studio.surface.offset_of(t0.position_m)
    assert studio.drag_release(
        name, np.array([0.05, 0.04, -0.2]), tab
    )  # dragged off the hull, up to starboard
    t1 = _thruster(tab, name)
    assert studio.surface.offset_of(t1.position_m) == pytest.approx(offset, rel=1e-3)  # stand-off kept
    assert t1.position_m != t0.position_m
    assert "dragged v-top-front" in tab.verdict.status.content
    tab.select(name)
    assert tab.thrusters.position.value == pytest.approx(t1.position_m)  # the boxes show where it is now
    assert tab.gizmo.position == pytest.approx(t1.position_m)
    assert studio.session.undo() and _thruster(tab, name) == t0
    assert tab.thrusters.position.value == pytest.approx(t0.position_m)  # and after undo, where it was


def test_removing_the_verticals_names_the_lost_dof_in_the_verdict(tab) -> None:
    for name in ("v-top-front", "v-top-aft", "v-bottom-starboard", "v-bottom-port"):
        tab.select(name)
        tab.delete()
    control = verdict(tab.analysis)[0]
    assert control.level == "error"
    for dof in ("heave", "roll", "pitch"):
        assert f"{dof} cannot be controlled" in control.text
        assert f"{dof} cannot be controlled" in tab.verdict.text.content
    assert "#c0141c" in tab.verdict.text.content  # red text, not an emoji
    assert set(tab.thrusters.pick.options) == {
        "h-front-starboard",
        "h-front-port",
        "h-aft-starboard",
        "h-aft-port",
    }


def test_mirror_mode_moves_the_twin_and_says_so(tab) -> None:
    tab.select("h-front-starboard")
    tab.thrusters.mirror.value = True
    port = _thruster(tab, "h-front-port")
    tab.apply_numbers((0.12, 0.16, 0.0), _thruster(tab, "h-front-starboard").direction)
    assert _thruster(tab, "h-front-port").position_m == pytest.approx((0.12, -0.16, 0.0))
    assert _thruster(tab, "h-front-port").direction == pytest.approx(port.direction)
    assert "h-front-starboard and h-front-port" in tab.verdict.status.content


def test_mirror_mode_says_when_the_twin_is_not_a_mirror_image_and_fixes_it(tab) -> None:
    tab.select("h-front-port")
    tab.thrusters.mirror.value = False
    tab.apply_numbers((0.11, -0.16, 0.0), _thruster(tab, "h-front-port").direction)  # port alone, off by 1 cm
    tab.select("h-front-starboard")
    tab.thrusters.mirror.value = True
    tab.thrusters.show(_thruster(tab, "h-front-starboard"))
    assert "is not h-front-starboard's mirror image" in tab.thrusters.mirror_note.content
    assert tab.thrusters.make_mirror.visible
    tab.make_twin_mirror()
    sb, port = _thruster(tab, "h-front-starboard"), _thruster(tab, "h-front-port")
    assert port.position_m == pytest.approx((sb.position_m[0], -sb.position_m[1], sb.position_m[2]))
    assert "mirror image" in tab.verdict.status.content


def test_a_bad_numeric_edit_is_refused_by_name_and_changes_nothing(tab) -> None:
    before = tab.design
    tab.select("h-aft-port")
    tab.apply_numbers((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    assert tab.design == before
    status = tab.verdict.status.content
    assert "inside the hull" in status and "'h-aft-port'" in status and "thrusters[" not in status


def test_a_thruster_typed_far_off_the_hull_is_flagged_and_can_be_snapped_back(studio, tab) -> None:
    tab.select("v-top-front")
    tab.apply_numbers((0.12, 0.0, -0.47), (0.0, 0.0, 1.0))  # 375 mm above its mount
    assert tab.thrusters.off_hull.visible and "mm off the hull" in tab.thrusters.off_hull.content
    tab.snap_selected()
    assert studio.surface.offset_of(_thruster(tab, "v-top-front").position_m) == pytest.approx(0.03, abs=1e-3)
    assert not tab.thrusters.off_hull.visible


def test_duplicating_a_centreline_thruster_offsets_the_copy(studio, tab) -> None:
    tab.select("v-top-front")
    tab.duplicate()
    copy = _thruster(tab, tab.selected)
    original = _thruster(tab, "v-top-front")
    assert tab.selected != "v-top-front" and copy.position_m != original.position_m
    assert np.linalg.norm(np.subtract(copy.position_m, original.position_m)) > 0.05
    assert "duplicated v-top-front as" in tab.verdict.status.content


def test_undo_says_what_it_undid(tab) -> None:
    tab.select("h-aft-port")
    tab.apply_numbers((-0.1, -0.16, 0.0), _thruster(tab, "h-aft-port").direction)
    tab.undo()
    assert tab.verdict.status.content == "undone: set h-aft-port by numbers"
    tab.redo()
    assert tab.verdict.status.content == "redone: set h-aft-port by numbers"


def test_open_a_preset_and_the_fields_follow(tab) -> None:
    tab.select("v-top-front")
    tab.file_ops.open_preset("vectored-6-rov")
    assert tab.design.name == "vectored-6-rov"
    assert "pitch cannot be controlled" in tab.verdict.text.content
    # The selection is a thruster of the new design and the boxes show that thruster.
    assert tab.selected in tab.design.thruster_names
    assert tab.thrusters.pick.value == tab.selected
    assert tab.thrusters.position.value == pytest.approx(_thruster(tab, tab.selected).position_m)
    assert tab.studio.session.undo() and tab.design.name == "paper-oval-hover"


def test_a_broken_upload_is_refused_in_red_and_keeps_the_design(tab) -> None:
    before = tab.design
    tab.file_ops.upload_design("bad.yaml", b"schema_version: 1\nname: [broken\n")
    assert tab.design == before
    assert "Not opened" in tab.files.status.content and "unchanged" in tab.files.status.content


def test_an_uploaded_hull_that_swallows_a_thruster_is_offered_a_re_seat(studio, tab) -> None:
    capsule = trimesh.creation.capsule(height=0.34, radius=0.105)
    capsule.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)))
    tab.file_ops.upload_mesh("capsule.stl", capsule.export(file_type="stl"))
    assert tab.design.hull.shape != "mesh"  # not applied yet
    assert tab.files.reseat.visible and "Re-seat" in tab.files.reseat_note.content
    before = tab.design
    tab.file_ops.accept_reseat()
    after = tab.design
    assert after.hull.shape == "mesh" and "re-seated" in tab.files.status.content
    assert studio.session.history_labels[-1].startswith("replace hull with capsule.stl")
    assert studio.session.undo() and tab.design == before  # one undo step


def test_the_problems_are_coloured_text(tab) -> None:
    text = problems_html(tab.analysis)
    assert "🟠" not in text and "🔴" not in text and "#b35c00" in text  # the preset's jets, in orange


def test_the_verdict_has_no_minus_zero_and_says_remove(studio, tab) -> None:
    import dataclasses

    heavy = dataclasses.replace(tab.design, mass=dataclasses.replace(tab.design.mass, mass_kg=14.0))
    studio.session.apply(heavy, label="lighter")
    html = verdict_html(tab.analysis)
    assert (
        "floats up" in html and "add" in html and "remove" in html and "−0" not in html and "-0 " not in html
    )


def test_hull_fields_follow_undo(studio, tab) -> None:
    tab.apply_hull(
        {
            "shape": "cylinder",
            "dimensions": {"length_m": 0.5, "diameter_m": 0.18, "ends": "rounded"},
            "mass_kg": tab.design.mass.mass_kg,
            "cg_m": None,
        }
    )
    assert tab.design.hull.shape == "cylinder", tab.verdict.status.content
    assert tab.hull.shape.value == "cylinder" and not tab.hull.dims["width_m"].visible
    studio.session.undo()
    assert tab.hull.shape.value == "oval" and tab.hull.dims["width_m"].visible
    assert tab.hull.dims["length_m"].value == pytest.approx(0.52)
    assert not tab.hull.dims["diameter_m"].visible  # fields an oval does not take are hidden


def test_each_tab_keeps_its_own_selection(studio, tab) -> None:
    other = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}")
    try:
        assert wait_for(lambda: len(studio.tabs) >= 2, timeout_s=60.0)
        second = next(t for t in studio.tabs.values() if t is not tab)
        tab.select("v-top-aft")
        second.select("h-aft-port")
        assert tab.selected == "v-top-aft" and tab.thrusters.pick.value == "v-top-aft"
        assert second.selected == "h-aft-port" and second.thrusters.pick.value == "h-aft-port"
        # The design is shared: the second tab's edit shows in the first tab's fields.
        second.select("v-top-aft")
        second.apply_numbers((-0.12, 0.0, -0.096), (0.0, 0.0, 1.0))
        assert tab.thrusters.position.value == pytest.approx((-0.12, 0.0, -0.096))
    finally:
        other.close()


def test_the_animation_moves_the_vehicle_node(studio, tab) -> None:
    studio.sim_set(drive="wrench, attitude held", wrench=[15.0, 0, 0, 0, 0, 0])
    start = np.array(studio.scene.vehicle.position)
    moved = threading.Event()
    original = studio.runner.on_frame

    def both(frame) -> None:
        original(frame)
        if np.array(studio.scene.vehicle.position)[0] > start[0] + 0.01:
            moved.set()

    studio.runner.on_frame = both
    # On a fresh clone the simulator's kernels compile first (~130 s of CPU, warmup.py): wait on that state.
    assert studio.sim_ready.wait(timeout=900.0)
    studio.sim_play()
    assert moved.wait(timeout=60.0)
    assert wait_for(lambda: "Wh used" in tab.simulate.status.content)  # the run's power and energy, in view
    studio.sim_pause()
    assert tab.simulate.status.content == "paused"
    frame = studio.live.frame()
    assert frame.power_w is not None and frame.power_w > 0.0
    assert frame.energy_wh is not None and frame.energy_wh > 0.0
    studio.sim_reset()
    assert np.allclose(studio.scene.vehicle.position, (0.0, 0.0, 0.0))
    assert studio.live.frame().energy_wh == 0.0  # Reset starts the count again


def test_saturation_is_notified_once_per_kind(studio, tab, monkeypatch) -> None:
    sent = []
    monkeypatch.setattr(studio, "_notify", lambda kind, title, body, color: sent.append(kind))
    studio.live.drive_wrench(np.array([500.0, 0, 0, 0, 0, 0]))
    for _ in range(3):
        studio._warn_on_changes(studio.live.advance(0.2))
    assert sent == ["saturated"]


def test_envelopes_are_drawn_beside_the_vehicle_with_their_scale(studio, tab) -> None:
    studio.set_scene_options(envelopes=True)
    studio.flush_scene()
    labels = [h for h in studio.scene.envelope_handles if hasattr(h, "text")]
    assert any("surge" in h.text and " N" in h.text for h in labels)
    assert any("yaw" in h.text and "N·m" in h.text for h in labels)
    assert tab.hull.envelopes.value  # every tab's box shows it
    studio.set_scene_options(envelopes=False)
    studio.flush_scene()
    assert studio.scene.envelope_handles == []


def test_drag_preview_shows_the_verdict_without_an_undo_step(studio, tab) -> None:
    revision = studio.session.revision
    tab.select("v-top-front")
    a = studio.preview_drag("v-top-front", np.array([0.02, 0.03, -0.2]), None, tab)
    assert a is not None
    assert studio.session.revision == revision and not studio.session.can_undo
    moved = a.design.thrusters[a.design.thruster_names.index("v-top-front")].position_m
    assert tab.thrusters.position.value == pytest.approx(moved)  # the boxes follow the drag
    # The name rides on the highlight (its child), just above it.
    assert tab.highlight.position == pytest.approx(moved)
    assert np.add(tab.highlight.position, tab.label.position) == pytest.approx(
        np.add(moved, (0.0, 0.0, -0.06))
    )


def test_add_thruster_puts_it_on_top_of_the_hull(studio, tab) -> None:
    n = len(tab.design.thrusters)
    tab.add_thruster()
    d = tab.design
    assert len(d.thrusters) == n + 1 and tab.selected == d.thrusters[-1].name
    new = d.thrusters[-1]
    assert new.direction == (0.0, 0.0, 1.0) and new.position_m[2] < -0.09
    assert studio.surface.offset_of(new.position_m) > 0.0


def test_the_pose_target_follows_its_numbers(studio, tab) -> None:
    studio.sim_set(drive="pose target", target_pos=[0.5, 0.2, 0.1])
    assert studio.target.visible and np.allclose(studio.target.position, (0.5, 0.2, 0.1))
    # The run takes the setting once its kernels are loaded (a second or two even on a warm cache; CI
    # once asserted this before, on a loaded machine).
    assert studio.sim_ready.wait(timeout=900.0)
    assert studio.live.mode == 2 and np.allclose(studio.live.target_pos, (0.5, 0.2, 0.1))
    assert tab.simulate.drive.value == "pose target"  # every tab's panel shows the shared setting
    studio.sim_set(drive="wrench, attitude held")
    assert not studio.target.visible


def test_the_pose_targets_marker_shows_while_the_simulator_is_prepared(
    tmp_path, simulator_compiled, monkeypatch
) -> None:
    """Choosing the pose target while the simulator's kernels still load shows its marker at once, where the
    numbers say; the run takes the setting when it is ready. The real warm-up, held until the check is done
    (before, the marker stayed hidden until the kernels were loaded)."""
    from studio.ui import warmup

    from .conftest import close_studio, studio_in

    release = threading.Event()
    real = warmup.exercise

    def held(analysis, on_part=None) -> None:
        assert release.wait(timeout=60.0)
        real(analysis, on_part)

    monkeypatch.setattr(warmup, "exercise", held)
    st = studio_in(tmp_path)
    try:
        st.sim_set(drive="pose target", target_pos=[0.4, -0.1, 0.2])
        assert not st.sim_ready.is_set()
        assert st.target.visible and np.allclose(st.target.position, (0.4, -0.1, 0.2))
        st.sim_set(target_pos=[0.3, 0.0, 0.1])
        assert np.allclose(st.target.position, (0.3, 0.0, 0.1))
        release.set()
        assert st.sim_ready.wait(timeout=900.0)
        assert st.live.mode == 2 and np.allclose(st.live.target_pos, (0.3, 0.0, 0.1))
        st.sim_set(drive="wrench, attitude held")
        assert not st.target.visible and st.live.mode != 2
    finally:
        release.set()
        close_studio(st)


def test_open_the_default_vehicle(tab) -> None:
    tab.file_ops.open_preset("vectored-6-rov")
    tab.file_ops.open_default()
    assert tab.design.name == "paper-oval-hover"


def test_presets_list_from_the_copied_folder(studio, tab) -> None:
    assert "paper-oval-hover" in tab.files.preset.options
    assert studio.presets_dir == PRESETS_DIR


@pytest.mark.bem
@pytest.mark.skipif(not bem_available(), reason='needs the bem extra: pip install "auv-studio[bem]"')
def test_an_uploaded_mesh_gets_its_boundary_element_added_mass_with_progress(
    studio, tab, tmp_path, monkeypatch
) -> None:
    from studio.vehicle.mesh_added_mass import CACHE_ENV

    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "bem-cache"))  # a cold cache: the solve must run
    said: list[str] = []
    real_say = tab.say
    monkeypatch.setattr(tab, "say", lambda text: (said.append(text), real_say(text)))
    # A capsule that holds every thruster of the preset clear of it, coarse enough to solve in seconds;
    # its odd length makes its content (the cache key) new to this process too.
    capsule = trimesh.creation.capsule(height=0.2713, radius=0.07, count=[24, 12])
    capsule.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)))
    tab.file_ops.upload_mesh("capsule.stl", capsule.export(file_type="stl"))
    if tab.files.reseat.visible:
        tab.file_ops.accept_reseat()
    assert tab.design.hull.shape == "mesh"
    assert wait_for(lambda: studio.session.analysis.hull.added_mass_source.kind == "bem", timeout_s=180.0), (
        said
    )
    source = studio.session.analysis.hull.added_mass_source
    assert source.panels and source.panels > 100 and source.solver.startswith("capytaine")
    assert any("%" in s and "boundary-element added mass" in s for s in said), said  # progress, in words
    assert wait_for(lambda: "panels" in tab.hull.added_mass_note.content, timeout_s=10.0)
    assert studio.session.history_labels[-1].startswith("replace hull with capsule.stl")  # no undo step added
    assert studio.report_shown()  # the report follows from its own thread
    assert "boundary-element" in tab.analysis_panel.report.content  # the report says where it came from


# ---------------------------------------------------------------- issue 22: typed numbers, duplicates, words


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("-0.12", -0.12),
        ("-.5", -0.5),
        ("1e-3", 0.001),
        ("-0", 0.0),
        ("0.", 0.0),
        (",5", 0.5),
        ("0,25", 0.25),
        ("\u22120.5", -0.5),
        (" +2 ", 2.0),
        ("1E3", 1000.0),
    ],
)
def test_every_shape_of_a_typed_number_is_read_as_meant(text: str, value: float) -> None:
    from studio.ui.widgets import parse_number

    parsed = parse_number(text)
    assert parsed == value and math.copysign(1.0, parsed) == math.copysign(1.0, value + 0.0)  # never -0


@pytest.mark.parametrize(
    "text", ["", "-", ".", "-.", "1e", "1e-", "1,000.5", "1.2.3", "inf", "nan", "0x10", "1e999"]
)
def test_an_unfinished_or_foreign_number_is_refused_in_words(text: str) -> None:
    from studio.ui.widgets import parse_number

    with pytest.raises(ValueError, match=r"empty|not a complete number|too large"):
        parse_number(text)


def test_numbers_in_words_have_a_precision_a_unit_and_no_minus_zero() -> None:
    from studio.errors import number_text, position_text, quantity_text, vector_text

    assert position_text([-0.0005328577438445363, 0.0, 0.01]) == "(\u22120.5, 0.0, 10.0) mm"
    assert position_text([-0.00001, -0.0, 0.0]) == "(0.0, 0.0, 0.0) mm"
    assert vector_text([-0.001, 1.234, -2.0], "m", 2) == "(0.00, 1.23, \u22122.00) m"
    assert quantity_text(-0.04, "mm") == "0.0 mm"
    assert [number_text(v, 4) for v in (-0.12, -0.00004, 0.2, 3.0, 0.52)] == [
        "-0.12",
        "0",
        "0.2",
        "3",
        "0.52",
    ]


def test_a_box_keeps_what_is_typed_until_it_is_committed(studio, tab) -> None:
    tab.select("v-top-front")
    z = tab.thrusters.position.boxes[2]
    z.handle.value = "-0"  # half-way through typing "-0.12"
    tab.refresh(tab.analysis, "")  # another tab's edit arrives
    assert z.text == "-0"  # not overwritten
    z.handle.value = "-0.12"
    tab.thrusters.commit()
    assert _thruster(tab, "v-top-front").position_m[2] == -0.12
    assert z.text == "-0.12" and not z.typing
    z.handle.value = "-"
    before = tab.design
    tab.thrusters.commit()
    assert tab.design == before
    assert z.error.visible and "position z (m): '-' is not a complete number" in html.unescape(
        z.error.content
    )


def test_a_duplicate_whose_mirror_place_is_taken_goes_to_a_free_place_and_says_where() -> None:
    from studio.geometry.surface import HullSurface
    from studio.io.presets import load_preset
    from studio.vehicle.analysis import analyze
    from studio.vehicle.edits import duplicate_thruster, thruster_size_m

    design = load_preset()
    surface = HullSurface(analyze(design).hull.mesh)
    new, copy = duplicate_thruster(design, "h-aft-port", surface)
    made = new.thrusters[-1]
    assert made.name == copy.name and not copy.mirror
    gaps = [np.linalg.norm(np.subtract(made.position_m, t.position_m)) for t in design.thrusters]
    assert min(gaps) >= thruster_size_m(made)  # 100 mm, the T200's nozzle
    assert surface.offset_of(made.position_m) == pytest.approx(
        surface.offset_of(design.thrusters[design.thruster_names.index("h-aft-starboard")].position_m),
        abs=2e-3,
    )
    assert "its mirror image is taken by h-aft-starboard" in copy.said and ") mm" in copy.said
    # Without the twin, the copy is the mirror image itself.
    alone = dataclasses.replace(
        design, thrusters=tuple(t for t in design.thrusters if t.name != "h-aft-starboard")
    )
    _, copy = duplicate_thruster(alone, "h-aft-port", surface)
    assert copy.mirror and copy.position_m == (-0.1, 0.15, 0.0) and copy.said.endswith("its mirror image")


def test_a_renamed_thruster_stays_selected_and_a_deleted_one_falls_back() -> None:
    from studio.io.presets import load_preset
    from studio.ui.tab import _followed
    from studio.vehicle.edits import delete_thruster, rename_thruster

    design = load_preset()
    renamed = rename_thruster(design, "v-top-aft", "v-top-rear")
    assert _followed("v-top-aft", design, renamed) == "v-top-rear"
    assert _followed("h-aft-port", design, renamed) == "h-aft-port"
    assert _followed(None, design, renamed) is None
    assert _followed("v-top-aft", design, delete_thruster(design, "v-top-aft")) == design.thruster_names[0]


def test_the_hull_tab_reads_a_myring_hull_with_its_tail_angle_in_degrees(tab) -> None:
    panel = tab.hull
    panel.shape.value = "myring"
    panel._shape_changed()
    assert panel.dims["nose_length_m"].visible and not panel.dims["width_m"].visible
    typed = {
        "nose_length_m": "0.191",
        "mid_length_m": "0.654",
        "tail_length_m": "0.541",
        "diameter_m": "0.191",
        "nose_exponent": "2",
        "tail_half_angle_rad": "25",
    }
    for key, text in typed.items():
        panel.dims[key].handle.value = text
    fields = panel.read()
    assert fields["shape"] == "myring"
    assert fields["dimensions"]["tail_half_angle_rad"] == pytest.approx(math.radians(25.0))
    assert fields["dimensions"]["nose_length_m"] == pytest.approx(0.191)


def test_an_uploaded_step_hull_replaces_the_hull_as_its_stl_would(studio, tab) -> None:
    pytest.importorskip("cascadio")
    from tests.step_files import faceted_step_bytes

    oval = trimesh.load_mesh(Path(__file__).resolve().parents[1] / "meshes" / "paper-oval.stl")
    in_mm = oval.copy()
    in_mm.apply_scale(1000.0)
    tab.file_ops.upload_mesh("oval hull.step", faceted_step_bytes(in_mm))
    assert tab.design.hull.shape == "mesh", tab.files.status.content
    assert tab.design.hull.file is not None and tab.design.hull.file.endswith(".step")
    assert tab.analysis.hull.volume_m3 == pytest.approx(float(oval.volume), rel=1e-9)
    tab.file_ops.upload_mesh("hull.iges", b"IGES")
    assert "export the hull from your CAD tool as STEP" in html.unescape(tab.files.status.content)


def test_a_refused_release_puts_the_tab_back_on_the_design(studio, tab, monkeypatch) -> None:
    import studio.ui.studio_drags as module
    from studio.errors import DesignError

    name = "v-top-front"
    tab.select(name)
    t0 = _thruster(tab, name)
    before = studio.session.revision
    a = studio.preview_drag(name, np.array([0.05, 0.06, -0.2]), None, tab)  # the pointer moved it
    assert a is not None and tab.highlight.position != pytest.approx(t0.position_m)
    tab.gizmo.position = (0.05, 0.06, -0.2)  # where the page's gizmo was let go

    def refused(*_args, **_kwargs):
        raise DesignError("thrusters[0].position_m", "refused here")

    monkeypatch.setattr(module.edits, "move_thruster", refused)
    assert not studio.drag_release(name, np.array([0.05, 0.06, -0.2]), tab)
    assert studio.session.revision == before  # nothing committed
    # The gizmo, the marker, the boxes and the verdict are the design's again, not the preview's.
    assert tab.gizmo.position == pytest.approx(t0.position_m)
    assert tab.highlight.position == pytest.approx(t0.position_m)
    assert tab.thrusters.position.value == pytest.approx(t0.position_m)
    assert tab.verdict.text.content == verdict_html(studio.session.analysis)
    assert "Not applied" in tab.verdict.status.content and "refused here" in tab.verdict.status.content


def test_drags_released_in_a_burst_are_each_one_undo_step_and_every_tab_shows_the_last(studio, tab) -> None:
    names = ("v-top-front", "h-front-starboard", "v-top-aft")
    start = {n: _thruster(tab, n).position_m for n in names}
    for n in names:  # committed by the drag worker's half, the tabs not yet refreshed
        assert studio._commit_release(n, np.add(start[n], (0.02, 0.02, 0.0)), tab)
    studio._drags_settled()
    assert studio.session.history_labels[-3:] == tuple(f"drag {n}" for n in names)
    tab.select("v-top-aft")
    assert tab.gizmo.position == pytest.approx(_thruster(tab, "v-top-aft").position_m)
    assert tab.verdict.text.content == verdict_html(studio.session.analysis)
    assert studio.report_shown()
    for n in reversed(names):  # undone in the opposite order, each to where it was
        assert studio.session.undo() and _thruster(tab, n).position_m == start[n]


def test_a_pick_waits_for_a_refresh_of_the_same_tab_to_finish(studio, tab) -> None:
    # A refresh (on the thread that committed a change) and a pick (on viser's pool) both place the gizmo:
    # run together they left it on the thruster picked before. The pick waits while the tab is held.
    tab.select("v-top-front")
    picked = threading.Event()
    with tab._lock:  # as a refresh of this tab holds it
        worker = threading.Thread(target=lambda: (tab.select("h-front-starboard"), picked.set()))
        worker.start()
        assert not picked.wait(0.5)
        assert tab.selected == "v-top-front" and tab.gizmo.name == "/vehicle/drag/v-top-front"
    assert picked.wait(30.0)
    worker.join(30.0)
    assert tab.selected == "h-front-starboard" and tab.gizmo.name == "/vehicle/drag/h-front-starboard"


def test_a_pick_that_arrived_survives_a_refresh_before_its_callback(studio, tab) -> None:
    # viser sets the pick list's value when the message arrives and runs its callback later; a refresh in
    # between wrote the old selection back, the callback then read it, and the pick was lost (the
    # two-tab drag test's "no gizmo came within 30 s"). Played here in that order, on the real handles.
    tab.select("v-top-front")
    tab.thrusters.pick.value = "h-front-starboard"  # as viser does on the message, before any callback
    tab.refresh(studio.session.analysis, "another tab's edit")
    assert tab.thrusters.pick.value == "h-front-starboard"  # not written back to v-top-front
    tab.select(tab.thrusters.pick.value)  # what the callback does with it
    assert tab.selected == "h-front-starboard" and tab.gizmo.name == "/vehicle/drag/h-front-starboard"
    # Once shown, the studio writes the list again: a selection made elsewhere shows.
    tab.select("v-top-aft")
    assert tab.thrusters.pick.value == "v-top-aft"


def test_a_tab_that_leaves_while_it_is_refreshed_is_not_an_error(studio, tab, monkeypatch, caplog) -> None:
    """The tab's websocket closes while the studio refreshes it (its GUI is gone, viser raises): the other
    tabs are refreshed and nothing is logged as a failure; a tab still there that fails is logged."""
    import logging

    from tests.viser_client import ViserClient, wait_for

    other = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}")
    assert wait_for(lambda: len(studio.tabs) >= 2, timeout_s=60.0)
    refreshed = []

    def leaves(*_a, **_k) -> None:
        tab.ws.close()
        assert wait_for(lambda: tab.client.client_id not in studio.tabs, timeout_s=30.0)
        raise RuntimeError("the tab's GUI is gone")

    monkeypatch.setattr(tab, "refresh", leaves)
    view = next(v for v in studio.tabs.values() if v is not tab)
    monkeypatch.setattr(view, "refresh", lambda *a, **k: refreshed.append(a[1]))
    with caplog.at_level(logging.ERROR, logger="studio"):
        studio._on_change("moved")
    assert refreshed == ["moved"]
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR]

    def fails(*_a, **_k) -> None:
        raise RuntimeError("a real failure")

    monkeypatch.setattr(view, "refresh", fails)
    with caplog.at_level(logging.ERROR, logger="studio"):
        studio._on_change("moved again")
    assert any("refreshing tab" in r.getMessage() for r in caplog.records)
    other.close()
