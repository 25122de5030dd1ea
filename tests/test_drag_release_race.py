"""A release commits where the dragging tab let go, also when another tab's edit landed during the drag.

The release message carries no position: the studio read the gizmo's server-side position when it came.
Another tab's commit refreshes every tab, which puts each tab's gizmo back on the committed design — the
dragging tab's too, mid-drag — so a release that came after such a refresh committed the thruster where
it already was: the drag was lost, the page's gizmo jumped back, and nothing the tab sees said so (the
soak's releases with no answer within 5 s, their gizmo's first position "where it already was")."""

from __future__ import annotations

import numpy as np
from viser import _messages as messages

from .viser_client import ViserClient, wait_for


def test_a_release_after_another_tabs_commit_lands_where_the_tab_let_go(studio) -> None:
    url = f"ws://127.0.0.1:{studio.server.get_port()}"
    a = ViserClient(url, decode=True)
    b = ViserClient(url, decode=True)
    try:
        assert wait_for(lambda: len(studio.tabs) == 2, timeout_s=60.0)
        design = studio.session.design
        x, y = design.thrusters[0], design.thrusters[1]
        owner_a = a.select_thruster(x.name)
        owner_b = b.select_thruster(y.name)
        gizmo_a = f"/vehicle/drag/{x.name}"
        start = np.array(x.position_m)
        target = start + [0.02, 0.0, 0.0]
        # Tab A drags X to the target and holds it there…
        a.send(messages.TransformControlsDragStartMessage(name=gizmo_a, owner=owner_a))
        a.send(
            messages.TransformControlsUpdateMessage(
                name=gizmo_a, wxyz=(1.0, 0, 0, 0), position=tuple(target), owner=owner_a
            )
        )
        view_a = next(v for v in studio.tabs.values() if v.gizmo is not None and v.gizmo.name == gizmo_a)
        assert wait_for(lambda: np.allclose(view_a.gizmo.position, target), timeout_s=30.0)
        # … while tab B drags and releases Y: the commit refreshes every tab, A's gizmo included.
        revision = studio.session.revision
        b.drag(f"/vehicle/drag/{y.name}", [np.array(y.position_m) + [0.0, 0.0, 0.02]], owner=owner_b)
        assert wait_for(lambda: studio.session.revision > revision, timeout_s=60.0)
        assert studio.drags.wait_idle(60.0)
        # Then A lets go where it held X.
        revision = studio.session.revision
        a.send(messages.TransformControlsDragEndMessage(name=gizmo_a, owner=owner_a))
        assert wait_for(lambda: studio.session.revision > revision, timeout_s=60.0), (
            "A's release changed nothing"
        )
        assert studio.drags.wait_idle(60.0)
    finally:
        a.close()
        b.close()
    moved = studio.session.design.thrusters[studio.session.design.thruster_names.index(x.name)]
    expected, _, _ = studio._slid(design, studio.surface, x.name, target, view_a)
    np.testing.assert_allclose(moved.position_m, expected, atol=1e-9)
    assert not np.allclose(moved.position_m, start, atol=1e-4)


def test_a_held_gizmo_stays_under_the_pointer_when_another_tabs_commit_refreshes_the_tab(studio) -> None:
    """While tab A holds X's gizmo, tab B's commit refreshes A: A's gizmo, A's marker and the drawn duct of
    X stay where A's pointer put them (they jumped back onto the committed design under the held mouse),
    the other thrusters show B's edit, and A's release then commits X on top of B's edit."""
    url = f"ws://127.0.0.1:{studio.server.get_port()}"
    a = ViserClient(url, decode=True)
    b = ViserClient(url, decode=True)
    try:
        assert wait_for(lambda: len(studio.tabs) == 2, timeout_s=60.0)
        design = studio.session.design
        x, y = design.thrusters[0], design.thrusters[1]
        ix, iy = design.thruster_names.index(x.name), design.thruster_names.index(y.name)
        owner_a = a.select_thruster(x.name)
        owner_b = b.select_thruster(y.name)
        gizmo_a = f"/vehicle/drag/{x.name}"
        target = np.array(x.position_m) + [0.02, 0.0, 0.0]
        a.send(messages.TransformControlsDragStartMessage(name=gizmo_a, owner=owner_a))
        a.send(
            messages.TransformControlsUpdateMessage(
                name=gizmo_a, wxyz=(1.0, 0, 0, 0), position=tuple(target), owner=owner_a
            )
        )
        view_a = next(v for v in studio.tabs.values() if v.gizmo is not None and v.gizmo.name == gizmo_a)
        held, _, _ = studio._slid(design, studio.surface, x.name, target, view_a)
        assert wait_for(lambda: np.allclose(view_a.highlight.position, held), timeout_s=60.0)
        # B drags Y and lets go while A's mouse is still down on X's gizmo.
        revision = studio.session.revision
        b.drag(f"/vehicle/drag/{y.name}", [np.array(y.position_m) + [0.0, 0.0, 0.02]], owner=owner_b)
        assert wait_for(lambda: studio.session.revision > revision, timeout_s=60.0)
        assert studio.drags.wait_idle(60.0)
        y_by_b = np.array(studio.session.design.thrusters[iy].position_m)
        assert not np.allclose(y_by_b, y.position_m, atol=1e-4), "B's drag changed nothing"
        np.testing.assert_allclose(view_a.gizmo.position, target, atol=1e-9, err_msg="A's gizmo jumped")
        np.testing.assert_allclose(view_a.highlight.position, held, atol=1e-9, err_msg="A's marker jumped")
        studio.flush_scene()
        ducts = studio.scene.ducts
        assert ducts is not None
        np.testing.assert_allclose(ducts.batched_positions[ix], held, atol=1e-5, err_msg="X's duct jumped")
        np.testing.assert_allclose(ducts.batched_positions[iy], y_by_b, atol=1e-5, err_msg="Y not redrawn")
        # A lets go: its drag commits on top of B's edit.
        revision = studio.session.revision
        a.send(messages.TransformControlsDragEndMessage(name=gizmo_a, owner=owner_a))
        assert wait_for(lambda: studio.session.revision > revision, timeout_s=60.0), (
            "A's release changed nothing"
        )
        assert studio.drags.wait_idle(60.0)
    finally:
        a.close()
        b.close()
    final = studio.session.design
    np.testing.assert_allclose(final.thrusters[ix].position_m, held, atol=1e-9)
    np.testing.assert_allclose(final.thrusters[iy].position_m, y_by_b, atol=1e-9, err_msg="B's edit was lost")
    np.testing.assert_allclose(view_a.gizmo.position, held, atol=1e-9)
