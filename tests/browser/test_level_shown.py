"""The Analysis report in a real browser says when a steady case holds the vehicle at a level attitude it
cannot keep (``studio.vehicle.performance.level_limit``): the BlueROV2-like preset, opened from the Files
tab, has pitch uncontrolled and open-loop stable only up to 0.622 m/s."""

from __future__ import annotations

from .conftest import open_preset, open_studio
from .page_js import SHOWS


def test_the_report_says_the_rov_cannot_stay_level_in_a_fast_current(page, fresh) -> None:
    open_studio(page, fresh)
    open_preset(page, "vectored-6-rov")
    page.get_by_role("tab", name="Analysis").click()
    # The report's power part is computed off the drag path and follows the verdict.
    page.wait_for_function(
        SHOWS, arg="cannot stay level at 0.8 m/s: pitch is open-loop unstable", timeout=120_000
    )
    shown = page.inner_text("body")
    assert "cannot stay level at 1.2 m/s" in shown
    assert "cannot stay level at 0.4 m/s" not in shown
    assert "keeps only up to 0.622 m/s" in shown
