"""The shipped boundary-element cylinder table: its known limits, a published table, and the presets.

None of these needs Capytaine: the table and the preset references are data in the repository, written by
tools/make_cylinder_added_mass.py and tools/make_bem_references.py (tests/test_bem.py checks both against
fresh solves when the bem extra is installed).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from studio.cli import main
from studio.io.presets import load_preset
from studio.physics.added_mass import (
    cylinder_added_mass,
    cylinder_added_mass_strip,
    cylinder_table,
    cylinder_table_range,
)
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Design, Hull

ROOT = Path(__file__).resolve().parent.parent
REFERENCES = json.loads((ROOT / "tests" / "data" / "bem_cylinder_presets.json").read_text())
RHO = 998.19


def _with_hull(hull: Hull) -> Design:
    """The paper's cylinder vehicle with another hull (thrusters and mass as they are)."""
    return dataclasses.replace(load_preset("paper-cylinder-hover"), hull=hull)


def _volume(length: float, diameter: float, rounded: bool) -> float:
    r = diameter / 2.0
    return (
        math.pi * r * r * (length - diameter) + 4.0 / 3.0 * math.pi * r**3
        if rounded
        else math.pi * r * r * length
    )


def test_the_table_is_package_data_with_its_convergence_record() -> None:
    data = cylinder_table()
    assert data["generated_by"] == "tools/make_cylinder_added_mass.py"
    assert data["solver"].startswith("capytaine 3.")
    for ends in ("flat", "rounded"):
        rows = data["table"][ends]
        assert len(rows) >= 10
        ratios = [row["length_over_diameter"] for row in rows]
        assert ratios == sorted(ratios)
        for row in rows:
            assert all(
                row[f"{name}_error"] <= data["checks"]["max_error_estimate"] for name in ("surge", "sway")
            )
            assert len(row["panels"]) == 3 and row["panels"] == sorted(row["panels"])
    # The generator's own known-answer checks, kept in the file.
    assert max(abs(v) for v in data["checks"]["sphere_relative_error"].values()) < 1e-3
    assert max(abs(v) for v in data["checks"]["prolate_spheroid_3to1_vs_lamb_relative_error"].values()) < 1e-3


def test_a_capsule_as_long_as_it_is_wide_is_a_sphere() -> None:
    d = 0.3
    a = cylinder_added_mass(d, d, rounded_ends=True, rho_kg_m3=RHO)
    half = 0.5 * RHO * 4.0 / 3.0 * math.pi * (d / 2) ** 3
    np.testing.assert_allclose(np.diag(a)[:3], half, rtol=1e-3)
    np.testing.assert_allclose(np.diag(a)[3:], 0.0, atol=1e-9 * half * d * d)


@pytest.mark.parametrize(("l_over_d", "published"), [(1.2, 0.62), (2.5, 0.78), (5.0, 0.90), (9.0, 0.96)])
def test_flat_cylinder_cross_flow_matches_dnv_rp_c205(l_over_d: float, published: float) -> None:
    """DNV-RP-C205 (App. D, Table D-2): C_A on the own volume of a finite cylinder moving across its axis."""
    d = 0.2
    a = cylinder_added_mass(l_over_d * d, d, rounded_ends=False, rho_kg_m3=RHO)
    c_a = a[1, 1] / (RHO * _volume(l_over_d * d, d, False))
    # The published values are two-figure readings of older curves; the converged solve agrees within
    # 1 % up to L/D 2.5 and is 2.5 % and 3.2 % below them at L/D 5 and 9 (a sphere and a 3:1 spheroid, where
    # the answer is exact, check the solver to 0.1 %: see the table's "checks").
    assert c_a == pytest.approx(published, rel=0.04)


def test_long_cylinders_tend_to_strip_theory_across_the_flow() -> None:
    """As L/D grows the end effects fade and the sway added mass approaches ρπR²L (Newman 1977, §4.13)."""
    d = 0.2
    _, hi = cylinder_table_range(rounded_ends=False)
    ratios = np.linspace(4.0, hi, 5)
    c = [
        cylinder_added_mass(x * d, d, rounded_ends=False, rho_kg_m3=RHO)[1, 1]
        / (RHO * _volume(x * d, d, False))
        for x in ratios
    ]
    assert np.all(np.diff(c) > 0.0) and 0.94 < c[-1] < 1.0


def test_outside_the_range_the_table_refuses_and_the_estimate_serves() -> None:
    _, hi = cylinder_table_range(rounded_ends=False)
    with pytest.raises(ValueError, match="outside"):
        cylinder_added_mass(2.0 * hi * 0.1, 0.1, rounded_ends=False, rho_kg_m3=RHO)
    design = _with_hull(Hull(shape="cylinder", length_m=2.0 * hi * 0.1, diameter_m=0.1, ends="flat"))
    analysis = analyze(design)
    assert {s.kind for s in analysis.added_mass_source} == {"estimate"}
    assert "added-mass-estimate" in {w.code for w in analysis.warnings}
    np.testing.assert_allclose(
        analysis.hull.added_mass_centre,
        cylinder_added_mass_strip(
            2.0 * hi * 0.1, 0.1, rounded_ends=False, rho_kg_m3=analysis.design.water.density_kg_m3
        ),
    )


def test_the_strip_estimate_was_far_off_where_the_table_now_serves() -> None:
    """Why the table replaced strip theory: on the shipped capsule (0.5 × 0.2 m) and flat cylinder
    (0.4333 × 0.2 m) it is −15 % and −33 % in surge, +13 % and +33 % in sway, +66 % and +114 % in pitch."""
    for length, rounded, surge, sway, pitch in (
        (0.5, True, -0.15, 0.13, 0.66),
        (0.4333, False, -0.33, 0.33, 1.14),
    ):
        table = np.diag(cylinder_added_mass(length, 0.2, rounded_ends=rounded, rho_kg_m3=RHO))
        strip = np.diag(cylinder_added_mass_strip(length, 0.2, rounded_ends=rounded, rho_kg_m3=RHO))
        error = strip / np.where(table > 0, table, 1.0) - 1.0
        np.testing.assert_allclose(error[[0, 1, 4]], [surge, sway, pitch], atol=0.01)


CYLINDER_PRESETS = sorted(REFERENCES["presets"])


def test_every_cylinder_preset_has_a_reference() -> None:
    from studio.io.presets import PRESETS_DIR, load_preset

    cylinders = {p.stem for p in PRESETS_DIR.glob("*.yaml") if load_preset(p.stem).hull.shape == "cylinder"}
    assert cylinders == set(CYLINDER_PRESETS)


@pytest.mark.parametrize("name", CYLINDER_PRESETS)
def test_cylinder_preset_added_mass_is_within_3_percent_of_a_converged_solve(name: str, capsys) -> None:
    """``auv-studio analyze presets/NAME.yaml --json``, ``added_mass``, against a converged BEM solve."""
    assert main(["analyze", str(ROOT / "presets" / f"{name}.yaml"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    ref = REFERENCES["presets"][name]
    assert max(ref["error_estimate"].values()) < 5e-3  # the reference is converged
    got = np.diag(np.array(data["added_mass"]))
    want = np.array(ref["diagonal"])
    # Every preset hull is centred on the body origin, so the diagonal there is the hull's own.
    assert data["centre_of_buoyancy_m"] is not None
    for k, source in enumerate(data["added_mass_source"].values()):
        assert source["kind"] == "table"
        if want[k] > 1e-6 * want.max():
            assert got[k] == pytest.approx(want[k], rel=0.03), k
        else:
            assert abs(got[k]) < 1e-6 * want.max()
