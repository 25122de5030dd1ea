"""The hull's size handles in one real tab (a websocket client, no browser): a drag's preview shows the
resized vehicle's volume and net buoyancy without an undo step, its release commits the same edit
(re-seats included) as one, undo restores it; a refused size says so and changes nothing; a mesh hull has
no handles and says why."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from studio.geometry.surface import HullSurface
from studio.ui.hull_handles import HANDLE_ROOT, hull_size_html
from studio.vehicle import edits
from studio.vehicle import hull_edits as he
from studio.vehicle.analysis import analyze, vehicle_hull


def _on(tab):
    view = tab.hull_handles
    view.enabled.value = True  # as a tick in the page; from Python the callback sees no client
    view.show(tab.analysis)
    return view


def test_the_handles_come_with_the_tick_and_sit_on_the_hull(studio, tab) -> None:
    view = tab.hull_handles
    assert view.gizmos == {}  # unticked: none
    _on(tab)
    expected = {h.kind: h.position_m for h in he.hull_handles(studio.session.design.hull)}
    assert set(view.gizmos) == {"length", "width", "height"}
    for kind, gizmo in view.gizmos.items():
        assert tuple(gizmo.position) == pytest.approx(expected[kind])
        assert gizmo.name == f"{HANDLE_ROOT}/{kind}"
    assert "auv-hull-size-volume" in view.sizes.content and view.sizes.visible


def test_a_length_drag_previews_then_commits_one_undo_step(studio, tab) -> None:
    view = _on(tab)
    design = studio.session.design
    revision = studio.session.revision
    view.drags.submit("length", np.array([0.36, 0.0, 0.0]), release=False)
    assert view.drags.wait_idle()
    assert studio.session.design == design and studio.session.revision == revision  # nothing committed
    expected, _ = he.resize_hull(design, "length", 0.36)
    a = analyze(expected)
    assert view.sizes.content == hull_size_html(a, dragging=True)  # the resized vehicle's numbers
    assert "not applied yet" in view.sizes.content
    assert view._preview_mesh is not None
    view.drags.submit("length", np.array([0.36, 0.0, 0.0]), release=True)
    assert view.drags.wait_idle()
    assert studio.session.design == expected
    assert studio.session.undo_label() == "drag the hull's length"
    assert view._preview_mesh is None
    assert view.sizes.content == hull_size_html(studio.session.analysis)
    assert tuple(view.gizmos["length"].position) == pytest.approx((0.36, 0.0, 0.0))
    assert tab.verdict.status.content.startswith("dragged the hull's length to 0.620 m")
    tab.undo()
    assert studio.session.design == design and not studio.session.can_undo
    assert tuple(view.gizmos["length"].position) == pytest.approx((0.26, 0.0, 0.0))


def test_a_refused_size_says_so_and_changes_nothing(studio, tab) -> None:
    view = _on(tab)
    design = studio.session.design
    view.drags.submit("height", np.array([0.0, 0.0, 0.01]), release=False)
    assert view.drags.wait_idle()
    assert "below the 50 mm a handle allows" in view.note.content and view.note.visible
    view.drags.submit("height", np.array([0.0, 0.0, 0.01]), release=True)
    assert view.drags.wait_idle()
    assert studio.session.design == design and not studio.session.can_undo
    assert "Not applied" in tab.verdict.status.content and "hull.height_m" in view.note.content
    assert tuple(view.gizmos["height"].position) == pytest.approx((0.0, 0.0, 0.1))  # back on the hull


def test_a_mesh_hull_has_no_handles_and_says_why(studio, tab, tmp_path) -> None:
    import trimesh

    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.5, 0.25, 0.2)).export(path)
    view = _on(tab)
    mesh = dataclasses.replace(
        studio.session.design.hull,
        shape="mesh",
        length_m=None,
        width_m=None,
        height_m=None,
        file=str(path),
        scale_m_per_unit=1.0,
    )

    def change(design):
        new = dataclasses.replace(design, hull=mesh)
        old, box = (HullSurface(vehicle_hull(d).mesh) for d in (design, new))
        return edits.reseat_thrusters(new, old, box)[0]  # as the upload's re-seat offer does

    ok, message, _ = studio.edit(change, "mesh hull")
    assert ok, message
    assert view.gizmos == {}
    assert "A mesh hull has no size handles" in view.note.content and view.note.visible


def test_apply_in_the_hull_panel_re_seats_the_thrusters_in_the_same_step(studio, tab) -> None:
    design = studio.session.design
    tab.apply_hull(
        {
            "shape": "oval",
            "dimensions": {"length_m": 0.52, "width_m": 0.4, "height_m": 0.3},
            "mass_kg": design.mass.mass_kg,
            "cg_m": None,
        }
    )
    new = studio.session.design
    assert new.hull.width_m == 0.4, tab.verdict.status.content
    assert new.thrusters == he.replace_hull(design, new.hull)[0].thrusters  # on the new surface
    assert "re-seated" in tab.verdict.status.content
    studio.session.undo()
    assert studio.session.design == design and not studio.session.can_undo  # one step
