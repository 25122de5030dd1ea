"""The studio page in a real browser: it connects, shows the analysis and renders the hull."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import viser

from studio.analysis import analyze
from studio.presets import load_preset
from studio.ui.app import build_scene

SHOTS = Path(__file__).resolve().parents[2] / "docs"


@pytest.fixture(scope="module")
def studio_url():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    build_scene(server, analyze(load_preset()))
    yield f"http://127.0.0.1:{server.get_port()}"
    server.stop()


def test_page_connects_shows_the_analysis_and_renders_the_hull(page, studio_url) -> None:
    from PIL import Image

    page.goto(studio_url)
    page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
    page.get_by_text("rank 6", exact=False).first.wait_for(timeout=60_000)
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
