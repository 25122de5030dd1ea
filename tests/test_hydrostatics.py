"""Hydrostatics and the paper's figures: V per kg, 591 kPa at 50 m, Re_V of the paper-sized hull."""

from __future__ import annotations

import math

import numpy as np
import pytest

from studio.physics.hydrostatics import absolute_pressure_pa, hydrostatics, volumetric_reynolds
from studio.vehicle.design import FRESH_WATER

RHO, NU = FRESH_WATER
PAPER_VOLUME_M3 = math.pi / 6 * 0.52 * 0.25 * 0.20


def test_neutral_volume_per_kilogram_is_the_papers_1_002e_minus_3() -> None:
    hs = hydrostatics(
        mass_kg=1.0,
        displaced_volume_m3=1e-3,
        cg_m=np.zeros(3),
        cb_m=np.zeros(3),
        rho_kg_m3=RHO,
        gravity_m_s2=9.81,
        roll_inertia_kg_m2=1.0,
        pitch_inertia_kg_m2=1.0,
    )
    assert hs.neutral_volume_m3 == pytest.approx(1.002e-3, abs=5e-7)
    assert RHO == 998.19


def test_pressure_at_50_m_is_591_kpa() -> None:
    p = absolute_pressure_pa(50.0, rho_kg_m3=RHO, gravity_m_s2=9.81, surface_pressure_pa=101325.0)
    assert round(p / 1e3) == 591
    assert p == pytest.approx(101325.0 + RHO * 9.81 * 50.0)


@pytest.mark.parametrize(("speed", "expected"), [(0.4, 9.53e4), (1.2, 2.86e5)])
def test_volumetric_reynolds_of_the_paper_hull(speed: float, expected: float) -> None:
    assert volumetric_reynolds(speed, PAPER_VOLUME_M3, NU) == pytest.approx(expected, rel=2e-3)


def test_neutral_vehicle_with_cg_below_cb_trims_level_and_oscillates() -> None:
    m = 10.0
    hs = hydrostatics(
        mass_kg=m,
        displaced_volume_m3=m / RHO,
        cg_m=np.array([0, 0, 0.01]),
        cb_m=np.zeros(3),
        rho_kg_m3=RHO,
        gravity_m_s2=9.81,
        roll_inertia_kg_m2=0.1,
        pitch_inertia_kg_m2=0.4,
    )
    assert hs.net_buoyancy_n == pytest.approx(0.0, abs=1e-9)
    assert hs.trim_roll_rad == pytest.approx(0.0) and hs.trim_pitch_rad == pytest.approx(0.0)
    assert hs.roll_period_s == pytest.approx(2 * math.pi * math.sqrt(0.1 / (m * 9.81 * 0.01)))
    assert hs.pitch_period_s == pytest.approx(2 * math.pi * math.sqrt(0.4 / (m * 9.81 * 0.01)))
    assert hs.statically_stable


def test_cg_forward_of_cb_trims_nose_down_and_starboard_heel_is_positive_roll() -> None:
    m = 10.0
    hs = hydrostatics(
        mass_kg=m,
        displaced_volume_m3=m / RHO,
        cg_m=np.array([0.01, 0.01, 0.01]),
        cb_m=np.zeros(3),
        rho_kg_m3=RHO,
        gravity_m_s2=9.81,
        roll_inertia_kg_m2=0.1,
        pitch_inertia_kg_m2=0.4,
    )
    assert hs.trim_pitch_rad == pytest.approx(-math.asin(1 / math.sqrt(3)))
    assert hs.trim_roll_rad == pytest.approx(math.pi / 4)


def test_heavy_vehicle_reports_the_foam_needed() -> None:
    hs = hydrostatics(
        mass_kg=14.0,
        displaced_volume_m3=0.0136,
        cg_m=np.array([0.0, 0.0, 0.01]),
        cb_m=np.zeros(3),
        rho_kg_m3=RHO,
        gravity_m_s2=9.81,
        roll_inertia_kg_m2=0.1,
        pitch_inertia_kg_m2=0.4,
    )
    assert hs.net_buoyancy_n < 0
    assert hs.volume_change_for_neutral_m3 == pytest.approx(14.0 / RHO - 0.0136)
    assert hs.ballast_for_neutral_kg == pytest.approx(RHO * 0.0136 - 14.0)


def test_cg_above_cb_has_no_restoring_period() -> None:
    hs = hydrostatics(
        mass_kg=10.0,
        displaced_volume_m3=10.0 / RHO,
        cg_m=np.array([0, 0, -0.01]),
        cb_m=np.zeros(3),
        rho_kg_m3=RHO,
        gravity_m_s2=9.81,
        roll_inertia_kg_m2=0.1,
        pitch_inertia_kg_m2=0.4,
    )
    assert not hs.statically_stable
    assert hs.roll_period_s is None and hs.pitch_period_s is None
