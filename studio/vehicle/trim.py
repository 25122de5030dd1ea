"""Static trim: the attitude the vehicle rests at, the moment that tips it there, and what would level it.

The free, submerged vehicle carries its weight W = m·g at the CG r_G and its buoyancy B = ρ·g·V at the CB
r_B. Held level, gravity acts along body z and the two make the moment (Fossen 2021, Eq. 4.15 at φ = θ = 0)

    τ = r_G × (0, 0, W) − r_B × (0, 0, B) = (d_y, −d_x, 0),   d = W·r_G − B·r_B,

a roll moment K = d_y (starboard down when > 0) and a pitch moment M = −d_x (nose up when > 0). It rests
where d points along gravity: θ = −asin(d_x/|d|), φ = atan2(d_y, d_z) (``studio.physics.hydrostatics``).
For a neutral vehicle (W = B) with its CG a horizontal distance Δx from under its CB, tan θ = −Δx/BG: a
battery of mass m_b moved δ aft shifts the CG by m_b·δ/m, so tan θ = m_b·δ/(m·BG).

A component of mass m_c displacing V_c outside the hull weighs w_c = (m_c − ρ·V_c)·g in water; moving it by
Δ changes d by w_c·Δ, so the move that levels the vehicle is Δx = −d_x/w_c, Δy = −d_y/w_c. The verdict and
the Analysis report both take their trim figures from ``static_trim`` (one truth).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from studio.vehicle.analysis import Analysis
from studio.vehicle.components import PLACEMENT_TOLERANCE_M, outside_depth_m, sample_points_m
from studio.vehicle.design import Battery, Design, PointMass

__all__ = [
    "LEVEL_TOLERANCE_RAD",
    "TRIM_ERROR_RAD",
    "TRIM_WARNING_RAD",
    "Leveller",
    "StaticTrim",
    "component_weight_in_water_n",
    "moment_vector",
    "movable_components",
    "static_trim",
]

#: Within this the vehicle counts as level (the balance solver's aim).
LEVEL_TOLERANCE_RAD = math.radians(0.1)
#: Beyond this the trim line warns: a hovering vehicle's camera and thrusters are off their axes.
TRIM_WARNING_RAD = math.radians(1.0)
#: Beyond this the trim line is red (the issue's "red beyond 5°").
TRIM_ERROR_RAD = math.radians(5.0)


@dataclass(frozen=True)
class Leveller:
    """What would level the vehicle: a move of one component (or of the given CG), in words and numbers."""

    kind: Literal["move-component", "move-cg", "none"]
    name: str | None
    """The component (or battery) to move; None for the given CG or when nothing can."""
    shift_m: tuple[float, float, float] | None
    text: str


@dataclass(frozen=True)
class StaticTrim:
    """The static attitude and its cause. Angles in rad, moments in N·m, lengths in m."""

    roll_rad: float | None
    pitch_rad: float | None
    """None (both) when W·r_G = B·r_B: no restoring moment at all."""
    bg_m: float
    """Metacentric height BG = z_G − z_B (> 0: CG below CB, restoring)."""
    roll_moment_nm: float
    """K at level attitude, d_y (> 0 rolls starboard down)."""
    pitch_moment_nm: float
    """M at level attitude, −d_x (> 0 pitches nose up)."""
    level: bool
    """Roll and pitch both within LEVEL_TOLERANCE_RAD (and BG > 0)."""
    leveller: Leveller

    @property
    def worst_rad(self) -> float:
        """The larger of |roll| and |pitch| (π when there is no restoring moment)."""
        if self.roll_rad is None or self.pitch_rad is None:
            return math.pi
        return max(abs(self.roll_rad), abs(self.pitch_rad))


def component_weight_in_water_n(c: PointMass | Battery, rho_kg_m3: float, gravity_m_s2: float) -> float:
    """Return (m − ρ·V_displaced)·g of ``c`` (N): what moving it shifts in d = W·r_G − B·r_B per metre."""
    if isinstance(c, Battery):
        volume = c.volume_m3 if c.mount == "external" else 0.0
    else:
        volume = c.displaced_volume_m3
    return (c.mass_kg - rho_kg_m3 * volume) * gravity_m_s2


def movable_components(design: Design) -> tuple[PointMass | Battery, ...]:
    """Return the components and the battery, heaviest in water first (the ones a move levels best)."""
    battery = design.electrical.battery
    items: list[PointMass | Battery] = [*design.mass.components, *(() if battery is None else (battery,))]
    w = design.water
    return tuple(
        sorted(items, key=lambda c: -abs(component_weight_in_water_n(c, w.density_kg_m3, w.gravity_m_s2)))
    )


def moment_vector(a: Analysis) -> np.ndarray:
    """Return d = W·r_G − B·r_B (N·m), the vector whose direction the vehicle's 'down' settles along."""
    hs = a.hydrostatics
    return hs.weight_n * np.asarray(a.mass.centre_of_gravity_m, dtype=float) - hs.buoyancy_n * np.asarray(
        a.centre_of_buoyancy_m, dtype=float
    )


def _shift_words(shift_m: np.ndarray) -> str:
    words = []
    for k, (plus, minus) in enumerate((("forward", "aft"), ("to starboard", "to port"), ("down", "up"))):
        v = float(shift_m[k]) * 1e3
        if round(abs(v), 1) >= 0.1:
            words.append(f"{abs(v):.1f} mm {plus if v > 0 else minus}")
    return " and ".join(words) or "0 mm"


def _fits(a: Analysis, c: PointMass | Battery, position: np.ndarray) -> bool:
    """Whether ``c`` moved to ``position`` stays inside the hull (internal) or outside it (external)."""
    moved = dataclasses.replace(c, position_m=tuple(float(v) for v in position))
    mesh = a.hull.mesh
    if c.mount == "internal":
        return (
            float(outside_depth_m(a.design.hull, mesh, sample_points_m(moved)).max()) <= PLACEMENT_TOLERANCE_M
        )
    return float(outside_depth_m(a.design.hull, mesh, position)[0]) >= -PLACEMENT_TOLERANCE_M


def leveller(a: Analysis, d: np.ndarray | None = None) -> Leveller:
    """Return the move that zeroes the level-attitude roll and pitch moments: of the heaviest (in water)
    component or battery that stays inside the hull after it, or of the CG when the design gives it."""
    design = a.design
    d = moment_vector(a) if d is None else d
    shift_cg = np.array([-d[0], -d[1], 0.0]) / a.hydrostatics.weight_n
    if design.mass.centre_of_gravity_m is not None:
        return Leveller(
            "move-cg",
            None,
            (float(shift_cg[0]), float(shift_cg[1]), 0.0),
            f"move the given CG (mass.centre_of_gravity_m) {_shift_words(shift_cg)}",
        )
    w = design.water
    tried = []
    for c in movable_components(design):
        weight = component_weight_in_water_n(c, w.density_kg_m3, w.gravity_m_s2)
        if abs(weight) < 1e-9:
            continue
        shift = np.array([-d[0], -d[1], 0.0]) / weight
        target = np.asarray(c.position_m, dtype=float) + shift
        if _fits(a, c, target):
            return Leveller(
                "move-component",
                c.name,
                (float(shift[0]), float(shift[1]), 0.0),
                f"move {c.name} {_shift_words(shift)}",
            )
        tried.append(f"{c.name} would need {_shift_words(shift)}")
    added = _added_mass_text(a, d)
    if not tried:
        return Leveller(
            "none",
            None,
            None,
            f"move the CG {_shift_words(shift_cg)} — the design has no component to move; {added}",
        )
    return Leveller(
        "none",
        None,
        None,
        "no single component can move far enough inside the hull (" + "; ".join(tried[:2]) + f"); {added}",
    )


def _added_mass_text(a: Analysis, d: np.ndarray) -> str:
    """Say what mass, added on the centre line at 80 % of the hull's half-length (or to the side at 80 % of
    its half-width) where the moment needs it, would level the pitch (or roll): m = |d_x|/(g·|x|)."""
    lo, hi = a.hull.mesh.bounds
    g = a.design.water.gravity_m_s2
    centre = (lo + hi) / 2.0
    k, words = (0, ("forward", "aft")) if abs(d[0]) >= abs(d[1]) else (1, ("to starboard", "to port"))
    # m·g·r_k = −d_k: a mass on the side opposite to d_k.
    side = 1.0 if d[k] < 0.0 else -1.0
    reach = 0.8 * (hi[k] - lo[k]) / 2.0
    position = float(centre[k] + side * reach)
    if abs(position) < 1e-6 or position * side <= 0.0:
        return "or add ballast or foam (make neutral and level)"
    mass = abs(float(d[k])) / (g * abs(position))
    axis = "x" if k == 0 else "y"
    return (
        f"or add {mass * 1e3:.0f} g at {axis} = {position * 1e3:.0f} mm ({words[0] if side > 0 else words[1]}), "
        "then trim the buoyancy (make neutral and level)"
    )


def static_trim(a: Analysis) -> StaticTrim:
    """Return the static trim of ``a``: roll, pitch, BG, the level-attitude moments and what would level
    it (module docstring)."""
    hs = a.hydrostatics
    d = moment_vector(a)
    roll, pitch = hs.trim_roll_rad, hs.trim_pitch_rad
    level = (
        roll is not None
        and pitch is not None
        and hs.metacentric_height_m > 0.0
        and abs(roll) <= LEVEL_TOLERANCE_RAD
        and abs(pitch) <= LEVEL_TOLERANCE_RAD
    )
    lev = Leveller("none", None, None, "it is level") if level else leveller(a, d)
    return StaticTrim(
        roll_rad=roll,
        pitch_rad=pitch,
        bg_m=hs.metacentric_height_m,
        roll_moment_nm=float(d[1]),
        pitch_moment_nm=float(-d[0]),
        level=level,
        leveller=lev,
    )
