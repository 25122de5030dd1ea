"""Components in the scene, in a real browser (issue 20, item 1): the default vehicle's battery (a mass
component of paper-oval-hover) is dragged aft and up with its gizmo, and the Components tab's CG, BG and
trim follow the pointer before the mouse is released — nothing committed until then, one undo step after;
a click on a component in the scene picks it.

Both failed before the Components tab existed: there was no component to pick, drag or see.
"""

from __future__ import annotations

import re

from studio.vehicle import component_edits as ce

from .conftest import open_studio
from .page_js import FRAMES, HAS_NODE, PROJECT, SHOWS

GIZMO = "/vehicle/component-drag"
#: The centre of the gizmo's x–z plane handle, in the gizmo's frame (scale 0.08: its square spans 10–28 mm).
XZ_HANDLE_M = (0.019, 0.0, 0.019)
#: The text of one balance row of the Components tab.
ROW = (
    "(label) => { const e = document.querySelector('.auv-balance-' + label); return e ? e.innerText : null; }"
)


def _number(text: str, after: str) -> float:
    """The signed number that follows ``after`` in ``text`` (the page's minus is U+2212)."""
    found = re.search(re.escape(after) + r" ([+\u2212-]?\d+(?:\.\d+)?)", text)
    assert found, f"no number after {after!r} in {text!r}"
    return float(found.group(1).replace("\u2212", "-"))


def _pick(page, name: str) -> None:
    page.get_by_role("tab", name="Components").click()
    page.get_by_role("combobox", name="component", exact=True).click()
    page.get_by_role("option", name=name, exact=True).click()


def test_dragging_the_battery_aft_moves_trim_and_bg_before_release(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(SHOWS, arg="thrust–drag", timeout=60_000)
    _pick(page, "battery")
    page.wait_for_function(HAS_NODE, arg=GIZMO, timeout=60_000)
    page.evaluate(FRAMES, 3)  # drawn at least once, so the pointer can find its handles
    trim0, bg0, cg0 = (page.evaluate(ROW, label) for label in ("trim", "BG", "CG"))
    assert "pitch 0.00°" in trim0 and "+9.5 mm" in bg0  # the preset hangs level, CG 9.5 mm below CB
    design = fresh.session.design
    # Grab the x–z plane handle and drag it 80 mm aft and 30 mm up (−z), in ten pointer moves.
    start = page.evaluate(PROJECT, [GIZMO, list(XZ_HANDLE_M)])
    target = [XZ_HANDLE_M[0] - 0.08, 0.0, XZ_HANDLE_M[2] - 0.03]
    end = page.evaluate(PROJECT, [GIZMO, target])
    page.mouse.move(*start)
    page.evaluate(FRAMES, 2)  # the hover picked the handle
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(start[0] + (end[0] - start[0]) * k / 10, start[1] + (end[1] - start[1]) * k / 10)
    # Before the release: the balance of the layout under the pointer, and nothing committed.
    page.wait_for_function(
        "([t, b]) => { const e = (l) => document.querySelector('.auv-balance-' + l).innerText;"
        " return e('trim') !== t && e('BG') !== b; }",
        arg=[trim0, bg0],
        timeout=30_000,
    )
    trim1, bg1, cg1 = (page.evaluate(ROW, label) for label in ("trim", "BG", "CG"))
    assert fresh.session.design == design and not fresh.session.can_undo
    assert cg1 != cg0
    assert _number(bg1, "BG") < 9.5  # higher: closer to the CB
    pitch = _number(trim1, "pitch")
    assert pitch > 5.0  # the battery aft: the nose rises
    page.mouse.up()
    page.wait_for_function(SHOWS, arg="dragged battery", timeout=30_000)
    battery = ce.component(fresh.session.design, "battery")
    assert battery.position_m[0] < -0.04 and battery.position_m[2] < 0.04  # aft and up
    assert fresh.session.can_undo and fresh.session.undo_label() == "drag battery"
    # The committed balance is the report's: BG is the Analysis's, to 0.1 mm.
    bg = fresh.session.analysis.hydrostatics.metacentric_height_m * 1e3
    page.wait_for_function(
        "(t) => document.querySelector('.auv-balance-BG').innerText.includes(t)",
        arg=f"{bg:+.1f} mm".replace("-", "−"),
        timeout=30_000,
    )
    assert bg < 7.5  # 30 mm higher: 3 kg × 30 mm / 15.09 kg = 6 mm less BG


def test_a_click_on_a_component_in_the_scene_picks_it(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(SHOWS, arg="thrust–drag", timeout=60_000)
    # The battery, forward where no thruster, label or the verdict window is in front of it from the
    # iso view (at the centre the CG/CB labels take the pointer, and a duct hides it).
    fresh.session.edit(
        lambda d: ce.move_component(d, "battery", (0.12, 0.0, 0.03))[0], label="battery forward"
    )
    page.get_by_role("tab", name="Components").click()
    node = "/vehicle/components/0"
    page.wait_for_function(
        "(n) => { const o = window.__viserMutable.nodeRefFromName[n]; return !!o && Math.abs(o.position.x - 0.12) < 1e-6; }",
        arg=node,
        timeout=60_000,
    )
    page.evaluate(FRAMES, 3)
    at = page.evaluate(PROJECT, [node, [0.0, 0.0, 0.0]])
    page.mouse.click(*at)
    page.wait_for_function(
        "() => { const e = [...document.querySelectorAll('input')].find((i) => i.value === 'battery');"
        " return !!e; }",
        timeout=30_000,
    )
    assert next(iter(fresh.tabs.values())).components.selected == "battery"
