"""Design sweeps: the spec and its errors, the variants, the rows against analyze(), CSV, HTML, and the
same rows serially and on a real local Dask cluster."""

from __future__ import annotations

import copy
import csv
import dataclasses
import io
import math
from pathlib import Path
from typing import Any

import pytest

from studio.errors import DesignError
from studio.io.design_yaml import dumps
from studio.io.presets import load_preset
from studio.parallel import Evaluator
from studio.sweep import (
    METRIC_COLUMNS,
    SweepResult,
    Variant,
    evaluate_variant,
    pinned_base,
    run_sweep,
    sweep_spec_from_dict,
    variant_design,
    variants,
)
from studio.sweep.report import render_html
from studio.sweep.run import SweepContext
from studio.sweep.spec import load_sweep_spec
from studio.vehicle.analysis import analyze

ROOT = Path(__file__).resolve().parent.parent
FRONT = ["h-front-starboard", "h-front-port"]
S = math.sqrt(0.5)


def spec_data(*variables: dict[str, Any], **top: Any) -> dict[str, Any]:
    return {"base": "paper-oval-hover", "variables": list(variables), **top}


def spec(*variables: dict[str, Any], **top: Any):
    return sweep_spec_from_dict(spec_data(*variables, **top))


LENGTH = {"field": "hull.length_m", "values": [0.5, 0.6]}


# ----------------------------------------------------------------------------------------------------
# The spec and its errors.


def test_example_specs_load_with_their_variables() -> None:
    oval = load_sweep_spec(ROOT / "sweeps" / "oval-length-mass.yaml")
    assert oval.base_design.name == "paper-oval-hover"
    assert oval.variable_names == ("hull.length_m", "mass.mass_kg")
    assert oval.variables[1].grid_values() == (13.5, 14.5, 15.5, 16.5, 17.5)
    assert oval.n_variants == 25 <= 30
    rov = load_sweep_spec(ROOT / "sweeps" / "rov-vector-angles.yaml")
    assert rov.base_design.name == "vectored-6-rov"
    assert rov.variable_names == ("front_angle_deg", "aft_angle_deg")
    assert all(v.kind == "thruster_angle" and v.mirror and v.axis == "z" for v in rov.variables)
    assert rov.n_variants == 25


BAD_SPECS = [
    # (what is wrong, spec data, the field the error must name, a phrase of the problem)
    ("unknown top key", spec_data(LENGTH, smaples=3), "smaples", "unknown key"),
    (
        "unknown variable key",
        spec_data({"field": "hull.length_m", "valuez": [1]}),
        "variables[0].valuez",
        "unknown key",
    ),
    (
        "misspelt field",
        spec_data({"field": "hull.lenght_m", "values": [0.5]}),
        "variables[0].field",
        "no key 'lenght_m'",
    ),
    ("text field", spec_data({"field": "hull.shape", "values": [1.0]}), "variables[0].field", "not a number"),
    (
        "index out of range",
        spec_data({"field": "thrusters[8].position_m[0]", "values": [0.1]}),
        "variables[0].field",
        "out of range",
    ),
    (
        "malformed path",
        spec_data({"field": "hull..length_m", "values": [0.5]}),
        "variables[0].field",
        "not a field path",
    ),
    (
        "empty values",
        spec_data(LENGTH, {"field": "mass.mass_kg", "values": []}),
        "variables[1].values",
        "at least one value",
    ),
    (
        "text value",
        spec_data({"field": "mass.mass_kg", "values": [15, "16 kg"]}),
        "variables[0].values[1]",
        "finite number",
    ),
    (
        "values and range",
        spec_data({"field": "mass.mass_kg", "values": [15], "range": {"min": 1, "max": 2, "steps": 2}}),
        "variables[0].values",
        "got both",
    ),
    (
        "grid range without steps",
        spec_data({"field": "mass.mass_kg", "range": {"min": 14, "max": 16}}),
        "variables[0].range.steps",
        "is missing",
    ),
    (
        "empty range",
        spec_data({"field": "mass.mass_kg", "range": {"min": 16, "max": 14, "steps": 3}}),
        "variables[0].range.max",
        "must exceed min",
    ),
    ("random without samples", spec_data(LENGTH, mode="random"), "samples", "is missing"),
    ("samples in a grid", spec_data(LENGTH, samples=10), "samples", "random mode only"),
    (
        "steps in random mode",
        spec_data(
            {"field": "mass.mass_kg", "range": {"min": 14, "max": 16, "steps": 3}}, mode="random", samples=4
        ),
        "variables[0].range.steps",
        "grid mode only",
    ),
    ("negative seed", spec_data(LENGTH, mode="random", samples=4, seed=-1), "seed", "≥ 0"),
    ("unknown mode", spec_data(LENGTH, mode="latin"), "mode", "grid, random"),
    ("no variables", spec_data(), "variables", "non-empty list"),
    (
        "unknown kind",
        spec_data({"kind": "thruster_spin", "values": [1]}),
        "variables[0].kind",
        "must be one of",
    ),
    (
        "unknown thruster",
        spec_data(
            {
                "kind": "thruster_angle",
                "thrusters": ["h-front-starboard", "FL"],
                "axis": "z",
                "values_deg": [0],
            }
        ),
        "variables[0].thrusters[1]",
        "names no thruster",
    ),
    (
        "bad axis",
        spec_data({"kind": "thruster_angle", "thrusters": FRONT, "axis": "w", "values_deg": [0]}),
        "variables[0].axis",
        "x, y, z",
    ),
    (
        "mirror about y",
        spec_data(
            {"kind": "thruster_angle", "thrusters": FRONT, "axis": "y", "mirror": True, "values_deg": [0]}
        ),
        "variables[0].mirror",
        "axes x and z",
    ),
    (
        "angle in values",
        spec_data({"kind": "thruster_angle", "thrusters": FRONT, "axis": "z", "values": [0]}),
        "variables[0].values",
        "unknown key",
    ),
    (
        "too many thrusters",
        spec_data({"kind": "thruster_count", "values": [4, 9]}),
        "variables[0].values[1]",
        "within 1 … 8",
    ),
    (
        "fractional count",
        spec_data({"kind": "thruster_count", "values": [4.5]}),
        "variables[0].values[0]",
        "whole number",
    ),
    (
        "two counts",
        spec_data(
            {"kind": "thruster_count", "values": [4]}, {"kind": "thruster_count", "name": "n2", "values": [5]}
        ),
        "variables[1].kind",
        "only one thruster_count",
    ),
    (
        "duplicate column",
        spec_data(LENGTH, {"field": "hull.length_m", "values": [0.7]}),
        "variables[1].name",
        "distinct name",
    ),
    (
        "name of a result column",
        spec_data({"field": "mass.mass_kg", "name": "rank", "values": [15]}),
        "variables[0].name",
        "taken by a result column",
    ),
    ("unknown preset", {"base": "paper-oval-hovr", "variables": [LENGTH]}, "base", "unknown preset"),
    ("missing base", {"variables": [LENGTH]}, "base", "is missing"),
]


@pytest.mark.parametrize(("what", "data", "field", "phrase"), BAD_SPECS, ids=[b[0] for b in BAD_SPECS])
def test_bad_specs_are_refused_naming_the_field(what: str, data: dict, field: str, phrase: str) -> None:
    with pytest.raises(DesignError) as info:
        sweep_spec_from_dict(data)
    assert info.value.field == field, what
    assert phrase in info.value.problem, what
    assert str(info.value).startswith(f"{field}: ")


def test_spec_file_errors_are_design_errors(tmp_path: Path) -> None:
    with pytest.raises(DesignError, match="cannot read sweep spec"):
        load_sweep_spec(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: paper-oval-hover\nvariables: [\n", encoding="utf-8")
    with pytest.raises(DesignError, match="not valid YAML at line"):
        load_sweep_spec(bad)


def test_base_design_file_resolves_next_to_the_spec_and_keeps_its_mesh(tmp_path: Path) -> None:
    # A base design with a mesh hull given relative to the design file, in a folder of its own.
    (tmp_path / "designs").mkdir()
    (tmp_path / "designs" / "hull.stl").write_bytes((ROOT / "meshes" / "paper-oval.stl").read_bytes())
    base = dataclasses.replace(load_preset(), name="mesh-oval")
    text = dumps(base).replace(
        "shape: oval\n  length_m: 0.52\n  width_m: 0.25\n  height_m: 0.2\n",
        "shape: mesh\n  file: hull.stl\n  scale_m_per_unit: 1.0\n",
    )
    assert "file: hull.stl" in text
    (tmp_path / "designs" / "mesh-oval.yaml").write_text(text, encoding="utf-8")
    spec_file = tmp_path / "sweep.yaml"
    spec_file.write_text(
        "base: designs/mesh-oval.yaml\nvariables:\n  - field: mass.mass_kg\n"
        "    values: [15.0, 15.5]\n  - field: hull.scale_m_per_unit\n    values: [1.0, 0.9]\n",
        encoding="utf-8",
    )
    s = load_sweep_spec(spec_file)
    assert s.base_design.hull.file == str((tmp_path / "designs" / "hull.stl").resolve())
    result = run_sweep(s)
    assert [r["error"] for r in result.rows] == ["", "", "", ""]
    # Scaling the mesh by 0.9 scales its volume by 0.9³ (thruster bodies are not scaled).
    v_thrusters = 8 * 0.188e-3
    v1, v09 = (
        result.rows[0]["displaced_volume_m3"] - v_thrusters,
        result.rows[1]["displaced_volume_m3"] - v_thrusters,
    )
    assert v09 == pytest.approx(0.9**3 * v1, rel=1e-9)


# ----------------------------------------------------------------------------------------------------
# Variants.


def test_grid_is_the_row_major_product_of_the_values() -> None:
    s = spec(
        {"field": "hull.length_m", "values": [0.5, 0.6, 0.7]},
        {"field": "mass.mass_kg", "range": {"min": 14, "max": 16, "steps": 2}},
        {"kind": "thruster_count", "range": {"min": 7, "max": 8}},
    )
    vs = variants(s)
    assert s.n_variants == len(vs) == 12
    assert [v.index for v in vs] == list(range(12))
    expected = [(length, mass, n) for length in (0.5, 0.6, 0.7) for mass in (14.0, 16.0) for n in (7, 8)]
    assert [v.values for v in vs] == expected


def test_random_sample_is_fixed_by_its_seed() -> None:
    variables = (
        {"field": "hull.length_m", "range": {"min": 0.45, "max": 0.7}},
        {"field": "mass.mass_kg", "values": [14.0, 15.0, 16.0]},
        {"kind": "thruster_count", "range": {"min": 4, "max": 8}},
    )
    a = variants(spec(*variables, mode="random", samples=50, seed=7))
    b = variants(spec(*variables, mode="random", samples=50, seed=7))
    c = variants(spec(*variables, mode="random", samples=50, seed=8))
    assert a == b
    assert a != c
    assert len(a) == 50
    assert all(0.45 <= v.values[0] <= 0.7 for v in a)
    assert {v.values[1] for v in a} == {14.0, 15.0, 16.0}
    assert {v.values[2] for v in a} == {4, 5, 6, 7, 8}
    assert all(isinstance(v.values[2], int) for v in a)
    # Draws go variable by variable, so a variable added at the end leaves the others' draws alone.
    longer = variants(
        spec(
            *variables,
            {"field": "water.max_depth_m", "range": {"min": 10, "max": 50}},
            mode="random",
            samples=50,
            seed=7,
        )
    )
    assert [v.values[:3] for v in longer] == [v.values for v in a]


def _directions(design) -> dict[str, tuple[float, ...]]:
    return {t.name: t.direction for t in design.thrusters}


def test_thruster_angle_turns_the_named_directions_about_the_axis() -> None:
    base = _directions(load_preset())
    s = spec({"kind": "thruster_angle", "thrusters": FRONT, "axis": "z", "mirror": True, "values_deg": [45]})
    turned = _directions(variant_design(s, variants(s)[0]))
    # R_z(+45°)·(1, −1, 0)/√2 = (1, 0, 0) for the starboard thruster; the port one (y < 0) turns by −45°:
    # R_z(−45°)·(1, 1, 0)/√2 = (1, 0, 0). Both now push straight ahead.
    for name in FRONT:
        assert turned[name] == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    for name in set(base) - set(FRONT):
        assert turned[name] == base[name]
    # Without mirror both turn the same way: the port thruster (1, 1, 0)/√2 goes to (0, 1, 0).
    s = spec({"kind": "thruster_angle", "thrusters": FRONT, "axis": "z", "values_deg": [45]})
    turned = _directions(variant_design(s, variants(s)[0]))
    assert turned["h-front-starboard"] == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    assert turned["h-front-port"] == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)
    # About x, right-handed: +90° takes +z (a vertical thruster) to −y.
    s = spec({"kind": "thruster_angle", "thrusters": ["v-top-front"], "axis": "x", "values_deg": [90]})
    assert _directions(variant_design(s, variants(s)[0]))["v-top-front"] == pytest.approx(
        (0.0, -1.0, 0.0), abs=1e-12
    )
    # About y, right-handed: +90° takes +z to +x.
    s = spec({"kind": "thruster_angle", "thrusters": ["v-top-front"], "axis": "y", "values_deg": [90]})
    assert _directions(variant_design(s, variants(s)[0]))["v-top-front"] == pytest.approx(
        (1.0, 0.0, 0.0), abs=1e-12
    )


def test_mirrored_angles_keep_a_symmetric_layout_symmetric() -> None:
    s = spec(
        {
            "kind": "thruster_angle",
            "thrusters": ["h-aft-starboard", "h-aft-port"],
            "axis": "z",
            "mirror": True,
            "values_deg": [-20],
        }
    )
    d = _directions(variant_design(s, variants(s)[0]))
    a = math.radians(-20 + 45)
    assert d["h-aft-starboard"] == pytest.approx((math.cos(a), math.sin(a), 0.0), abs=1e-12)
    star, port = d["h-aft-starboard"], d["h-aft-port"]
    assert port == pytest.approx((star[0], -star[1], star[2]), abs=1e-12)


def test_thruster_count_keeps_the_first_n_thrusters() -> None:
    s = spec({"kind": "thruster_count", "values": [4, 6, 8]})
    names = load_preset().thruster_names
    designs = [variant_design(s, v) for v in variants(s)]
    assert [d.thruster_names for d in designs] == [names[:4], names[:6], names[:8]]
    rows = run_sweep(s).rows
    assert [r["thrusters"] for r in rows] == [4, 6, 8]
    # Four horizontal thrusters in the plane z = 0 push and turn in that plane only.
    assert rows[0]["rank"] == 3
    assert rows[0]["lost_dofs"] == "heave roll pitch"
    assert rows[0]["condition_number"] == math.inf
    assert rows[0]["capacity_heave_pos_n"] == pytest.approx(0.0, abs=1e-9)
    assert rows[2]["rank"] == 6 and rows[2]["lost_dofs"] == ""


# ----------------------------------------------------------------------------------------------------
# Rows.


def test_the_reference_length_is_the_bases_in_every_variant() -> None:
    # Only the hull length changes: the thrusters have not moved, so σ_min and the condition number must
    # not change either (they would, were L left to follow the hull).
    s = spec({"field": "hull.length_m", "values": [0.52, 0.6, 0.7]})
    rows = run_sweep(s).rows
    assert len({r["sigma_min"] for r in rows}) == 1
    assert len({r["condition_number"] for r in rows}) == 1
    assert analyze(variant_design(s, variants(s)[2])).reference_length_m == 0.26


def test_a_variant_row_is_the_analysis_of_the_same_hand_built_design() -> None:
    s = spec(
        {"field": "hull.length_m", "values": [0.6]},
        {"field": "mass.mass_kg", "values": [15.5]},
        {"field": "thrusters[4].position_m[0]", "values": [0.13]},
    )
    row = run_sweep(s).rows[0]
    base = load_preset()
    thrusters = list(base.thrusters)
    thrusters[4] = dataclasses.replace(thrusters[4], position_m=(0.13, 0.0, -0.095))
    # Every variant keeps the base's reference length (half the base hull's 0.52 m), so moment-scaled
    # figures compare like with like across hull sizes.
    hand = dataclasses.replace(
        base,
        name="paper-oval-hover (variant 0)",
        hull=dataclasses.replace(base.hull, length_m=0.6),
        mass=dataclasses.replace(base.mass, mass_kg=15.5),
        thrusters=tuple(thrusters),
        analysis=dataclasses.replace(base.analysis, reference_length_m=0.26),
    )
    assert variant_design(s, variants(s)[0]) == hand
    a = analyze(hand)
    assert row["error"] == ""
    assert (row["hull.length_m"], row["mass.mass_kg"], row["thrusters[4].position_m[0]"]) == (0.6, 15.5, 0.13)
    assert row["thrusters"] == 8
    assert row["rank"] == a.allocation.rank == 6
    assert row["lost_dofs"] == ""
    assert row["condition_number"] == a.allocation.condition_number
    assert row["sigma_min"] == a.allocation.singular_values[5]
    dofs = ("surge", "sway", "heave", "roll", "pitch", "yaw")
    for k, dof in enumerate(dofs):
        unit = "n" if k < 3 else "nm"
        assert row[f"capacity_{dof}_pos_{unit}"] == a.max_wrench[k, 1]
        assert row[f"capacity_{dof}_neg_{unit}"] == a.max_wrench[k, 0]
    assert row["worst_force_capacity_n"] == min(abs(a.max_wrench[k, j]) for k in range(3) for j in range(2))
    assert row["worst_moment_capacity_nm"] == min(
        abs(a.max_wrench[k, j]) for k in range(3, 6) for j in range(2)
    )
    hs = a.hydrostatics
    assert row["net_buoyancy_n"] == hs.net_buoyancy_n
    assert row["bg_m"] == hs.metacentric_height_m
    for k, dof in enumerate(dofs[:3]):
        assert row[f"thrust_drag_offset_{dof}_m"] == a.alignment[k].offset_distance_m
    assert row["worst_n_minus_one_ratio"] == min(loss.worst_capacity_ratio for loss in a.n_minus_one)
    assert row["mass_kg"] == 15.5
    assert row["displaced_volume_m3"] == a.displaced_volume_m3
    # Known answers: the oval's volume is π/6·L·W·H plus eight 0.188 L thruster bodies, and B − W = (ρV − m)g.
    volume = math.pi / 6 * 0.6 * 0.25 * 0.2 + 8 * 0.188e-3
    assert row["displaced_volume_m3"] == pytest.approx(volume, rel=1e-3)
    assert row["net_buoyancy_n"] == pytest.approx(
        (998.19 * row["displaced_volume_m3"] - 15.5) * 9.81, rel=1e-9
    )
    assert row["neutral"] is (abs(row["net_buoyancy_n"]) <= 0.01 * 15.5 * 9.81)


def test_an_invalid_variant_is_an_error_row_not_a_crash() -> None:
    # A 0.4 m wide hull swallows the horizontal thrusters at y = ±0.15 m; 3 kg is less than the battery,
    # electronics and eight thrusters the vehicle carries.
    s = spec(
        {"field": "hull.width_m", "values": [0.25, 0.4]}, {"field": "mass.mass_kg", "values": [15.0, 3.0]}
    )
    result = run_sweep(s)
    errors = [r["error"] for r in result.rows]
    assert errors[0] == ""
    assert errors[1].startswith("mass.mass_kg: ")
    assert errors[2].startswith("thrusters[0].position_m: ") and "inside the hull" in errors[2]
    assert errors[3] != ""
    assert [r["variant"] for r in result.error_rows] == [1, 2, 3]
    for r in result.error_rows:
        assert all(r[c] is None for c in METRIC_COLUMNS)
    assert result.valid_rows[0]["rank"] == 6
    assert "1 analysed, 3 invalid" in result.summary()


def test_progress_is_reported_up_to_the_total() -> None:
    s = spec({"field": "mass.mass_kg", "range": {"min": 14, "max": 16, "steps": 20}})
    calls: list[tuple[int, int]] = []
    result = run_sweep(s, progress=lambda done, total: calls.append((done, total)))
    assert len(result.rows) == 20
    assert calls[-1] == (20, 20)
    assert len(calls) >= 2
    assert [c[0] for c in calls] == sorted(c[0] for c in calls)


def _mixed_result() -> SweepResult:
    """A sweep with valid rows, a row that lost DoF (inf condition number, missing offset) and error rows."""
    return run_sweep(
        spec(
            {"field": "hull.width_m", "values": [0.25, 0.4]},
            {"kind": "thruster_count", "values": [4, 8]},
            {
                "kind": "thruster_angle",
                "thrusters": FRONT,
                "axis": "z",
                "mirror": True,
                "values_deg": [0, 30],
            },
        )
    )


def _parse(cell: str, like: Any) -> Any:
    if isinstance(like, str):
        return cell
    if cell == "":
        return None
    if isinstance(like, bool):
        return {"true": True, "false": False}[cell]
    if isinstance(like, int):
        return int(cell)
    if isinstance(like, float):
        return float(cell)
    return cell


def test_csv_reads_back_with_the_same_numbers() -> None:
    result = _mixed_result()
    reader = csv.reader(io.StringIO(result.to_csv()))
    header = next(reader)
    assert tuple(header) == result.columns
    assert "capacity_surge_pos_n" in header and "capacity_yaw_neg_nm" in header
    body = list(reader)
    assert len(body) == len(result.rows) == 8
    assert any(r["error"] for r in result.rows) and any(r["rank"] == 3 for r in result.valid_rows)
    for cells, row in zip(body, result.rows):
        assert len(cells) == len(header)
        for name, cell in zip(header, cells):
            value = row[name]
            assert _parse(cell, value) == value, (name, cell, value)


def test_html_is_offline_and_plots_every_variable() -> None:
    result = _mixed_result()
    page = render_html(result)
    assert page.startswith("<!doctype html>")
    assert page.count("<svg") >= 3 * len(result.variable_columns)
    for name in result.variable_columns:
        assert f"Against {name}" in page
    for forbidden in ("http://", "https://", "<script", "<link", "src=", "@import", "url("):
        assert forbidden not in page
    # The errors are listed, escaped.
    assert "Invalid variants (4)" in page
    assert "at (100.0, 150.0, 0.0) mm is inside the hull" in page  # in words, in millimetres
    # A one-variable sweep draws lines, a sweep of several draws points only.
    assert "<polyline" not in page
    one = run_sweep(spec({"field": "mass.mass_kg", "range": {"min": 14, "max": 16, "steps": 5}}))
    assert "<polyline" in render_html(one)


def test_serial_and_local_cluster_rows_are_identical() -> None:
    s = spec(
        {"field": "hull.length_m", "range": {"min": 0.45, "max": 0.7}},
        {"field": "hull.width_m", "values": [0.25, 0.4]},
        {"field": "mass.mass_kg", "range": {"min": 14, "max": 16}},
        {
            "kind": "thruster_angle",
            "thrusters": FRONT,
            "axis": "z",
            "mirror": True,
            "range_deg": {"min": -30, "max": 30},
        },
        {"kind": "thruster_count", "range": {"min": 5, "max": 8}},
        mode="random",
        samples=24,
        seed=3,
    )
    serial = run_sweep(s)
    calls: list[tuple[int, int]] = []
    with Evaluator("local", n_workers=2) as evaluator:
        assert evaluator.n_workers == 2
        cluster = run_sweep(s, evaluator=evaluator, progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (24, 24)
    assert serial.error_rows and serial.valid_rows
    assert cluster.rows == serial.rows
    assert cluster.to_csv() == serial.to_csv()


def test_rows_do_not_depend_on_the_batch_they_ran_in() -> None:
    s = spec(
        {"field": "mass.mass_kg", "values": [14.0, 15.0, 16.0]},
        {"field": "hull.length_m", "values": [0.5, 0.6]},
    )
    whole = run_sweep(s).rows
    context = SweepContext(pinned_base(s), s.variables)
    alone = [
        evaluate_variant(copy.deepcopy(context), Variant(v.index, v.values)) for v in reversed(variants(s))
    ]
    assert list(reversed(alone)) == list(whole)


def test_sweep_command_writes_the_csv_and_the_html(tmp_path, capsys) -> None:
    from studio.cli import main

    spec_file = ROOT / "sweeps" / "oval-length-mass.yaml"
    prefix = tmp_path / "out" / "oval"
    prefix.parent.mkdir()
    assert main(["sweep", str(spec_file), "-o", str(prefix), "--serial", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert f"wrote {prefix}.csv and {prefix}.html" in out
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out" / "oval.csv").read_text())))
    expected = run_sweep(load_sweep_spec(spec_file))
    assert len(rows) == len(expected.rows) == 25
    assert (tmp_path / "out" / "oval.csv").read_text() == expected.to_csv()
    assert "<svg" in (tmp_path / "out" / "oval.html").read_text()


def test_sweep_command_refuses_a_bad_spec_and_writes_nothing(tmp_path, capsys) -> None:
    from studio.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("base: paper-oval-hover\nvariables:\n  - field: hull.length_m\n    values: []\n")
    assert main(["sweep", str(bad), "-o", str(tmp_path / "x"), "--serial"]) == 1  # bad data
    assert "variables[0].values" in capsys.readouterr().err
    assert not list(tmp_path.glob("x.*"))


def test_sweep_command_into_a_directory_names_the_files_after_the_spec(tmp_path) -> None:
    from studio.cli import main

    spec_file = ROOT / "sweeps" / "oval-length-mass.yaml"
    assert main(["sweep", str(spec_file), "-o", str(tmp_path), "--serial", "--quiet"]) == 0
    assert (tmp_path / "oval-length-mass.csv").exists() and (tmp_path / "oval-length-mass.html").exists()


def test_a_variant_the_analysis_cannot_handle_is_an_error_row_not_the_end(monkeypatch) -> None:
    import studio.sweep.run as run

    real = run.analyze

    def failing(design):
        if abs(design.mass.mass_kg - 16.0) < 1e-9:
            raise FloatingPointError("overflow in a matrix product")
        return real(design)

    monkeypatch.setattr(run, "analyze", failing)
    spec = sweep_spec_from_dict(
        {"base": "paper-oval-hover", "variables": [{"field": "mass.mass_kg", "values": [15.09, 16.0, 17.0]}]}
    )
    result = run_sweep(spec)
    errors = [r["error"] for r in result.rows]
    assert errors[0] == "" and errors[2] == ""
    assert "could not be analysed" in errors[1] and "FloatingPointError" in errors[1]
    assert result.rows[1]["rank"] is None and result.rows[2]["rank"] == 6
