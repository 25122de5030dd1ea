"""A mouse drag in the page lands where the pointer let go, also when another tab commits an edit while the
mouse is held: that commit refreshes every tab and put this page's gizmo back on the design, and the
release (which carries no position) then committed the thruster where it was — the drag was lost."""

from __future__ import annotations

import numpy as np

from tests.viser_client import ViserClient, wait_for

from .conftest import open_studio
from .page_js import FRAMES, pick_thruster, press_and_move

# Where scene node `name` is in the page, in the frame of node `parent` (the vehicle's body frame).
LOCAL_POSITION = """([name, parent]) => {
  const m = window.__viserMutable.nodeRefFromName;
  const v = m[name].getWorldPosition(new m[name].position.constructor());
  const p = m[parent].worldToLocal(v);
  return [p.x, p.y, p.z];
}"""


def test_a_mouse_drag_survives_another_tabs_commit_while_the_mouse_is_held(page, fresh) -> None:
    open_studio(page, fresh)
    name = "v-top-front"
    gizmo = pick_thruster(page, name)  # (press_and_move waits until it is drawn)
    design = fresh.session.design
    old = design.thrusters[design.thruster_names.index(name)]
    other = next(t for t in design.thrusters if t.name != name)
    press_and_move(page, gizmo, [0.07, 0.0, 0.0], [-0.04, 0.0, 0.0])
    assert fresh.drags.wait_idle(60.0)
    held = page.evaluate(LOCAL_POSITION, [gizmo, "/vehicle"])
    assert held[0] < old.position_m[0] - 0.02, "the pointer did not move the gizmo"
    # Another tab drags and releases another thruster while this page's mouse is still down.
    tab = ViserClient(f"ws://127.0.0.1:{fresh.server.get_port()}", decode=True)
    try:
        owner = tab.select_thruster(other.name)
        revision = fresh.session.revision
        tab.drag(f"/vehicle/drag/{other.name}", [np.array(other.position_m) + [0.0, 0.0, 0.02]], owner=owner)
        assert wait_for(lambda: fresh.session.revision > revision, timeout_s=60.0)
        assert fresh.drags.wait_idle(60.0)
        page.evaluate(FRAMES, 3)  # the refresh reached the page
        fresh.flush_scene()
        page.evaluate(FRAMES, 3)
        # The page's gizmo stays under the held pointer (the refresh put it back on the design: it jumped).
        np.testing.assert_allclose(page.evaluate(LOCAL_POSITION, [gizmo, "/vehicle"]), held, atol=1e-3)
        revision = fresh.session.revision
        page.mouse.up()
        assert wait_for(lambda: fresh.session.revision > revision, timeout_s=60.0)
        assert fresh.drags.wait_idle(60.0)
    finally:
        tab.close()
    moved = fresh.session.design.thrusters[fresh.session.design.thruster_names.index(name)]
    assert moved.position_m[0] < old.position_m[0] - 0.02, "the drag was lost: the thruster is where it was"
