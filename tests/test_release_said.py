"""What the status line says when a drag is let go (issue 23's last soak stall): where the drag landed,
from the committed design, for thruster, component and hull-handle drags; a release that changed nothing
says so; and every answer reaches the page as a new text — two releases of one thruster in a row both
said "dragged NAME" before, viser sent nothing for the second, and neither the designer nor the soak's
tab could tell it had landed."""

from __future__ import annotations

import numpy as np
import pytest
from viser import _messages as messages

from benchmarks.stress import release_answer
from studio.ui.drag_said import fresh_answer, landed_text, place_text
from studio.ui.hull_handles import hull_size_m
from studio.vehicle import component_edits as ce
from studio.vehicle import hull_edits as he

from .viser_client import ViserClient, wait_for


def _thruster(studio, name):
    design = studio.session.design
    return design.thrusters[design.thruster_names.index(name)]


def test_the_place_is_said_to_the_millimetre_with_the_pages_minus() -> None:
    assert place_text((0.215, 0.12, -0.03)) == "x 0.215, y 0.120, z \u22120.030 m"
    assert place_text((-0.0001, 0.0, 1.23456)) == "x 0.000, y 0.000, z 1.235 m"  # never "−0.000"


def test_a_landed_drag_and_one_that_changed_nothing_say_different_things() -> None:
    where = place_text((0.215, 0.12, -0.03))
    moved = landed_text("h-aft-starboard", where)
    assert moved == "dragged h-aft-starboard to x 0.215, y 0.120, z \u22120.030 m"
    still = landed_text("h-aft-starboard", where, changed=False)
    assert still == "dragged h-aft-starboard: nothing changed, it stays at x 0.215, y 0.120, z \u22120.030 m"
    assert landed_text("a*b", "1 m", note="c_d mirrored") == "dragged a\\*b to 1 m (c\\_d mirrored)"


def test_a_repeated_answer_is_numbered_so_the_page_sees_it_land() -> None:
    text = "dragged x: nothing changed, it stays at x 0.000, y 0.000, z 0.000 m"
    assert fresh_answer(text, "something else") == text
    assert fresh_answer(text, text) == f"{text} (×2)"
    assert fresh_answer(text, f"{text} (×2)") == f"{text} (×3)"
    assert fresh_answer(text, f"{text} (×9)") == f"{text} (×10)"
    assert fresh_answer(text, "other (×2)") == text


def test_two_releases_of_one_thruster_say_where_each_landed(studio, tab) -> None:
    name = "h-aft-starboard"
    start = np.array(_thruster(studio, name).position_m)
    said = []
    for dx in (0.01, 0.02):
        assert studio.drag_release(name, start + [dx, 0.0, 0.0], tab)
        landed = _thruster(studio, name).position_m
        assert tab.verdict.status.content == landed_text(name, place_text(landed))
        said.append(tab.verdict.status.content)
    assert said[0] != said[1]  # before, both "dragged h-aft-starboard": the second sent nothing


def test_a_release_that_changed_nothing_says_so_and_each_repeat_is_new_text(studio, tab) -> None:
    name = "v-top-front"  # let go where it is, it slides onto itself exactly
    here = _thruster(studio, name).position_m
    revision = studio.session.revision
    studio.drag_release(name, np.array(here), tab)
    assert studio.session.revision == revision
    still = landed_text(name, place_text(here), changed=False)
    assert tab.verdict.status.content == still
    studio.drag_release(name, np.array(here), tab)
    assert tab.verdict.status.content == f"{still} (×2)"


def test_a_mirrored_release_names_the_twin(studio, tab) -> None:
    name = "h-aft-starboard"
    tab.select(name)
    tab.thrusters.mirror.value = True
    start = np.array(_thruster(studio, name).position_m)
    assert studio.drag_release(name, start + [0.02, 0.0, 0.0], tab)
    landed = _thruster(studio, name).position_m
    assert tab.verdict.status.content == landed_text(name, place_text(landed), note="h-aft-port mirrored")


def test_a_component_release_says_where_it_landed(studio, tab) -> None:
    view = tab.components
    view.pick("battery")
    view.drags.submit("battery", np.array([-0.1, 0.0, 0.05]), release=True)
    assert view.drags.wait_idle()
    where = place_text(ce.component(studio.session.design, "battery").position_m)
    assert tab.verdict.status.content == landed_text("battery", where)
    view.drags.submit("battery", np.array([-0.1, 0.0, 0.05]), release=True)  # the same place again
    assert view.drags.wait_idle()
    assert tab.verdict.status.content == landed_text("battery", where, changed=False)
    view.drags.submit("battery", np.array([0.0, 0.0, 0.5]), release=True)  # out of the hull: stopped
    assert view.drags.wait_idle()
    where = place_text(ce.component(studio.session.design, "battery").position_m)
    assert tab.verdict.status.content == landed_text(
        "battery", where, note="stopped at the hull: it is internal"
    )


def test_a_hull_handle_release_says_the_size_it_landed_on(studio, tab) -> None:
    view = tab.hull_handles
    view.enabled.value = True
    view.show(tab.analysis)
    view.drags.submit("length", np.array([0.36, 0.0, 0.0]), release=True)
    assert view.drags.wait_idle()
    hull = studio.session.design.hull
    assert hull.length_m is not None
    handle = next(h for h in he.hull_handles(hull) if h.kind == "length")
    assert hull_size_m(hull, handle) == hull.length_m
    said = tab.verdict.status.content
    assert said.startswith(landed_text("the hull's length", f"{hull.length_m:.3f} m"))


def test_a_myring_hulls_length_is_said_whole() -> None:
    hull = he.Hull(
        shape="myring",
        diameter_m=0.18,
        nose_length_m=0.1,
        mid_length_m=0.3,
        tail_length_m=0.2,
        nose_exponent=2.0,
        tail_half_angle_rad=0.35,
    )
    by = {h.kind: h for h in he.hull_handles(hull)}
    assert hull_size_m(hull, by["length"]) == pytest.approx(
        0.6
    )  # nose + mid-body + tail, not the mid-body it stretches
    assert hull_size_m(hull, by["nose"]) == 0.1


def test_the_stress_benchmark_counts_what_the_tab_sees() -> None:
    gizmo, name, let_go = "/vehicle/drag/h-aft-starboard", "h-aft-starboard", (0.1, 0.2, 0.3)

    def status(text):
        return {"type": "GuiUpdateMessage", "uuid": "s", "updates": {"_markdown": text}}

    def pose(position, at=gizmo):
        return {"type": "SetPositionMessage", "name": at, "position": position}

    answer = landed_text(name, place_text(let_go))
    assert release_answer(status(answer), gizmo, name, let_go) == answer
    still = landed_text(name, place_text(let_go), changed=False)
    assert release_answer(status(still), gizmo, name, let_go) == still
    assert release_answer(status("**Not applied:** no"), gizmo, name, let_go) == "**Not applied:** no"
    assert release_answer(pose((0.1, 0.2, 0.31)), gizmo, name, let_go) == "gizmo"
    # Not answers: the gizmo where the tab let go, another gizmo, another thruster's or tab's text.
    assert release_answer(pose(list(let_go)), gizmo, name, let_go) is None
    assert release_answer(pose((0.0, 0.0, 0.0), at="/vehicle/drag/x"), gizmo, name, let_go) is None
    assert release_answer(status(landed_text("h-aft", "1 m")), gizmo, "h-aft", let_go) is not None
    assert release_answer(status(landed_text("h-aft-port", "1 m")), gizmo, "h-aft", let_go) is None
    assert release_answer(status("drag h-aft-starboard"), gizmo, name, let_go) is None


def test_a_raw_tab_sees_each_of_two_releases_answered(studio) -> None:
    """Through the websocket, as the soak's tab: each of two releases of one thruster in a row sends the
    tab a status text that answers it (before, the second sent none)."""
    tab = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}", decode=True)
    try:
        name = "h-aft-starboard"
        owner = tab.select_thruster(name)
        gizmo = f"/vehicle/drag/{name}"
        start = np.array(_thruster(studio, name).position_m)
        for dx in (0.01, 0.02):
            seen: list[str] = []
            let_go = tuple(start + [dx, 0.0, 0.0])
            tab.on_message = lambda m, let_go=let_go, seen=seen: (
                seen.append(a)
                if (a := release_answer(m, gizmo, name, let_go)) not in (None, "gizmo")
                else None
            )
            revision = studio.session.revision
            tab.send(messages.TransformControlsDragStartMessage(name=gizmo, owner=owner))
            tab.send(
                messages.TransformControlsUpdateMessage(
                    name=gizmo, wxyz=(1.0, 0, 0, 0), position=let_go, owner=owner
                )
            )
            tab.send(messages.TransformControlsDragEndMessage(name=gizmo, owner=owner))
            assert wait_for(lambda r=revision: studio.session.revision > r, timeout_s=60.0)
            assert studio.drags.wait_idle(60.0)
            assert wait_for(lambda seen=seen: bool(seen), timeout_s=30.0), f"release {dx} unanswered"
            landed = _thruster(studio, name).position_m
            assert seen[-1] == landed_text(name, place_text(landed))
            tab.on_message = None
    finally:
        tab.close()
