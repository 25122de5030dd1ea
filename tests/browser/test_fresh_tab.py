"""A tab opened later shows what a tab open all along shows (issue 24 item 3: a new tab's verdict goes out on
its own window before its panels, ``studio/ui/first_window.py``): the same verdict, the same panels and
values, the same scene; and one opened while another tab holds a drag shows the shared design, not the drag,
then follows the release."""

from __future__ import annotations

from .conftest import open_studio
from .page_js import FRAMES, HAS_NODE, pick_thruster, press_and_move

VERDICT = "() => [...document.querySelectorAll('.auv-verdict')].map((e) => e.textContent).join('\\n')"
VERDICT_IS = f"(text) => ({VERDICT})() === text"
NODES = "() => Object.keys(window.__viserMutable.nodeRefFromName).sort()"
NODES_ARE = f"(names) => JSON.stringify(({NODES})()) === JSON.stringify(names)"
# What the control panel shows: every tab's label and every field's label and value, hidden tabs included.
PANEL = """() => [...document.querySelectorAll('[role=tab], label, input, button')].map((e) =>
  e.tagName === 'INPUT' ? `${e.getAttribute('aria-label') || ''}=${e.value}` : e.textContent.trim()).join('|')"""
PANEL_IS = f"(text) => ({PANEL})() === text"


def _new_page(browser):
    return browser.new_context(viewport={"width": 1280, "height": 800}).new_page()


def test_a_fresh_tab_shows_the_verdict_panels_and_scene_of_a_tab_open_before(browser, fresh) -> None:
    first, later = _new_page(browser), _new_page(browser)
    try:
        open_studio(first, fresh)
        first.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
        first.evaluate(FRAMES, 3)
        verdict, nodes, panel = first.evaluate(VERDICT), first.evaluate(NODES), first.evaluate(PANEL)
        assert "rank 6" in verdict and "/vehicle/selected" in nodes and "Thrusters" in panel
        open_studio(later, fresh)
        later.wait_for_function(VERDICT_IS, arg=verdict, timeout=60_000)
        later.wait_for_function(NODES_ARE, arg=nodes, timeout=60_000)
        later.wait_for_function(PANEL_IS, arg=panel, timeout=60_000)
        # Both stay so: neither was caught on its way.
        assert later.evaluate(VERDICT) == first.evaluate(VERDICT) == verdict
        assert later.evaluate(PANEL) == first.evaluate(PANEL) == panel
    finally:
        first.context.close()
        later.context.close()


def test_a_tab_opened_during_a_drag_shows_the_design_then_the_release(browser, fresh) -> None:
    dragging, later = _new_page(browser), _new_page(browser)
    try:
        open_studio(dragging, fresh)
        before = dragging.evaluate(VERDICT)
        gizmo = pick_thruster(dragging, "v-top-front")
        revision = fresh.session.revision
        press_and_move(dragging, gizmo, [0.07, 0.0, 0.0], [-0.04, 0.0, 0.0])
        assert fresh.drags.wait_idle(60.0)
        dragging.wait_for_function(f"(text) => ({VERDICT})() !== text", arg=before, timeout=30_000)
        preview = dragging.evaluate(VERDICT)
        assert fresh.session.revision == revision, "the held drag was committed"
        open_studio(later, fresh)
        later.wait_for_function(VERDICT_IS, arg=before, timeout=60_000)  # the design's, not the drag's
        assert later.evaluate(VERDICT) != preview
        dragging.mouse.up()
        later.wait_for_function(f"(text) => ({VERDICT})() !== text", arg=before, timeout=60_000)
        assert fresh.drags.wait_idle(60.0)
        assert fresh.session.revision > revision
        dragging.wait_for_function(VERDICT_IS, arg=later.evaluate(VERDICT), timeout=30_000)
        later.wait_for_function(VERDICT_IS, arg=dragging.evaluate(VERDICT), timeout=30_000)
    finally:
        dragging.context.close()
        later.context.close()
