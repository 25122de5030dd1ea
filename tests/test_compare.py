"""Comparison: the documented rows, correct best-marking, and each output format."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import re

import pytest

from studio.cli import COMPARE_FORMATS
from studio.errors import DesignError
from studio.io.presets import load_preset
from studio.sim.compare import FORMATS, _mark, compare, render
from studio.vehicle.analysis import analyze

from .cli_in_process import run_cli
from .conftest import ROOT


@pytest.fixture(scope="module")
def two():
    paper = load_preset()
    # The same vehicle with its two bottom (roll) thrusters removed: it loses roll and capacity.
    fewer = dataclasses.replace(paper, name="no-bottom-pair", thrusters=paper.thrusters[:6])
    return compare([paper, fewer])


def _row(c, name):
    return next(r for r in c.rows if r.name == name)


def test_the_documented_rows_are_there(two) -> None:
    names = {r.name for r in two.rows}
    for expected in (
        "mass",
        "displaced volume",
        "net buoyancy, size of B − W",  # no pipe: it would split a Markdown table cell
        "rank",
        "lost DoF",
        "σ_min (scaled)",
        "condition number",
        "BG (CG below CB)",
        "roll period",
        "pitch period",
        "max surge speed (attitude held)",
        "surge drag at 1 m/s",
        "force needed in 0.4 m/s current",
        "thruster effort Σ|f| in 0.4 m/s current",
        "margin in 0.8 m/s current",
        "margin in 1.2 m/s current",
    ):
        assert expected in names, expected
    for dof in ("surge", "sway", "heave", "roll", "pitch", "yaw"):
        assert f"{dof} +" in names and f"{dof} −" in names
        assert f"{dof} rise time" in names and f"{dof} settling time" in names and f"{dof} overshoot" in names
    for dof in ("surge", "sway", "heave"):
        assert f"{dof} thrust–drag offset" in names


def test_values_and_best_marking(two) -> None:
    assert _row(two, "rank").values == (6, 5) and _row(two, "rank").best == {0}
    assert _row(two, "lost DoF").values == ("none", "roll") and not _row(two, "lost DoF").best
    heave = _row(two, "heave +")
    # Four verticals against the top two alone; the bottom pair's forward (downward) thrust is what its
    # jets, blowing up into the hull, leave of it (studio.vehicle.jets).
    bottom = analyze(load_preset()).thrust_max_n[6:8].sum()
    assert heave.values[0] == pytest.approx(heave.values[1] + bottom) and heave.best == {0}
    surge = _row(two, "surge +")
    assert surge.values[0] == pytest.approx(surge.values[1]) and surge.best == {0, 1}  # a tie marks both
    assert _row(two, "mass").best == frozenset()  # no better direction: information only
    assert _row(two, "roll rise time").values[1] == "n/a"
    speed = _row(two, "max surge speed (attitude held)").values[0]
    # The oval's 103 N of surge thrust at rest falls with the inflow (the bilinear model) and meets the drag
    # at the steady top speed ahead, the power row's 3.17 m/s, far below the 5.5 m/s that 103 N would
    # reach against the drag. There all four horizontals are at full throttle with no yaw moment to spare,
    # so the attitude holds only just below it: the simulated row is the power row's top speed or a little
    # under it, never above.
    a = analyze(load_preset())
    top = _row(two, "steady top speed ahead (thrust falling with inflow)").values[0]
    assert top == a.performance.top_speeds_m_s[0]
    assert 0.99 * top <= speed <= top


def test_mark_ignores_text_and_respects_direction() -> None:
    assert _mark((1.0, "n/a", 3.0), "higher") == {2}
    assert _mark((1.0, "n/a", 3.0), "lower") == {0}
    assert _mark((None, 2.0), "lower") == frozenset()  # one number alone is not a comparison
    assert _mark((2.0, 2.0 + 1e-13), "higher") == {0, 1}


def test_formats(two) -> None:
    assert COMPARE_FORMATS == FORMATS
    md = render(two, "markdown")
    rank_line = next(line for line in md.splitlines() if line.startswith("| rank"))
    assert re.search(r"\| 6 \*\*★\*\* \| 5 \|", rank_line)
    rows = list(csv.reader(io.StringIO(render(two, "csv"))))
    assert rows[0] == ["group", "row", "unit", "paper-oval-hover", "no-bottom-pair", "best"]
    rank = next(r for r in rows if r[1] == "rank")
    assert rank[3:] == ["6", "5", "paper-oval-hover"]
    data = json.loads(render(two, "json"))
    assert next(r for r in data["rows"] if r["row"] == "rank")["best"] == ["paper-oval-hover"]
    page = render(two, "html")
    assert page.count("<svg") >= 2 and "<script" not in page
    assert not re.search(r"(src|href)=\"https?://", page)  # works offline: nothing fetched
    assert 'class="best"' in page
    assert "rank" in render(two, "table")


def test_duplicate_names_are_refused() -> None:
    with pytest.raises(DesignError, match="appears twice"):
        compare([load_preset(), load_preset()], simulate_rows=False)


def test_cli_compare_writes_a_report(tmp_path, capsys) -> None:
    out = tmp_path / "cmp.html"
    fewer = tmp_path / "fewer.yaml"
    text = (
        (ROOT / "presets" / "paper-oval-hover.yaml")
        .read_text()
        .replace("name: paper-oval-hover", "name: other")
    )
    fewer.write_text(text)
    done = run_cli(
        capsys,
        "compare",
        str(fewer),
        "--preset",
        "paper-oval-hover",
        "--format",
        "html",
        "-o",
        str(out),
        "--no-simulation",
    )
    assert done.returncode == 0, done.stderr
    assert "<table" in out.read_text() and "other" in out.read_text()


def test_station_keeping_reports_the_force_needed_and_the_thrusters_effort_apart(two) -> None:
    from studio.sim.model import SimModel

    m = SimModel.from_analysis(analyze(load_preset()))
    for speed in (0.4, 0.8, 1.2):
        force = _row(two, f"force needed in {speed:g} m/s current").values[0]
        effort = _row(two, f"thruster effort Σ|f| in {speed:g} m/s current").values[0]
        # Holding station against a current is holding the hull's drag at that speed through the water.
        drag = float(m.d_lin[0] * speed + m.d_quad[0] * speed * speed)
        assert force == pytest.approx(drag, rel=0.01)
        # The paper's horizontals are vectored at 45°: each newton of surge costs √2 N of thrust.
        assert effort == pytest.approx(2**0.5 * force, rel=0.03)
    assert _row(two, "force needed in 0.4 m/s current").unit == "N"
    assert _row(two, "thruster effort Σ|f| in 0.4 m/s current").better == "lower"


def test_every_markdown_row_has_one_cell_per_column(two) -> None:
    """A label with a pipe once split its row and shifted the values under the wrong designs."""
    md = render(two, "markdown")
    rows = [line for line in md.splitlines() if line.startswith("|")]
    header = rows[0]

    def cells(line: str) -> list[str]:
        return re.split(r"(?<!\\)\|", line.strip().strip("|"))  # an escaped pipe stays inside its cell

    assert len(rows) > 40
    bad = [line for line in rows if len(cells(line)) != len(cells(header))]
    assert bad == []
    units = [line for line in rows[2:] if not line.startswith("| **")]  # group headings carry no unit
    assert all(cells(line)[1].strip() for line in units[:5])
