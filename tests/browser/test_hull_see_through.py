"""The hull in the page is see-through by default, so what lies inside it shows, and solid when the designer
ticks "opaque hull" (until stop 31 the page drew it solid either way: the glTF material ignored the alpha
of its vertex colours)."""

from __future__ import annotations

from tests.browser.conftest import open_studio

# The hull's three.js material: [transparent, opacity], or null before it is drawn.
HULL_MATERIAL = """() => { const o = window.__viserMutable && window.__viserMutable.nodeRefFromName['/vehicle/hull'];
  let out = null; if (o) o.traverse((c) => { if (c.isMesh && c.material && !out) out = [c.material.transparent, c.material.opacity]; });
  return out; }"""


def test_the_hull_is_see_through_until_the_designer_asks_for_it_opaque(page, studio) -> None:
    open_studio(page, studio)
    page.wait_for_function(
        "() => { const m = ("
        + HULL_MATERIAL
        + ")(); return !!m && m[0] && Math.abs(m[1] - 150 / 255) < 1e-3; }",
        timeout=60_000,
    )
    page.get_by_role("tab", name="Hull").click()
    page.get_by_role("checkbox", name="opaque hull").check()
    page.wait_for_function(
        "() => { const m = (" + HULL_MATERIAL + ")(); return !!m && !m[0] && m[1] === 1; }", timeout=60_000
    )
    page.get_by_role("checkbox", name="opaque hull").uncheck()
    page.wait_for_function(
        "() => { const m = (" + HULL_MATERIAL + ")(); return !!m && m[0]; }", timeout=60_000
    )
