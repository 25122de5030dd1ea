"""The grid under the vehicle is drawn as lines, under the hull: its cells and sections are in the page's
scene, below the hull's lowest point (NED: larger z)."""

from __future__ import annotations

from tests.browser.conftest import open_studio
from tests.browser.page_js import HAS_NODE

# In the scene's own (NED) frame: the grid frame's depth, and the hull mesh's lowest point (the vehicle at rest,
# at the origin; each mesh's box in its node's frame).
BELOW = """() => { const m = window.__viserMutable.nodeRefFromName; let lowest = -Infinity;
  m['/vehicle/hull'].traverse((c) => { if (c.geometry) { c.geometry.computeBoundingBox(); lowest = Math.max(lowest, c.geometry.boundingBox.max.z); } });
  return [m['/grid'].position.z, m['/grid/cells'].position.z, m['/grid/sections'].position.z, lowest,
          m['/grid/cells'].visible && m['/grid/sections'].visible]; }"""


def test_the_grid_is_drawn_as_lines_under_the_hull(page, studio) -> None:
    open_studio(page, studio)
    for name in ("/grid/cells", "/grid/sections", "/vehicle/hull"):
        page.wait_for_function(HAS_NODE, arg=name, timeout=60_000)
    grid_z, cells_z, sections_z, hull_bottom, shown = page.evaluate(BELOW)
    assert shown is True
    assert cells_z == sections_z == 0.0  # in the grid's frame, which sits below the hull
    assert grid_z > hull_bottom > 0.0
