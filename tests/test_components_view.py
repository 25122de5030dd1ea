"""The Components tab and the components in the scene, driven from Python through one real tab (a websocket
client, no browser): a drag's preview shows the moved balance without an undo step and its release commits
one; numbers, rename, add, remove and mirror go through the session (undoable); refusals name the field."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from studio.ui.panels.components import balance_lines
from studio.vehicle import component_edits as ce
from studio.vehicle.analysis import analyze


def _balance(view) -> str:
    return view.panel.balance.content


def test_the_drag_preview_shows_the_moved_balance_and_the_release_commits_one_step(studio, tab) -> None:
    view = tab.components
    view.pick("battery")
    assert view.gizmo is not None and tab.selected is None  # the thruster's gizmo gave way
    before = _balance(view)
    revision = studio.session.revision
    seq = view.drags.submit("battery", np.array([-0.1, 0.0, 0.05]), release=False)
    assert view.drags.wait_idle()
    assert studio.session.revision == revision and not studio.session.can_undo  # a preview commits nothing
    expected = analyze(ce.move_component(studio.session.design, "battery", (-0.1, 0.0, 0.05))[0])
    assert _balance(view) != before
    for label, text in balance_lines(expected):  # the numbers of the moved layout, as the report's
        assert text.replace("−", "&minus;") in _balance(view) or text in _balance(view), label
    assert view.panel.position.value == pytest.approx((-0.1, 0.0, 0.05))
    assert seq > 0
    view.drags.submit("battery", np.array([-0.1, 0.0, 0.05]), release=True)
    assert view.drags.wait_idle()
    assert studio.session.can_undo
    assert ce.component(studio.session.design, "battery").position_m == pytest.approx((-0.1, 0.0, 0.05))
    assert "dragged battery" in tab.verdict.status.content
    tab.undo()
    assert ce.component(studio.session.design, "battery").position_m == pytest.approx((0.0, 0.0, 0.05))
    assert view.panel.position.value == pytest.approx((0.0, 0.0, 0.05))


def test_a_drag_out_of_the_hull_stops_at_it(studio, tab) -> None:
    view = tab.components
    view.pick("battery")
    view.drags.submit("battery", np.array([0.0, 0.0, 0.5]), release=True)
    assert view.drags.wait_idle()
    z = ce.component(studio.session.design, "battery").position_m[2]
    assert 0.09 < z <= 0.101
    assert "stopped at the hull" in tab.verdict.status.content
    assert view.gizmo is not None and view.gizmo.position[2] == pytest.approx(z)


def test_numbers_rename_add_mirror_remove_are_undoable_steps(studio, tab) -> None:
    view = tab.components
    original = studio.session.design
    view.pick("battery")
    view.apply(
        "battery",
        {
            "kind": "battery",
            "mass_kg": 3.0,
            "position_m": (0.02, 0.0, 0.04),
            "shape": "box",
            "size_m": (0.1, 0.06, 0.04),
            "mount": "internal",
        },
    )
    battery = ce.component(studio.session.design, "battery")
    assert (battery.kind, battery.shape, battery.position_m) == ("battery", "box", (0.02, 0.0, 0.04))
    view.rename("battery", "main pack")
    assert view.selected == "main pack" and view.panel.pick.value == "main pack"
    view.add("ballast")
    assert view.selected == "ballast"
    mass = studio.session.design.mass.mass_kg
    view.apply(
        "ballast",
        {
            "kind": "ballast",
            "mass_kg": 0.25,
            "position_m": (0.0, 0.05, 0.06),
            "shape": "point",
            "size_m": None,
            "mount": "internal",
        },
    )
    assert studio.session.design.mass.mass_kg == pytest.approx(mass + 0.15)
    view.mirror("ballast")
    assert view.selected == "ballast-mirror"
    assert ce.component(studio.session.design, "ballast-mirror").position_m == pytest.approx(
        (0.0, -0.05, 0.06)
    )
    view.remove("ballast-mirror")
    assert view.selected is None
    for _ in range(6):
        tab.undo()
    assert studio.session.design == original
    assert view.panel.pick.options == ("(none selected)", "battery", "electronics")


def test_a_refused_number_names_the_field_and_changes_nothing(studio, tab) -> None:
    view = tab.components
    view.pick("battery")
    design = studio.session.design
    view.apply(
        "battery",
        {
            "kind": "other",
            "mass_kg": 3.0,
            "position_m": (0.0, 0.0, 0.3),
            "shape": "point",
            "size_m": None,
            "mount": "internal",
        },
    )
    assert studio.session.design == design
    assert "mass.components[0].position_m" in view.panel.note.content
    assert "out of the hull" in view.panel.note.content
    assert view.panel.note.visible


def test_a_component_poking_out_of_a_smaller_hull_is_named(studio, tab) -> None:
    view = tab.components
    studio.session.edit(
        lambda d: dataclasses.replace(d, hull=dataclasses.replace(d.hull, height_m=0.08)),
        label="flatter hull",
    )
    assert view.panel.problems.visible
    assert "battery pokes" in view.panel.problems.content and "out of the hull" in view.panel.problems.content
    assert "electronics" not in view.panel.problems.content


def test_one_gizmo_at_a_time(tab) -> None:
    view = tab.components
    view.pick("battery")
    assert view.gizmo is not None and tab.gizmo is None
    tab.select("v-top-front")
    assert view.selected is None and view.gizmo is None and tab.gizmo is not None
    assert view.panel.pick.value == "(none selected)"
