"""Drag coefficients of the default damping: Hoerner's cylinder tables and bodies of revolution, and the
source the analysis states for each."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np
import pytest

from studio.io.presets import load_preset
from studio.physics import damping
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Design, Hull

# Hoerner, Fluid-Dynamic Drag (1965), as tabulated in White, Fluid Mechanics, Tables 7.2 and 7.3, and the
# Aeronautical Engineer's Data Book, Fig. 5.13(b) — written out here again, not read from the module.
AXIAL_FLAT = [(0.5, 1.15), (1.0, 0.90), (2.0, 0.85), (4.0, 0.87), (8.0, 0.99)]
CROSS_FLOW = [(1.0, 0.63), (2.0, 0.68), (5.0, 0.74), (10.0, 0.82), (20.0, 0.90), (40.0, 0.98)]


def _with_hull(hull: Hull) -> Design:
    """The paper's cylinder vehicle with another hull (thrusters and mass as they are)."""
    return dataclasses.replace(load_preset("paper-cylinder-hover"), hull=hull)


@pytest.mark.parametrize(("l_over_d", "cd"), AXIAL_FLAT)
def test_flat_faced_cylinder_end_on_follows_hoerners_table(l_over_d: float, cd: float) -> None:
    assert damping.cylinder_axial_drag_coefficient(l_over_d) == pytest.approx(cd, abs=1e-12)


@pytest.mark.parametrize(("l_over_d", "cd"), CROSS_FLOW)
def test_finite_cylinder_across_the_flow_follows_hoerners_table(l_over_d: float, cd: float) -> None:
    assert damping.cylinder_cross_flow_drag_coefficient(l_over_d) == pytest.approx(cd, abs=1e-12)


def test_the_cylinder_tables_have_the_right_limits() -> None:
    assert damping.cylinder_axial_drag_coefficient(0.0) == pytest.approx(1.17)  # the disc
    assert damping.cylinder_cross_flow_drag_coefficient(1e9) == pytest.approx(1.20, abs=1e-6)  # 2-D cylinder
    # Beyond L/D 8 friction keeps adding: monotone, and the table's own 4 → 8 slope.
    assert damping.cylinder_axial_drag_coefficient(12.0) == pytest.approx(0.99 + 4 * 0.03)
    values = [damping.cylinder_cross_flow_drag_coefficient(x) for x in (0.5, 1, 3, 7, 15, 30, 60, 200)]
    assert values == sorted(values)
    with pytest.raises(ValueError, match="must be positive"):
        damping.cylinder_cross_flow_drag_coefficient(0.0)


def test_bodies_of_revolution_follow_hoerners_formula_sphere_and_disc() -> None:
    re = 5e5
    cf = 0.075 / (math.log10(re) - 2.0) ** 2  # ITTC 1957
    for ld in (2.0, 4.0, 8.0):
        expected = cf * (3.0 * ld + 4.5 * (1.0 / ld) ** 0.5 + 21.0 * (1.0 / ld) ** 2)
        assert damping.body_drag_coefficient(ld, re) == pytest.approx(expected, rel=1e-12)
    assert damping.body_drag_coefficient(1.0, re) == pytest.approx(0.47)
    assert damping.body_drag_coefficient(0.0, re) == pytest.approx(1.17)


@pytest.mark.parametrize(("ends", "length"), [("flat", 0.6), ("rounded", 0.6)])
def test_cylinder_hulls_use_the_tables_and_say_so(ends: Literal["rounded", "flat"], length: float) -> None:
    d = 0.2
    a = analyze(_with_hull(Hull(shape="cylinder", length_m=length, diameter_m=d, ends=ends)))
    cd = a.hull.drag_coefficients
    cross = damping.cylinder_cross_flow_drag_coefficient(length / d)
    assert cd[1] == pytest.approx(cross) and cd[2] == pytest.approx(cross)
    if ends == "flat":
        assert cd[0] == pytest.approx(np.interp(3.0, [2.0, 4.0], [0.85, 0.87]))
        assert "White Table 7.3" in a.hull.drag_sources[0]
    else:
        assert cd[0] < 0.47  # a rounded nose does not separate like a flat face
        assert "body of revolution" in a.hull.drag_sources[0]
    assert all("Table 7.2" in s for s in a.hull.drag_sources[1:])
    data = a.to_dict()["drag_coefficients"]
    assert data["surge"]["value"] == pytest.approx(cd[0]) and "Hoerner" in data["surge"]["source"]
    # The quadratic damping is −½ρ·C_D·A with exactly these coefficients (Fossen 2021, Eq. 6.78).
    rho = a.design.water.density_kg_m3
    np.testing.assert_allclose(a.quadratic_damping[:3], -0.5 * rho * cd * a.hull.projected_areas_m2)


def test_mesh_and_ellipsoid_hulls_state_their_drag_source() -> None:
    a = analyze(load_preset())
    assert all("body of revolution" in s for s in a.hull.drag_sources)
