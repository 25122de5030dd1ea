"""First Play on a fresh install (issue 22 item 9): on a cold numba cache the page says the simulator is being
prepared, with its progress, before anyone presses Play; the pose target's marker shows as soon as that drive
is chosen; a Play pressed meanwhile says it starts once ready, and the run then moves. ``auv-studio serve`` in
its own process, in chromium, with its own NUMBA_CACHE_DIR holding the analysis kernels but none of the
simulator's (``tests.served.analysis_cached``): the simulator is compiled from scratch, as on a fresh install,
without the studio's own analysis compile beside it."""

from __future__ import annotations

import shutil

from studio.io.presets import preset_path
from tests.served import ServedStudio, analysis_cached

from .page_js import SHOWS, close_toast

#: Resolves once the Simulate status reports simulated time past `t` seconds.
RUN_PAST = r"""(t) => {
  const m = document.body.innerText.match(/\bt (\d+(?:\.\d+)?) s · position/);
  return !!m && parseFloat(m[1]) > t;
}"""

#: Whether the page's scene shows the pose target's marker.
TARGET_SHOWN = (
    "() => { const t = window.__viserMutable.nodeRefFromName['/target']; return !!t && t.visible; }"
)


def test_the_page_says_the_simulator_is_being_prepared_and_play_works_once_ready(page, tmp_path) -> None:
    design = tmp_path / "design.yaml"
    shutil.copy(preset_path("paper-oval-hover"), design)
    cache = analysis_cached(tmp_path / "numba-cache")
    served = ServedStudio(design, tmp_path / "home", timeout_s=600.0, env={"NUMBA_CACHE_DIR": str(cache)})
    try:
        page.goto(served.url)
        page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=120_000)
        close_toast(page)
        page.get_by_role("tab", name="Simulate").click()
        page.wait_for_function(SHOWS, arg="preparing the simulator (first run only", timeout=120_000)
        page.wait_for_function(SHOWS, arg="parts ready", timeout=30_000)  # with its progress
        # The pose target's marker is the scene's: choosing that drive shows it now, not once compiled.
        assert not page.evaluate(TARGET_SHOWN)
        page.get_by_role("combobox", name="drive").click()
        page.get_by_role("option", name="pose target", exact=True).click()
        page.wait_for_function(TARGET_SHOWN, timeout=30_000)
        assert "preparing the simulator" in page.inner_text("body")
        page.get_by_role("button", name="Play", exact=True).click()
        page.wait_for_function(SHOWS, arg="The run starts as soon as it is ready", timeout=60_000)
        # Once compiled the run moves by itself: the Play pressed while it was being prepared was kept.
        page.wait_for_function(RUN_PAST, arg=0.5, timeout=900_000)
        assert "preparing the simulator" not in page.inner_text("body")
        assert served.alive()
    finally:
        served.stop()
