"""A component's and a hull handle's gizmo held in the page stay under the pointer when another tab's
commit refreshes every tab, as a thruster's does (tests/browser/test_drag_race.py): the refresh put the
held gizmo — and the dragged component, the sizes a handle's drag shows — back on the committed
design while the mouse was down (they jumped under the pointer), and the release then lands where the
pointer let go, on top of the other tab's edit."""

from __future__ import annotations

import dataclasses

import numpy as np

from studio.vehicle import component_edits as ce
from studio.vehicle import hull_edits as he
from tests.viser_client import ViserClient, wait_for

from .conftest import open_studio
from .page_js import FRAMES, SHOWS, press_and_move

# Where scene node `name` is in the page, in the frame of node `parent` (the vehicle's body frame).
LOCAL_POSITION = """([name, parent]) => {
  const m = window.__viserMutable.nodeRefFromName;
  const v = m[name].getWorldPosition(new m[name].position.constructor());
  const p = m[parent].worldToLocal(v);
  return [p.x, p.y, p.z];
}"""
SIZES = "() => { const e = document.querySelector('.auv-hull-size'); return e ? e.innerText : null; }"


def _another_tab_commits(fresh) -> None:
    """Another tab drags a thruster and lets go; wait until every tab's refresh reached the page."""
    design = fresh.session.design
    other = design.thrusters[0]
    tab = ViserClient(f"ws://127.0.0.1:{fresh.server.get_port()}", decode=True)
    try:
        owner = tab.select_thruster(other.name)
        revision = fresh.session.revision
        tab.drag(f"/vehicle/drag/{other.name}", [np.array(other.position_m) + [0.0, 0.0, 0.02]], owner=owner)
        assert wait_for(lambda: fresh.session.revision > revision, timeout_s=60.0)
        assert fresh.drags.wait_idle(60.0)
    finally:
        tab.close()
    moved = fresh.session.design.thrusters[0]
    assert not np.allclose(moved.position_m, other.position_m, atol=1e-4), (
        "the other tab's drag changed nothing"
    )


def _settled(page, fresh, view) -> None:
    assert view.drags.wait_idle(60.0)
    page.evaluate(FRAMES, 3)  # the refresh reached the page
    fresh.flush_scene()
    page.evaluate(FRAMES, 3)


def test_a_held_component_gizmo_stays_under_the_pointer_through_another_tabs_commit(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(SHOWS, arg="thrust–drag", timeout=60_000)
    page.get_by_role("tab", name="Components").click()
    page.get_by_role("combobox", name="component", exact=True).click()
    page.get_by_role("option", name="battery", exact=True).click()
    gizmo = "/vehicle/component-drag"
    view = next(iter(fresh.tabs.values())).components
    node = f"/vehicle/components/{[i.name for i in ce.components(fresh.session.design)].index('battery')}"
    start = np.array(ce.component(fresh.session.design, "battery").position_m)
    press_and_move(page, gizmo, [0.07, 0.0, 0.0], [0.03, 0.0, 0.0])  # 40 mm aft along the x arrow
    _settled(page, fresh, view)
    held = page.evaluate(LOCAL_POSITION, [gizmo, "/vehicle"])
    assert held[0] < start[0] - 0.02, "the pointer did not move the gizmo"
    shown = page.evaluate(LOCAL_POSITION, [node, "/vehicle"])
    np.testing.assert_allclose(
        shown, held, atol=2e-3, err_msg="the battery is not previewed under the pointer"
    )
    _another_tab_commits(fresh)
    _settled(page, fresh, view)
    # The gizmo and the battery drawn stay under the held pointer (the refresh put them back: they jumped).
    np.testing.assert_allclose(page.evaluate(LOCAL_POSITION, [gizmo, "/vehicle"]), held, atol=1e-3)
    np.testing.assert_allclose(page.evaluate(LOCAL_POSITION, [node, "/vehicle"]), shown, atol=1e-3)
    revision = fresh.session.revision
    page.mouse.up()
    assert wait_for(lambda: fresh.session.revision > revision, timeout_s=60.0)
    assert view.drags.wait_idle(60.0)
    battery = ce.component(fresh.session.design, "battery")
    np.testing.assert_allclose(battery.position_m, held, atol=2e-3, err_msg="the drag did not land there")


def test_a_held_hull_handle_stays_under_the_pointer_through_another_tabs_hull_edit(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(SHOWS, arg="thrust–drag", timeout=60_000)
    page.get_by_role("tab", name="Hull").click()
    page.get_by_role("checkbox", name="size handles in the scene").check()
    page.wait_for_function(SIZES, timeout=60_000)
    view = next(iter(fresh.tabs.values())).hull_handles
    gizmo = "/vehicle/hull-handle/length"
    length = fresh.session.design.hull.length_m
    assert length is not None
    nose = view.gizmos["length"].position[0]
    grab = 0.875 * view._scale
    press_and_move(page, gizmo, [grab, 0.0, 0.0], [grab + 0.05, 0.0, 0.0])  # 50 mm forward
    _settled(page, fresh, view)
    held = page.evaluate(LOCAL_POSITION, [gizmo, "/vehicle"])
    assert held[0] > nose + 0.03, "the pointer did not move the handle"
    sizes = page.evaluate(SIZES)
    assert "not applied yet" in sizes
    # Another tab makes the hull longer and taller (its largest extent, so the handles' size, changes).
    design = fresh.session.design
    hull = dataclasses.replace(design.hull, length_m=design.hull.length_m + 0.06, height_m=0.22)
    ok, _, _ = fresh.edit(
        lambda d: he.replace_hull(d, hull, surface=fresh.surface)[0], "hull from another tab"
    )
    assert ok
    _settled(page, fresh, view)
    # The handle and the sizes shown stay the drag's (the refresh rebuilt the handles, put the sizes back).
    np.testing.assert_allclose(page.evaluate(LOCAL_POSITION, [gizmo, "/vehicle"]), held, atol=1e-3)
    assert "not applied yet" in page.evaluate(SIZES), "the sizes went back to the hull as it is"
    revision = fresh.session.revision
    page.mouse.up()
    assert wait_for(lambda: fresh.session.revision > revision, timeout_s=60.0)
    assert view.drags.wait_idle(60.0)
    hull = fresh.session.design.hull
    assert hull.height_m == 0.22, "the other tab's edit was lost"
    tail = -0.5 * (length + 0.06)  # where the other tab's hull has its tail (centred at 0)
    assert hull.length_m is not None and abs(hull.length_m - (held[0] - tail)) < 2e-3, "the drag did not land"
