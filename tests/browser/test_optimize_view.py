"""The Optimise tab in a real browser: run a small search, see the ghosts and the comparison, accept it."""

from __future__ import annotations

import numpy as np

from .conftest import newest_tab, open_studio
from .page_js import HAS_NODE

SCREENSHOT = "/tmp/optimise.png"


def _frame_for_screenshot(page, studio) -> None:
    """Close the software-rendering toast and bring the camera closer to the vehicle."""
    toast = page.locator("#webgl-software-rendering button")
    if toast.count():
        toast.first.click()
    hull = studio.session.analysis.hull
    centre = hull.centroid_m
    offset = 0.6 * float(hull.extents_m.max()) * np.array([1.1, 1.0, -0.75])
    for client in studio.server.get_clients().values():
        with client.atomic():
            client.camera.look_at = tuple(centre)
            client.camera.position = tuple(centre + offset)
    page.wait_for_function("() => !document.getElementById('webgl-software-rendering')", timeout=10_000)
    # The three.js scene is the NED world turned by the up-direction rotation, which keeps distances from
    # the origin: wait until the camera is as far from it as the position set.
    page.wait_for_function(
        "(r) => Math.abs(window.__viserMutable.camera.position.length() - r) < 1e-3",
        arg=float(np.linalg.norm(centre + offset)),
        timeout=10_000,
    )


def test_run_preview_and_accept_an_optimised_layout(browser, studio) -> None:
    context = browser.new_context(viewport={"width": 1280, "height": 1200})
    page = context.new_page()
    try:
        known = tuple(studio.tabs.values())
        open_studio(page, studio)
        panel = newest_tab(studio, known).optimise
        # A small search (about a second): the controls are set from Python, as this tab then shows them.
        for handle, value in (
            (panel.controls.count, 6),
            (panel.controls.generations, 15),
            (panel.controls.population, 6),
            (panel.controls.refinement, 200),
        ):
            handle.value = value
        page.get_by_role("tab", name="Optimise").click()
        page.get_by_role("button", name="Run optimiser").click()
        page.wait_for_function("() => document.body.innerText.includes('Accept or Discard')", timeout=60_000)
        shown = page.inner_text("body")
        assert "open design" in shown and "optimised" in shown and "T1s, T1p, T2s, T2p, T3s, T3p" in shown
        arrows = f"{panel.ghost_prefix}/arrows"
        page.wait_for_function(HAS_NODE, arg=arrows, timeout=30_000)
        _frame_for_screenshot(page, studio)
        page.get_by_role("button", name="Accept (undoable)").scroll_into_view_if_needed()
        page.screenshot(path=SCREENSHOT)

        before = studio.session.design
        page.get_by_role("button", name="Accept (undoable)").click()
        page.wait_for_function(
            "() => document.body.innerText.includes('Accepted: 6 thrusters')", timeout=30_000
        )
        assert studio.session.design != before
        assert studio.session.design.thruster_names == ("T1s", "T1p", "T2s", "T2p", "T3s", "T3p")
        page.wait_for_function(f"(name) => !({HAS_NODE})(name)", arg=arrows, timeout=30_000)  # ghosts removed
        # The Analysis tab now reports the optimised layout: its thrusters' N−1 lines, its rank.
        page.get_by_role("tab", name="Analysis").click()
        page.wait_for_function("() => document.body.innerText.includes('without T3p')", timeout=30_000)
        assert "Allocation (6 thrusters)" in page.inner_text("body")
        # One Undo brings the previous layout back.
        page.get_by_role("button", name="Undo").first.click()
        page.wait_for_function(
            "() => document.body.innerText.includes('Allocation (8 thrusters)')", timeout=30_000
        )
        assert studio.session.design == before
    finally:
        context.close()
