"""The studio in a real browser, as a designer uses it: what the panel shows is what it acts on, the verdict
is always in view, the scene frames the vehicle, keys work, and refusals look like refusals.

Each test here failed on the studio before the per-tab rework (issue 10): the panel deleted a thruster
other than the one it showed after a preset was opened, its boxes showed (0, 0, 0) at start-up and kept
old numbers after a drag or an undo, one tab's pick changed every tab's, the verdict sat on a second tab,
the vehicle filled ~4 % of the view, and a refused upload showed a green "uploaded successfully".
"""

from __future__ import annotations

import io
import time

import numpy as np
import pytest

from .conftest import open_preset, open_studio
from .page_js import FRAMES, HAS_NODE, PROJECT, SHOWS, close_toast, pick_thruster

NODE_POS = """(name) => {
  const obj = window.__viserMutable.nodeRefFromName[name];
  if (!obj) return null;
  const p = obj.position; return [p.x, p.y, p.z];
}"""

# Screen position (CSS px) of a body-frame point under the node `name`.
SHARE_SCREENSHOT = "/tmp/auv-studio-framed.png"


def _wait(page, text: str, timeout: int = 30_000) -> None:
    page.wait_for_function(SHOWS, arg=text, timeout=timeout)


def _pick(page, name: str) -> None:
    pick_thruster(page, name)


def _tab_of(studio, n: int = 1):
    """The studio's view of the n-th connected browser tab (1 = the first), once it is built."""
    from tests.viser_client import wait_for

    assert wait_for(lambda: len(studio.tabs) >= n, timeout_s=60.0)
    return list(studio.tabs.values())[n - 1]


def test_the_panel_acts_on_the_thruster_it_shows_after_a_preset_is_opened(page, fresh) -> None:
    open_studio(page, fresh)
    _wait(page, "thrust–drag")
    # At start-up the boxes show the selected thruster, not (0, 0, 0).
    first = fresh.session.design.thrusters[0]
    page.wait_for_function(
        "([l, x]) => { const v = (" + _BOXES_JS + ")(l); return v && Math.abs(v[0] - x) < 1e-6; }",
        arg=["position x (m)", first.position_m[0]],
        timeout=30_000,
    )
    _pick(page, "v-top-front")
    open_preset(page, "paper-oval-hover")
    page.get_by_role("tab", name="Thrusters").click()
    shown = page.get_by_role("combobox", name="thruster").input_value()
    page.get_by_role("button", name="Delete thruster").click()
    _wait(page, f"deleted {shown}")
    assert shown not in fresh.session.design.thruster_names
    assert len(fresh.session.design.thrusters) == 7


def test_boxes_follow_a_mouse_drag_and_apply_does_not_send_it_back(page, fresh) -> None:
    open_studio(page, fresh)
    name = "v-top-front"
    _pick(page, name)
    gizmo = f"/vehicle/drag/{name}"
    page.wait_for_function(HAS_NODE, arg=gizmo, timeout=60_000)
    page.evaluate(FRAMES, 3)  # drawn at least once, so the pointer can find its arrows
    old = fresh.session.design.thrusters[fresh.session.design.thruster_names.index(name)]
    # Grab the gizmo's x arrow beyond the duct (the duct itself is clickable: it selects the thruster).
    start = page.evaluate(PROJECT, [gizmo, [0.07, 0.0, 0.0]])
    end = page.evaluate(PROJECT, [gizmo, [-0.04, 0.0, 0.0]])
    page.mouse.move(*start)
    page.evaluate(FRAMES, 2)  # the hover picked the arrow
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(start[0] + (end[0] - start[0]) * k / 10, start[1] + (end[1] - start[1]) * k / 10)
    page.mouse.up()
    _wait(page, f"dragged {name}")
    moved = fresh.session.design.thrusters[fresh.session.design.thruster_names.index(name)]
    assert moved.position_m[0] < old.position_m[0] - 0.02  # it slid aft along the hull
    assert fresh.surface.offset_of(moved.position_m) == pytest.approx(
        fresh.surface.offset_of(old.position_m), abs=2e-3
    )
    page.wait_for_function(
        "([l, x]) => { const v = (" + _BOXES_JS + ")(l); return v && Math.abs(v[0] - x) < 1e-3; }",
        arg=["position x (m)", moved.position_m[0]],
        timeout=30_000,
    )
    page.get_by_role("button", name="Apply position and direction").click()
    _wait(page, f"moved {name} by numbers")
    now = fresh.session.design.thrusters[fresh.session.design.thruster_names.index(name)]
    assert now.position_m == pytest.approx(moved.position_m, abs=1e-3)  # not sent back to where it was


def test_the_hull_tab_shows_the_undone_values(page, fresh) -> None:
    open_studio(page, fresh)
    tab = _tab_of(fresh)
    tab.apply_hull(
        {
            "shape": "cylinder",
            "dimensions": {"length_m": 0.5, "diameter_m": 0.18, "ends": "rounded"},
            "mass_kg": fresh.session.design.mass.mass_kg,
            "cg_m": None,
        }
    )
    page.get_by_role("tab", name="Hull").click()
    page.wait_for_function("() => document.body.innerText.includes('cylinder ends')", timeout=30_000)
    page.get_by_role("button", name="Undo").click()
    _wait(page, "undone: hull cylinder")
    assert page.get_by_role("combobox", name="shape").input_value() == "oval"
    assert "cylinder ends" not in page.inner_text("body")  # fields an oval does not take are hidden
    page.get_by_role("button", name="Apply hull and mass").click()
    _wait(page, "hull oval")
    assert (
        fresh.session.design.hull.shape == "oval"
    )  # Apply re-applied what is shown, not the undone cylinder


def test_selection_is_per_tab_and_every_tab_shows_the_shared_design(browser, fresh) -> None:
    a = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
    b = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
    try:
        open_studio(a, fresh)
        open_studio(b, fresh)
        _pick(a, "v-top-aft")
        _pick(b, "h-aft-port")
        assert a.get_by_role("combobox", name="thruster").input_value() == "v-top-aft"
        assert b.get_by_role("combobox", name="thruster").input_value() == "h-aft-port"
        # B deletes its thruster: A's verdict follows, A keeps its own selection.
        b.get_by_role("button", name="Delete thruster").click()
        _wait(b, "deleted h-aft-port")
        a.wait_for_function(
            "() => ![...document.querySelectorAll('[role=option], option')].some(o => o.textContent === 'h-aft-port')",
            timeout=30_000,
        )
        assert a.get_by_role("combobox", name="thruster").input_value() == "v-top-aft"
        assert len(fresh.session.design.thrusters) == 7
    finally:
        a.context.close()
        b.context.close()


def test_deleting_the_verticals_puts_the_lost_dof_in_the_verdict_in_red(page, fresh) -> None:
    open_studio(page, fresh)
    for name in ("v-top-front", "v-top-aft", "v-bottom-starboard", "v-bottom-port"):
        _pick(page, name)
        page.get_by_role("button", name="Delete thruster").click()
        _wait(page, f"deleted {name}")
    for tab in ("Hull", "Simulate", "Files"):  # the verdict stays in view whatever tab is open
        page.get_by_role("tab", name=tab).click()
        _wait(page, "pitch cannot be controlled")
    colour = page.evaluate(
        "() => getComputedStyle([...document.querySelectorAll('.auv-verdict')].find(e => e.textContent.includes('cannot be controlled'))).color"
    )
    assert colour == "rgb(192, 20, 28)"


def test_the_verdict_is_in_view_on_every_tab_and_the_vehicle_fills_the_view(page, fresh) -> None:
    from PIL import Image

    page.set_viewport_size({"width": 1280, "height": 800})
    open_studio(page, fresh)
    page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
    for tab in ("Thrusters", "Hull", "Analysis", "Simulate", "Compare", "Optimise", "Files"):
        page.get_by_role("tab", name=tab).click()
        text = page.inner_text("body")
        assert "rank 6" in text and "neutral" in text and "thrust–drag offset" in text, tab
    close_toast(page)
    canvas = page.evaluate(
        "() => { const c = [...document.querySelectorAll('canvas')].reduce((a, c) => (c.clientWidth * c.clientHeight > a.clientWidth * a.clientHeight ? c : a));"
        " const r = c.getBoundingClientRect(); return {x: r.x, y: r.y, width: r.width, height: r.height}; }"
    )
    verdict = page.locator(".auv-verdict").first.bounding_box()

    def vehicle_share() -> float:
        shot = page.screenshot(path=SHARE_SCREENSHOT)
        img = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB")).astype(int)
        x0, y0 = int(canvas["x"]), int(canvas["y"])
        x1 = int(min(canvas["x"] + canvas["width"], 1280 - 440))  # the control panel's column
        region = img[y0 : int(y0 + canvas["height"]), x0:x1]
        r, g, b = region[..., 0], region[..., 1], region[..., 2]
        coloured = (np.abs(r - g) + np.abs(g - b) + np.abs(r - b)) > 60  # hull blue, ducts orange
        # The floating verdict window (400 px wide, its header ~60 px above its first line) sits over the
        # bottom-left corner: leave it out.
        top, right = int(verdict["y"] - 60 - y0), int(verdict["x"] + 410 - x0)
        coloured[max(top, 0) :, : max(right, 0)] = False
        return float(coloured.mean())

    # Frames arrive as the software renderer draws them: wait on the share, for a time rather than a count
    # of screenshots (a loaded machine takes each one slowly; the suite saw 9.4 % once at its cold start
    # after 40 screenshots, 11.7 % when quiet).
    deadline = time.monotonic() + 60.0
    while True:
        share = vehicle_share()
        if share > 0.10 or time.monotonic() > deadline:
            break
    assert share > 0.10, f"the vehicle covers {share:.1%} of the view"


def test_keys_undo_delete_deselect_and_the_title(page, fresh) -> None:
    open_studio(page, fresh)
    _wait(page, "thrust–drag")
    assert page.title() == "AUV Studio"
    _pick(page, "v-top-aft")
    page.mouse.click(300, 700)  # focus the page (the scene), not a field
    page.keyboard.press("Delete")
    _wait(page, "deleted v-top-aft")
    assert "v-top-aft" not in fresh.session.design.thruster_names
    page.keyboard.press("Control+z")
    _wait(page, "undone: delete v-top-aft")
    assert "v-top-aft" in fresh.session.design.thruster_names
    page.keyboard.press("Control+Shift+z")
    _wait(page, "redone: delete v-top-aft")
    page.keyboard.press("Escape")
    page.wait_for_function(
        "() => !(" + HAS_NODE + ")('/vehicle/drag/' + 'h-front-starboard')", timeout=30_000
    )
    assert _tab_of(fresh).selected is None


def test_a_refused_upload_is_red_and_never_says_uploaded_successfully(page, fresh, tmp_path) -> None:
    open_studio(page, fresh)
    before = fresh.session.design
    bad = tmp_path / "broken.yaml"
    bad.write_text("schema_version: 1\nname: [broken\n")
    page.get_by_role("tab", name="Files").click()
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Upload design YAML").click()
    chooser.value.set_files(str(bad))
    _wait(page, "Not opened: broken.yaml")
    assert fresh.session.design == before
    shown = page.inner_text("body")
    assert "File uploaded successfully" not in shown and "unchanged" in shown


def test_the_run_plots_in_seconds_resets_when_paused_and_the_camera_keeps_up(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(HAS_NODE, arg="/vehicle", timeout=60_000)
    fresh.sim_set(wrench=[30.0, 0, 0, 0, 0, 0])  # surge, attitude held
    page.get_by_role("tab", name="Simulate").click()
    page.get_by_role("button", name="Play").click()
    page.wait_for_function(
        "() => { const o = window.__viserMutable.nodeRefFromName['/vehicle']; return o && o.position.length() > 1.0; }",
        timeout=120_000,
    )
    page.get_by_role("button", name="Pause").click()
    text = page.inner_text("body")
    assert "t (s)" in text and "1/1/70" not in text and "12:00" not in text
    # The follow camera kept the vehicle in view: it looks at the vehicle, wherever it went.
    distance = page.evaluate(
        """() => { const m = window.__viserMutable; const o = m.nodeRefFromName['/vehicle'];
                   const p = o.getWorldPosition(new o.position.constructor()); return m.camera.position.distanceTo(p); }"""
    )
    assert distance < 3.0
    page.get_by_role("button", name="Reset").click()
    page.wait_for_function(
        "() => window.__viserMutable.nodeRefFromName['/vehicle'].position.length() < 1e-6", timeout=30_000
    )
    _wait(page, "reset to the design pose")


# The number in the box labelled `label` (viser's label is a sibling of the input, not tied to it), as [x].
_BOXES_JS = """(label) => {
  const x = document.evaluate(`//label[normalize-space(.)='${label}']/ancestor::*[.//input][1]//input`, document,
                              null, XPathResult.FIRST_ORDERED_NODE_TYPE, null).singleNodeValue;
  return x && x.value !== '' ? [parseFloat(x.value)] : null;
}"""
