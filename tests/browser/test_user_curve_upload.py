"""A designer's thruster curve in a real browser (issue 20, item 4: "per thruster the catalog model (T200, T100,
user curve file)"): upload a curve file for one thruster in the Power tab and see its figures change — its model,
its full-throttle thrust and power there, and its limits in the design — while the other thrusters keep theirs.

The file is a thruster 1.5 times as strong as the T200 at 12 V: the shipped T200 table's 12 V rows with the
thrust scaled (what a designer who measured their own thruster at one voltage would upload).
"""

from __future__ import annotations

import importlib.resources

import pytest

from studio.vehicle.catalog import KGF_N

from .conftest import open_studio
from .page_js import HAS_NODE, SHOWS, close_toast

THRUSTER = "h-front-starboard"
SCALE = 1.5


def _curve_file(tmp_path) -> tuple[str, float]:
    """Write the scaled 12 V table; return its path and its full-throttle forward thrust (kgf)."""
    text = (
        importlib.resources.files("studio")
        .joinpath("data")
        .joinpath("thrusters")
        .joinpath("t200.csv")
        .read_text(encoding="utf-8")
    )
    lines = ["# A T200 at 12 V with 1.5 times its thrust (a test thruster)"]
    best = 0.0
    for line in text.splitlines():
        if line.startswith("voltage_v"):
            lines.append(line)
        elif line and not line.startswith("#") and line.split(",")[0] == "12":
            cells = line.split(",")
            kgf = float(cells[5]) * SCALE
            cells[5] = repr(kgf)
            best = max(best, kgf)
            lines.append(",".join(cells))
    path = tmp_path / "big-t200.csv"
    path.write_text("\n".join(lines) + "\n")
    return str(path), best


def _station_keeping_w(analysis) -> float:
    case = next(c for c in analysis.performance.cases if c.name == "station keeping 0.8 m/s")
    assert case.total_power_w is not None
    return case.total_power_w


def test_an_uploaded_curve_becomes_one_thrusters_model_and_its_figures_change(page, fresh, tmp_path) -> None:
    path, forward_kgf = _curve_file(tmp_path)
    open_studio(page, fresh)
    power = page.get_by_role("tab", name="Power")
    power.wait_for(timeout=120_000)  # the tab's panels are built after the page connects
    page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
    close_toast(page)
    power.click()
    before = fresh.session.design
    t0 = before.thrusters[before.thruster_names.index(THRUSTER)]
    page.wait_for_function(SHOWS, arg=f"{THRUSTER}: T200-12V at 12.0 V: full throttle", timeout=60_000)
    held_before = _station_keeping_w(fresh.session.analysis)
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Upload thruster curve (CSV)").click()
    chooser.value.set_files(path)
    expected = f"{THRUSTER}: big-t200 (your curve) at 12.0 V: full throttle {forward_kgf:.2f} kgf forward"
    page.wait_for_function(SHOWS, arg=expected, timeout=120_000)
    after = fresh.session.design
    t1 = after.thrusters[after.thruster_names.index(THRUSTER)]
    assert t1.model == "big-t200" and [c.name for c in after.thruster_curves] == ["big-t200"]
    assert t1.max_forward_n == pytest.approx(forward_kgf * KGF_N, rel=1e-12)
    assert t1.max_forward_n == pytest.approx(SCALE * t0.max_forward_n, rel=1e-9)
    assert (t1.mass_kg, t1.volume_m3) == (t0.mass_kg, t0.volume_m3)
    # The other thrusters keep their T200-12V, and the analysis prices the new one from its curve.
    assert all(t.model == "T200-12V" for t in after.thrusters if t.name != THRUSTER)
    # A stronger thruster at the same power per command holds the 0.8 m/s current on less power.
    held_after = _station_keeping_w(fresh.session.analysis)
    assert held_after < held_before - 0.5, (held_before, held_after)
    # One undo step takes it all back, curve included.
    fresh.session.undo()
    page.wait_for_function(SHOWS, arg=f"{THRUSTER}: T200-12V at 12.0 V: full throttle", timeout=60_000)
    assert fresh.session.design == before


def test_a_bad_curve_file_is_refused_naming_its_line_and_changes_nothing(page, fresh, tmp_path) -> None:
    bad = tmp_path / "broken.csv"
    bad.write_text(
        "voltage_v,command_us,rpm,current_a,power_w,thrust_kgf\n"
        "12,1100,2600,12,144,-2.9\n12,1500,0,0,0,0\n12,1400,2700,13,160,-2.0\n12,1900,2700,13,160,3.7\n"
    )
    open_studio(page, fresh)
    power = page.get_by_role("tab", name="Power")
    power.wait_for(timeout=120_000)  # the tab's panels are built after the page connects
    page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
    close_toast(page)
    power.click()
    before, revision = fresh.session.design, fresh.session.revision
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Upload thruster curve (CSV)").click()
    chooser.value.set_files(str(bad))
    page.wait_for_function(
        SHOWS, arg="broken.csv line 4, column command_us: 1400 µs is not above", timeout=60_000
    )
    assert "nothing changed" in page.inner_text("body")
    assert fresh.session.design == before and fresh.session.revision == revision
