"""Buoyancy, static trim, restoring periods, pressure and Reynolds number.

Sources: Fossen 2021, §4.1 (restoring forces of a submerged vehicle, natural periods); the paper's
Eq. 8–10 (neutral buoyancy V = m/ρ); ITTC (2011) 7.5-02-01-03 for fresh/sea water properties.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Hydrostatics",
    "absolute_pressure_pa",
    "hydrostatics",
    "volumetric_reynolds",
]


@dataclass(frozen=True)
class Hydrostatics:
    """Static balance of a submerged vehicle. Forces in N, lengths in m, angles in rad, periods in s."""

    weight_n: float
    buoyancy_n: float
    net_buoyancy_n: float
    """B − W: positive floats up, negative sinks."""
    neutral_volume_m3: float
    """V = m/ρ, the displaced volume that makes the vehicle neutral (the paper's Eq. 10)."""
    volume_change_for_neutral_m3: float
    """Displaced volume to add (foam, > 0) or remove (< 0) for neutral buoyancy."""
    ballast_for_neutral_kg: float
    """Mass to add (> 0, ballast) or remove (< 0) at constant volume for neutral buoyancy."""
    bg_m: np.ndarray
    """r_G − r_B, (3,). Its z part is the metacentric height BG of a submerged body (> 0: CG below CB)."""
    metacentric_height_m: float
    trim_roll_rad: float | None
    """Static roll and pitch the free vehicle settles at; None when W·r_G = B·r_B (no restoring)."""
    trim_pitch_rad: float | None
    roll_period_s: float | None
    """Small-angle natural periods T = 2π√((I + A)/(W·BG)); None when BG ≤ 0 (no restoring)."""
    pitch_period_s: float | None
    statically_stable: bool
    """True when the CG is below the CB (BG > 0), so roll and pitch are restored."""


def hydrostatics(
    *,
    mass_kg: float,
    displaced_volume_m3: float,
    cg_m: np.ndarray,
    cb_m: np.ndarray,
    rho_kg_m3: float,
    gravity_m_s2: float,
    roll_inertia_kg_m2: float,
    pitch_inertia_kg_m2: float,
) -> Hydrostatics:
    """Return the static balance of a fully submerged vehicle.

    Weight W = m·g at r_G, buoyancy B = ρ·g·V at r_B. The free vehicle trims until the moment
    (W·r_G − B·r_B) × g_b vanishes, i.e. until W·r_G − B·r_B points along gravity; with gravity in
    the body frame g_b = [−sin θ, cos θ sin φ, cos θ cos φ] (Fossen 2021, Eq. 4.6) that gives
    θ = −asin(d_x/|d|), φ = atan2(d_y, d_z). Periods use the rotational inertia about the body
    origin plus added inertia, as in Fossen 2021, §4.1.1.
    """
    weight = mass_kg * gravity_m_s2
    buoyancy = rho_kg_m3 * gravity_m_s2 * displaced_volume_m3
    neutral_volume = mass_kg / rho_kg_m3
    cg = np.asarray(cg_m, dtype=float)
    cb = np.asarray(cb_m, dtype=float)
    bg = cg - cb
    bg_z = float(bg[2])
    d = weight * cg - buoyancy * cb
    norm = math.sqrt(float(d.dot(d)))  # np.linalg.norm's own arithmetic for a vector, without its checks
    if norm > 1e-12 * max(weight, buoyancy, 1.0):
        trim_pitch = -math.asin(max(-1.0, min(1.0, d[0] / norm)))
        trim_roll = math.atan2(d[1], d[2])
    else:
        trim_pitch = trim_roll = None
    stable = bg_z > 0.0
    if stable:
        restoring = weight * bg_z
        roll_period = 2.0 * math.pi * math.sqrt(roll_inertia_kg_m2 / restoring)
        pitch_period = 2.0 * math.pi * math.sqrt(pitch_inertia_kg_m2 / restoring)
    else:
        roll_period = pitch_period = None
    return Hydrostatics(
        weight_n=weight,
        buoyancy_n=buoyancy,
        net_buoyancy_n=buoyancy - weight,
        neutral_volume_m3=neutral_volume,
        volume_change_for_neutral_m3=neutral_volume - displaced_volume_m3,
        ballast_for_neutral_kg=rho_kg_m3 * displaced_volume_m3 - mass_kg,
        bg_m=bg,
        metacentric_height_m=bg_z,
        trim_roll_rad=trim_roll,
        trim_pitch_rad=trim_pitch,
        roll_period_s=roll_period,
        pitch_period_s=pitch_period,
        statically_stable=stable,
    )


def absolute_pressure_pa(
    depth_m: float, *, rho_kg_m3: float, gravity_m_s2: float, surface_pressure_pa: float
) -> float:
    """Return the absolute hydrostatic pressure p = p₀ + ρ·g·h at depth h.

    The paper's 591 kPa at 50 m is 101 325 Pa + 998.19·9.81·50 Pa.
    """
    return surface_pressure_pa + rho_kg_m3 * gravity_m_s2 * depth_m


def volumetric_reynolds(speed_m_s: float, volume_m3: float, kinematic_viscosity_m2_s: float) -> float:
    """Return Re_V = U·V^(1/3)/ν, the paper's volumetric Reynolds number."""
    return speed_m_s * volume_m3 ** (1.0 / 3.0) / kinematic_viscosity_m2_s
