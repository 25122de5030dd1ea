"""The studio page in a real browser: it connects, shows the analysis and renders the hull."""

from __future__ import annotations

import io

import numpy as np

from .conftest import open_studio


def test_page_connects_shows_the_analysis_and_renders_the_hull(page, studio) -> None:
    from PIL import Image

    open_studio(page, studio)
    page.get_by_role("tab", name="Analysis").click()
    page.wait_for_function("() => document.body.innerText.includes('rank 6')", timeout=60_000)
    page.wait_for_function(
        "() => window.__viserMutable && window.__viserMutable.nodeRefFromName['/vehicle/hull'] !== undefined",
        timeout=60_000,
    )

    def hull_pixels() -> int:
        img = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
        # The hull is drawn in blue; the background is near white and grey. Count blue pixels.
        r, b = img[..., 0], img[..., 2]
        return int((((b - r) > 40) & (b > 120)).sum())

    # The node exists before its first frame is drawn: poll frames until the hull shows (or time out).
    count = 0
    for _ in range(40):
        count = hull_pixels()
        if count > 8000:
            break
    assert count > 8000, f"only {count} hull-coloured pixels"
    assert "surge" in page.inner_text("body")
