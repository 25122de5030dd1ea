"""The hull's size handles in a real browser (issue 20, item 5): a Myring hull opened through the Hull
panel has its length handle dragged forward with the mouse, and the page's volume and net buoyancy follow
the pointer before the release while the design stays as it was; the release commits one undo step, and
Undo restores the hull. A cylinder's diameter handle does the same sideways.

Both failed before the handles existed: there was no "size handles in the scene" box to tick and no
handle to drag.
"""

from __future__ import annotations

import math
import re

from .conftest import open_preset, open_studio
from .page_js import SHOWS, press_and_move

#: The handles' scene nodes and the Hull tab's box that shows them (spelled out: the test ran before they existed).
HANDLE_ROOT = "/vehicle/hull-handle"
ON = "size handles in the scene"
#: The text of one row of the Hull tab's size lines.
ROW = "(key) => { const e = document.querySelector('.auv-hull-size-' + key); return e ? e.innerText : null; }"
#: Along its arrow, where a single-axis gizmo is grabbed (a fraction of its scale, as the thruster drags).
GRAB = 0.875


def _number(text: str) -> float:
    found = re.search(r"([+\u2212-]?\d+(?:\.\d+)?)", text)
    assert found, f"no number in {text!r}"
    return float(found.group(1).replace("\u2212", "-"))


def _sizes(page) -> tuple[str, str]:
    return page.evaluate(ROW, "volume"), page.evaluate(ROW, "net-buoyancy")


def _drag_handle(page, kind: str, axis: int, scale_m: float, by_m: float) -> None:
    """Press on handle ``kind``'s arrow and move the pointer ``by_m`` along it in ten steps (not released)."""
    grab = [0.0, 0.0, 0.0]
    grab[axis] = GRAB * scale_m
    target = list(grab)
    target[axis] += by_m
    press_and_move(page, f"{HANDLE_ROOT}/{kind}", grab, target)


def _wait_sizes_change(page, before: tuple[str, str]) -> tuple[str, str]:
    page.wait_for_function(
        "([v, b]) => { const e = (k) => document.querySelector('.auv-hull-size-' + k).innerText;"
        " return e('volume') !== v && e('net-buoyancy') !== b; }",
        arg=list(before),
        timeout=60_000,
    )
    return _sizes(page)


def test_dragging_a_myring_hulls_length_handle_moves_volume_and_buoyancy_before_release(page, fresh) -> None:
    from tests.viser_client import wait_for

    open_studio(page, fresh)
    page.wait_for_function(SHOWS, arg="thrust–drag", timeout=60_000)
    page.get_by_role("tab", name="Hull").click()
    # The Myring hull goes in through the tab's own Apply path (HullPanel.read's fields): typed into the
    # page's boxes here, the nose exponent's "2" reached the studio as "0.2" (3 of 3 quiet runs; a bug of
    # the form's typing, found while writing this test and left open — see the stop's note).
    tab = fresh.tab(next(iter(fresh.tabs)))
    dims = {
        "diameter_m": 0.18,
        "nose_length_m": 0.1,
        "mid_length_m": 0.3,
        "tail_length_m": 0.2,
        "nose_exponent": 2.0,
        "tail_half_angle_rad": math.radians(20.0),
    }
    tab.apply_hull(
        {"shape": "myring", "dimensions": dims, "mass_kg": fresh.session.design.mass.mass_kg, "cg_m": None}
    )
    assert wait_for(lambda: fresh.session.design.hull.shape == "myring", timeout_s=60.0)
    page.get_by_role("checkbox", name=ON).check()
    page.wait_for_function(ROW, arg="volume", timeout=60_000)
    before = _sizes(page)
    design, last = fresh.session.design, fresh.session.undo_label()
    scale = fresh.tab(next(iter(fresh.tabs))).hull_handles._scale
    _drag_handle(page, "length", 0, scale, 0.1)
    # Before the release: the resized hull's numbers, and nothing committed.
    during = _wait_sizes_change(page, before)
    # Nothing committed (the revision may move: a finished boundary-element solve re-analyses the design).
    assert fresh.session.design == design and fresh.session.undo_label() == last
    assert _number(during[0]) > _number(before[0])  # longer: more volume …
    assert _number(during[1]) > _number(before[1])  # … so more net buoyancy (the mass is the same)
    assert "not applied yet" in page.evaluate("() => document.querySelector('.auv-hull-size').innerText")
    page.mouse.up()
    page.wait_for_function(SHOWS, arg="dragged the hull's length to", timeout=60_000)
    hull = fresh.session.design.hull
    assert hull.mid_length_m is not None and hull.mid_length_m > 0.33  # the mid-body took the stretch
    assert (hull.nose_length_m, hull.tail_length_m) == (0.1, 0.2)
    assert fresh.session.undo_label() == "drag the hull's length"
    committed = fresh.session.analysis.displaced_volume_m3 * 1e3
    page.wait_for_function(
        "(t) => document.querySelector('.auv-hull-size-volume').innerText.includes(t)",
        arg=f"{committed:.3f} L",
        timeout=30_000,
    )
    page.get_by_role("button", name="Undo").click()
    page.wait_for_function(SHOWS, arg="undone: drag the hull's length", timeout=30_000)
    assert fresh.session.design == design
    page.wait_for_function(
        "(v) => document.querySelector('.auv-hull-size-volume').innerText === v",
        arg=before[0],
        timeout=30_000,
    )


def test_dragging_a_cylinders_diameter_handle_sideways(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(SHOWS, arg="thrust–drag", timeout=60_000)
    open_preset(page, "paper-cylinder-hover")
    page.get_by_role("tab", name="Hull").click()
    page.get_by_role("checkbox", name=ON).check()
    page.wait_for_function(ROW, arg="volume", timeout=60_000)
    before = _sizes(page)
    design, last = fresh.session.design, fresh.session.undo_label()
    diameter = design.hull.diameter_m
    assert diameter is not None
    scale = fresh.tab(next(iter(fresh.tabs))).hull_handles._scale
    _drag_handle(page, "diameter", 1, scale, 0.02)
    during = _wait_sizes_change(page, before)
    # Nothing committed (the revision may move: a finished boundary-element solve re-analyses the design).
    assert fresh.session.design == design and fresh.session.undo_label() == last
    assert _number(during[0]) > _number(before[0])
    page.mouse.up()
    page.wait_for_function(SHOWS, arg="dragged the hull's diameter to", timeout=60_000)
    new = fresh.session.design.hull.diameter_m
    assert new is not None and new > diameter + 0.01
    assert fresh.session.analysis.displaced_volume_m3 * 1e3 > _number(before[0])
    page.get_by_role("button", name="Undo").click()
    page.wait_for_function(SHOWS, arg="undone: drag the hull's diameter", timeout=30_000)
    assert fresh.session.design == design
