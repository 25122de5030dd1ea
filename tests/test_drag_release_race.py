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
