"""Two mouse drags of one thruster in a row, in a real browser: each release's status line says where that
drag landed (issue 23's last soak stall). Before, both said "dragged NAME": viser sends no text an element
already has, the gizmo already stood where the pointer let go, and the page showed nothing that said the
second release had landed."""

from __future__ import annotations

from studio.ui.drag_said import landed_text, place_text

from .conftest import open_studio
from .page_js import SHOWS, pick_thruster, press_and_move


def _mouse_drag(page, gizmo: str, grab_m, to_m) -> None:
    """Press on the gizmo at ``grab_m`` (its frame), move the pointer to ``to_m`` in ten steps, let go."""
    press_and_move(page, gizmo, grab_m, to_m)
    page.mouse.up()


def test_two_releases_of_one_thruster_in_a_row_show_two_status_lines(page, fresh) -> None:
    from tests.viser_client import wait_for

    open_studio(page, fresh)
    name = "v-top-front"
    gizmo = pick_thruster(page, name)  # (press_and_move waits until it is drawn)
    said = []
    for by_m in (-0.03, -0.03):  # aft along the x arrow, then aft again from where it landed
        revision = fresh.session.revision
        _mouse_drag(page, gizmo, [0.07, 0.0, 0.0], [0.07 + by_m, 0.0, 0.0])
        assert wait_for(lambda r=revision: fresh.session.revision > r, timeout_s=60.0), "nothing committed"
        assert fresh.drags.wait_idle(60.0)
        design = fresh.session.design
        landed = design.thrusters[design.thruster_names.index(name)].position_m
        text = landed_text(name, place_text(landed))  # the Markdown has nothing to render in it
        page.wait_for_function(SHOWS, arg=text, timeout=30_000)
        said.append(text)
    assert said[0] != said[1]
    assert not page.evaluate(SHOWS, said[0]), "the first release's answer is still shown"
