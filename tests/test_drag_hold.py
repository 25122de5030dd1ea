"""A component's and a hull handle's gizmo held by one tab stay where its browser holds them when another
tab's commit refreshes every tab (as a thruster's: tests/test_drag_release_race.py). The refresh put the
held component gizmo, the component drawn and the balance back on the committed design, and a hull handle's
sizes (and, when the commit changed the hull's largest extent, every handle gizmo, rebuilt) — they jumped
under the held mouse. Now they stay, the held position is previewed again on the refreshed design, and the
release commits on top of the other tab's edit."""

from __future__ import annotations

import dataclasses

import numpy as np
from viser import _messages as messages

from studio.ui.hull_handles import HANDLE_ROOT, hull_size_html
from studio.ui.panels.components import balance_lines
from studio.vehicle import component_edits as ce
from studio.vehicle import edits
from studio.vehicle import hull_edits as he
from studio.vehicle.analysis import analyze

from .viser_client import ViserClient, wait_for


def _hold(client: ViserClient, gizmo: str, point_m) -> None:
    """Press on ``gizmo`` in ``client``'s page and move it to ``point_m`` (the mouse stays down)."""
    assert wait_for(
        lambda: client.latest.get(("TransformControlsMessage", gizmo)) is not None, timeout_s=60.0
    )
    owner = str(client.latest[("TransformControlsMessage", gizmo)].get("owner", ""))
    client.send(messages.TransformControlsDragStartMessage(name=gizmo, owner=owner))
    client.send(
        messages.TransformControlsUpdateMessage(
            name=gizmo,
            wxyz=(1.0, 0, 0, 0),
            position=(float(point_m[0]), float(point_m[1]), float(point_m[2])),
            owner=owner,
        )
    )


def _let_go(client: ViserClient, gizmo: str) -> None:
    owner = str(client.latest[("TransformControlsMessage", gizmo)].get("owner", ""))
    client.send(messages.TransformControlsDragEndMessage(name=gizmo, owner=owner))


def _another_tab_moves_a_thruster(studio):
    """Another tab's commit: the first thruster 20 mm down (every tab is refreshed)."""
    t = studio.session.design.thrusters[0]
    ok, _, _ = studio.edit(
        lambda d: edits.move_thruster(d, t.name, np.array(t.position_m) + [0.0, 0.0, 0.02], t.direction)[0],
        f"drag {t.name}",
    )
    assert ok
    return studio.session.design


def test_a_held_component_stays_under_the_pointer_through_another_tabs_commit(studio) -> None:
    client = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}", decode=True)
    try:
        assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0)
        tab = next(iter(studio.tabs.values()))
        view = tab.components
        view.pick("battery")
        target = (-0.06, 0.0, 0.05)
        node = view.scene._nodes["battery"]
        _hold(client, "/vehicle/component-drag", target)
        assert wait_for(lambda: np.allclose(node.position, target, atol=1e-9), timeout_s=60.0), "no preview"
        assert view.drags.wait_idle(60.0)
        other = _another_tab_moves_a_thruster(studio)
        assert view.drags.wait_idle(60.0)  # the held drag previewed again on the refreshed design
        assert view.gizmo is not None
        np.testing.assert_allclose(view.gizmo.position, target, atol=1e-9, err_msg="the gizmo jumped")
        np.testing.assert_allclose(node.position, target, atol=1e-9, err_msg="the battery drawn jumped")
        expected = analyze(ce.move_component(other, "battery", target, clamp=True)[0])
        for label, text in balance_lines(expected):  # the drag's balance on the other tab's edit
            assert text.replace("−", "&minus;") in view.panel.balance.content or text in (
                view.panel.balance.content
            ), label
        studio.flush_scene()
        np.testing.assert_allclose(studio.scene.cg.position, expected.mass.centre_of_gravity_m, atol=1e-9)
        revision = studio.session.revision
        _let_go(client, "/vehicle/component-drag")
        assert wait_for(lambda: studio.session.revision > revision, timeout_s=60.0), "the release was lost"
        assert view.drags.wait_idle(60.0)
    finally:
        client.close()
    final = studio.session.design
    np.testing.assert_allclose(ce.component(final, "battery").position_m, target, atol=1e-9)
    assert final.thrusters[0] == other.thrusters[0], "the other tab's edit was lost"


def test_a_held_hull_handle_stays_under_the_pointer_through_another_tabs_hull_edit(studio) -> None:
    client = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}", decode=True)
    try:
        assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0)
        tab = next(iter(studio.tabs.values()))
        view = tab.hull_handles
        view.enabled.value = True  # as a tick in the page; from Python the callback sees no client
        view.show(tab.analysis)
        gizmo = view.gizmos["length"]
        target = (0.36, 0.0, 0.0)  # the nose 100 mm forward
        _hold(client, f"{HANDLE_ROOT}/length", target)
        assert wait_for(lambda: "not applied yet" in view.sizes.content, timeout_s=60.0), "no preview"
        assert view.drags.wait_idle(60.0)
        # Another tab makes the hull taller and longer (its largest extent, so the handles' size, changes).
        design = studio.session.design
        hull = dataclasses.replace(design.hull, length_m=0.6, height_m=0.22)
        ok, _, _ = studio.edit(lambda d: he.replace_hull(d, hull, surface=studio.surface)[0], "hull")
        assert ok
        other = studio.session.design
        assert view.drags.wait_idle(60.0)
        assert view.gizmos["length"] is gizmo, "the held gizmo was rebuilt under the pointer"
        np.testing.assert_allclose(gizmo.position, target, atol=1e-9, err_msg="the held handle jumped")
        expected = analyze(he.resize_hull(other, "length", target[0], surface=studio.surface)[0])
        assert view.sizes.content == hull_size_html(expected, dragging=True), "the sizes jumped back"
        height = next(h for h in he.hull_handles(expected.design.hull) if h.kind == "height")
        np.testing.assert_allclose(view.gizmos["height"].position, height.position_m, atol=1e-9)
        revision = studio.session.revision
        _let_go(client, f"{HANDLE_ROOT}/length")
        assert wait_for(lambda: studio.session.revision > revision, timeout_s=60.0), "the release was lost"
        assert view.drags.wait_idle(60.0)
    finally:
        client.close()
    final = studio.session.design.hull
    assert final.height_m == 0.22, "the other tab's edit was lost"
    assert final.length_m is not None and abs(final.length_m - 0.66) < 1e-9  # nose at 0.36, tail at −0.30
    assert abs(view.gizmos["length"].position[0] - target[0]) < 1e-9
