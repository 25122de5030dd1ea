"""Hull from CAD in a real browser (issue 20, item 6): a STEP file uploaded through the Files tab's file input
becomes the design's mesh hull, its volume in the Analysis report; an IGES file is refused in words and the
design is left as it was.

The STEP file is ``tests/data/cylinder-hull.step``, a hand-written AP214 B-rep cylinder (500 mm long, 200 mm
across; ``tests/data/README.md``), which OpenCASCADE tessellates through cascadio as a designer's CAD export
would be. Its closed-form volume π r² L = 15.708 L is what the report must show (the tessellation is 0.007 %
under it, so the figure at 0.01 L reads 15.707 L).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from .conftest import open_studio
from .page_js import HAS_NODE, SHOWS, close_toast

STEP_HULL = Path(__file__).resolve().parents[1] / "data" / "cylinder-hull.step"
UPLOAD_HULL = "Upload hull mesh (STL/OBJ/GLB/PLY in metres, or STEP)"

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("cascadio") is None,
    reason='reading STEP needs the cad extra (pip install "auv-studio[cad]"; the test extra brings it)',
)


def _upload_hull(page, path: Path) -> None:
    files = page.get_by_role("tab", name="Files")
    files.wait_for(timeout=120_000)  # the tab's panels are built after the page connects
    files.click()
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name=UPLOAD_HULL).click()
    chooser.value.set_files(str(path))


def test_an_uploaded_step_file_becomes_the_mesh_hull(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
    close_toast(page)
    assert fresh.session.design.hull.shape != "mesh"
    _upload_hull(page, STEP_HULL)
    # The 200 mm cylinder is slimmer than the 250 mm oval and its flat ends stand where the oval curves: the
    # studio offers to re-seat the thrusters on it (as for any mesh) before taking it.
    page.wait_for_function(SHOWS, arg="cylinder-hull.step would swallow or strand thrusters", timeout=120_000)
    assert fresh.session.design.hull.shape != "mesh"
    page.get_by_role("button", name="Re-seat them and use this hull").click()
    page.wait_for_function(SHOWS, arg="hull replaced by 'cylinder-hull.step'; re-seated", timeout=120_000)
    hull = fresh.session.design.hull
    assert hull.shape == "mesh" and hull.file is not None and hull.file.endswith(".step"), hull
    page.get_by_role("tab", name="Analysis").click()
    page.wait_for_function(SHOWS, arg="(hull 15.707 L)", timeout=120_000)
    assert fresh.session.analysis.hull.volume_m3 == pytest.approx(0.015707963, rel=1e-4)


def test_an_uploaded_iges_file_is_refused_with_what_to_export_and_changes_nothing(
    page, fresh, tmp_path
) -> None:
    open_studio(page, fresh)
    page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
    close_toast(page)
    before, revision = fresh.session.design, fresh.session.revision
    iges = tmp_path / "hull.igs"
    # The start of an IGES file's Start and Global sections: the studio refuses it by its type, unread.
    iges.write_text(
        "AUV Studio test hull                                                    S      1\n"
        "1H,,1H;,4Hhull,8Hhull.igs,,,32,38,6,308,15,,1.,2,2HMM,1,0.08,13H261223.000000,G      1\n"
    )
    _upload_hull(page, iges)
    page.wait_for_function(SHOWS, arg="export the hull from your CAD tool as STEP", timeout=60_000)
    shown = page.inner_text("body")
    assert "Mesh not used" in shown and "does not read" in shown, shown
    assert fresh.session.design == before and fresh.session.revision == revision
