"""On a software renderer (these tests' SwiftShader) the page's WebGL canvas is made without multisampling:
a frame cost the page's software GL about a third more with viser's 4 samples (``page_script`` module doc).
The scene is still drawn."""

from __future__ import annotations

from tests.browser.conftest import open_studio
from tests.browser.page_js import HAS_NODE

CANVAS = """() => { const c = window.__viserMutable.canvas; const gl = c.getContext('webgl2') || c.getContext('webgl');
  return [gl.getContextAttributes().antialias, gl.getParameter(gl.SAMPLES), window.__auvSoftwareGl ? window.__auvSoftwareGl() : null]; }"""


def test_a_software_renderers_canvas_has_no_multisampling(page, studio) -> None:
    open_studio(page, studio)
    page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
    antialias, samples, software = page.evaluate(CANVAS)
    assert software is True  # the test browser renders with SwiftShader
    assert antialias is False and samples == 0
