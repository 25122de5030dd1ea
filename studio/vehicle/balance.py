"""Make neutral and level: one edit that zeroes the net buoyancy and the static trim, keeping BG.

With weight W at r_G and buoyancy B at r_B, the vehicle is neutral when B = W and rests level when
d = W·r_G − B·r_B points straight down, d_x = d_y = 0 (``studio.vehicle.trim``). One edit does both:

- **sinks** (B < W, short of Δm = (W − B)/g): add external foam of density ρ_f and volume
  V_f = Δm/(ρ − ρ_f) (net lift Δm·g) at x_f = d_x/(Δm·g), y_f = d_y/(Δm·g) — then d' = d − Δm·g·r_f has no
  horizontal part — resting on the hull's top there, as high as it goes (which raises the CB most);
- **floats** (B > W, Δm = (B − W)/g over): add internal ballast Δm (a lead cube) at x_b = −d_x/(Δm·g),
  y_b = −d_y/(Δm·g), as low in the hull as it fits (which lowers the CG most);
- **neutral but tilted or BG short**: move one component (the one named, else the heaviest in water that
  fits) by Δx = −d_x/w_c, Δy = −d_y/w_c, w_c = (m_c − ρ·V_c)·g its weight in water, and down by
  Δz = (margin − BG)/(m_c/m − V_c/V) when BG is below the margin (BG = z_G − z_B moves by
  Δz·(m_c/m − V_c/V)).

The horizontal position fixes the trim and the vertical one only BG, so the two are chosen apart. A
placement the hull cannot hold (foam beyond its ends, ballast outside it, BG below the margin even so) is
refused with the numbers that say why. The proposal is re-analysed from scratch before it is returned.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from studio.vehicle.analysis import NEUTRAL_TOLERANCE, Analysis, analyze
from studio.vehicle.components import (
    PLACEMENT_TOLERANCE_M,
    outside_depth_m,
    overlap,
    own_inertia_kg_m2,
    sample_points_m,
)
from studio.vehicle.design import Battery, Design, PointMass, Vec3
from studio.vehicle.trim import (
    LEVEL_TOLERANCE_RAD,
    component_weight_in_water_n,
    moment_vector,
    movable_components,
)

__all__ = [
    "BALLAST_DENSITY_KG_M3",
    "DEFAULT_BG_MARGIN_M",
    "FOAM_DENSITY_KG_M3",
    "BalanceProposal",
    "make_neutral_and_level",
]

#: The least BG the proposal keeps (m): about what the paper's oval keeps (9.5 mm) halved.
DEFAULT_BG_MARGIN_M = 0.005
#: Syntactic buoyancy foam of a shallow rating (~0.35 g/cm³); the proposal's foam weighs this per m³.
FOAM_DENSITY_KG_M3 = 350.0
#: Lead (11.34 g/cm³), the usual trim ballast.
BALLAST_DENSITY_KG_M3 = 11340.0
#: Gap left between an added block and the hull surface (m).
CLEARANCE_M = 0.001

Action = Literal["add-foam", "add-ballast", "move-component", "move-cg", "none", "impossible"]


@dataclass(frozen=True)
class BalanceProposal:
    """One proposed edit: what it does in words with its numbers, and the edited design (None when no
    placement can do it; ``text`` then says why)."""

    action: Action
    text: str
    design: Design | None
    component: str | None = None
    """The component added or moved."""
    net_buoyancy_n: float | None = None
    """The edited design's B − W, re-analysed (N)."""
    roll_rad: float | None = None
    pitch_rad: float | None = None
    bg_m: float | None = None

    @property
    def possible(self) -> bool:
        """Whether there is an edit to apply (``none`` and ``impossible`` have none)."""
        return self.design is not None and self.action not in ("none", "impossible")


def _free_name(design: Design, base: str) -> str:
    battery = design.electrical.battery
    taken = {c.name for c in design.mass.components} | ({battery.name} if battery is not None else set())
    if base not in taken:
        return base
    k = 2
    while f"{base}-{k}" in taken:
        k += 1
    return f"{base}-{k}"


def _mm(v: float) -> str:
    text = f"{v * 1e3:.1f}"
    return "0.0" if text == "-0.0" else text


def _at(p: np.ndarray) -> str:
    return "(" + ", ".join(_mm(float(v)) for v in p) + ") mm"


def _with_component(design: Design, comp: PointMass) -> Design:
    """Return ``design`` carrying ``comp`` too: its mass added to the total, and to a given CG and inertia
    by the parallel-axis theorem (Fossen 2021, Eq. 3.37), so the hull's own share stays as it was."""
    spec = design.mass
    m0, m_c = spec.mass_kg, comp.mass_kg
    total = m0 + m_c
    cg = spec.centre_of_gravity_m
    inertia = spec.inertia_kg_m2
    r_c = np.asarray(comp.position_m, dtype=float)
    new_cg: Vec3 | None = None
    if cg is not None:
        g0 = np.asarray(cg, dtype=float)
        g1 = (m0 * g0 + m_c * r_c) / total
        new_cg = (float(g1[0]), float(g1[1]), float(g1[2]))
    new_inertia = None
    if inertia is not None:
        g0 = np.asarray(cg, dtype=float) if cg is not None else analyze(design).mass.centre_of_gravity_m
        g1 = (m0 * g0 + m_c * r_c) / total

        def shift(mass: float, r: np.ndarray) -> np.ndarray:
            return mass * (float(r @ r) * np.eye(3) - np.outer(r, r))

        i1 = (
            np.asarray(inertia, dtype=float)
            + shift(m0, g0 - g1)
            + own_inertia_kg_m2(comp)
            + shift(m_c, r_c - g1)
        )
        i1 = 0.5 * (i1 + i1.T)
        new_inertia = tuple((float(row[0]), float(row[1]), float(row[2])) for row in i1)
    mass = dataclasses.replace(
        spec,
        mass_kg=total,
        centre_of_gravity_m=new_cg if cg is not None else None,
        inertia_kg_m2=new_inertia,  # type: ignore[arg-type]
        components=(*spec.components, comp),
    )
    return dataclasses.replace(design, mass=mass)


def _surface_z(a: Analysis, xy: np.ndarray, *, top: bool) -> np.ndarray:
    """Return the hull surface's z (m) straight above (``top``) or below each (x, y), NaN where the vertical
    line misses the hull."""
    from studio.geometry import mesh_queries

    mesh = a.hull.mesh
    lo, hi = mesh.bounds
    start = float(lo[2]) - 1.0 if top else float(hi[2]) + 1.0
    origins = np.column_stack((xy, np.full(len(xy), start)))
    directions = np.tile([0.0, 0.0, 1.0 if top else -1.0], (len(xy), 1))
    locations, rays, _ = mesh_queries.ray_hits(mesh, origins, directions, multiple_hits=False)
    out = np.full(len(xy), np.nan)
    for loc, k in zip(locations, rays):
        z = float(loc[2])
        if math.isnan(out[k]) or (z < out[k] if top else z > out[k]):
            out[k] = z
    return out


def _footprint(centre_xy: np.ndarray, size: Vec3) -> np.ndarray:
    steps = np.array([-0.5, 0.0, 0.5])
    return np.array(
        [[centre_xy[0] + sx * size[0], centre_xy[1] + sy * size[1]] for sx in steps for sy in steps]
    )


def _hull_span(a: Analysis) -> str:
    lo, hi = a.hull.mesh.bounds
    return f"x {_mm(float(lo[0]))} … {_mm(float(hi[0]))} mm, y {_mm(float(lo[1]))} … {_mm(float(hi[1]))} mm"


def _checked(design: Design, action: Action, name: str, text: str, bg_margin_m: float) -> BalanceProposal:
    """Re-analyse the edited design from scratch and return it, or say what it still misses."""
    b = analyze(design)
    hs = b.hydrostatics
    roll, pitch = hs.trim_roll_rad, hs.trim_pitch_rad
    neutral = abs(hs.net_buoyancy_n) <= NEUTRAL_TOLERANCE * hs.weight_n
    level = roll is not None and pitch is not None and max(abs(roll), abs(pitch)) <= LEVEL_TOLERANCE_RAD
    if not (neutral and level):
        return BalanceProposal(
            "impossible",
            f"{text}, but re-analysed it is not neutral and level (B − W {hs.net_buoyancy_n:+.3f} N, pitch "
            f"{math.degrees(pitch or 0.0):+.2f}°, roll {math.degrees(roll or 0.0):+.2f}°)",
            None,
        )
    if hs.metacentric_height_m < bg_margin_m - 1e-9:  # float round-off of an exact BG move
        return BalanceProposal(
            "impossible",
            f"no placement inside the hull can do it: {text} makes it neutral and level, but BG would be "
            f"{_mm(hs.metacentric_height_m)} mm, under the {_mm(bg_margin_m)} mm margin — lower the heavy "
            "components first",
            None,
        )
    return BalanceProposal(
        action,
        f"{text}: neutral (B − W {abs(hs.net_buoyancy_n):.3f} N), level (pitch {abs(math.degrees(pitch or 0.0)):.2f}°, "
        f"roll {abs(math.degrees(roll or 0.0)):.2f}°), BG {_mm(hs.metacentric_height_m)} mm",
        design,
        name,
        hs.net_buoyancy_n,
        roll,
        pitch,
        hs.metacentric_height_m,
    )


def _add_foam(a: Analysis, d: np.ndarray, lift_kg: float, density: float, margin: float) -> BalanceProposal:
    design = a.design
    rho = design.water.density_kg_m3
    g = design.water.gravity_m_s2
    volume = lift_kg / (rho - density)
    height = (volume / 4.0) ** (1.0 / 3.0)
    size: Vec3 = (2.0 * height, 2.0 * height, height)
    xy = np.array([d[0], d[1]]) / (lift_kg * g)
    tops = _surface_z(a, _footprint(xy, size), top=True)
    if math.isnan(tops[4]):
        return BalanceProposal(
            "impossible",
            f"no placement on the hull can do it: {volume * 1e3:.3g} L of foam would have to sit at x = {_mm(xy[0])} "
            f"mm, y = {_mm(xy[1])} mm to level the vehicle, off the hull ({_hull_span(a)}); move the heavy "
            "components to level it first",
            None,
        )
    z = float(np.nanmin(tops)) - size[2] / 2.0 - CLEARANCE_M
    name = _free_name(design, "foam")
    foam = PointMass(
        name,
        density * volume,
        (float(xy[0]), float(xy[1]), z),
        kind="foam",
        shape="box",
        size_m=size,
        mount="external",
    )
    if (
        float(outside_depth_m(a.design.hull, a.hull.mesh, sample_points_m(foam)).min())
        < -PLACEMENT_TOLERANCE_M
    ):
        return BalanceProposal(
            "impossible", f"the foam at {_at(np.asarray(foam.position_m))} would cut into the hull", None
        )
    text = (
        f"add {volume * 1e3:.3g} L of foam ({foam.mass_kg * 1e3:.0f} g at {density:g} kg/m³, a "
        f"{_mm(size[0])} × {_mm(size[1])} × {_mm(size[2])} mm block) on top of the hull at {_at(np.asarray(foam.position_m))}"
    )
    return _checked(_with_component(design, foam), "add-foam", name, text, margin)


def _add_ballast(
    a: Analysis, d: np.ndarray, mass_kg: float, density: float, margin: float
) -> BalanceProposal:
    design = a.design
    g = design.water.gravity_m_s2
    side = (mass_kg / density) ** (1.0 / 3.0)
    size: Vec3 = (side, side, side)
    xy = -np.array([d[0], d[1]]) / (mass_kg * g)
    bottoms = _surface_z(a, _footprint(xy, size), top=False)
    if np.any(np.isnan(bottoms)):
        return BalanceProposal(
            "impossible",
            f"no placement inside the hull can do it: {mass_kg * 1e3:.0f} g of ballast would have to sit at x = "
            f"{_mm(xy[0])} mm, y = {_mm(xy[1])} mm to level the vehicle, outside the hull ({_hull_span(a)})",
            None,
        )
    name = _free_name(design, "ballast")
    z = float(np.min(bottoms)) - side / 2.0 - CLEARANCE_M
    ballast = PointMass(
        name, mass_kg, (float(xy[0]), float(xy[1]), z), kind="ballast", shape="box", size_m=size
    )
    # Raise it until every corner is inside (a narrowing hull bottom), at most to the axis of the hull.
    for _ in range(40):
        if float(outside_depth_m(a.design.hull, a.hull.mesh, sample_points_m(ballast)).max()) <= 0.0:
            break
        ballast = dataclasses.replace(
            ballast,
            position_m=(ballast.position_m[0], ballast.position_m[1], ballast.position_m[2] - side / 8),
        )
    else:
        return BalanceProposal(
            "impossible",
            f"no placement inside the hull can do it: a {_mm(side)} mm lead block of {mass_kg * 1e3:.0f} g does "
            f"not fit in the hull at x = {_mm(xy[0])} mm, y = {_mm(xy[1])} mm",
            None,
        )
    clash = [c.name for c in design.mass.components if overlap(ballast, c)]
    text = (
        f"add {mass_kg * 1e3:.0f} g of ballast (a {_mm(side)} mm lead cube) low in the hull at {_at(np.asarray(ballast.position_m))}"
        + (f" (it overlaps {', '.join(clash)}: make room there)" if clash else "")
    )
    return _checked(_with_component(design, ballast), "add-ballast", name, text, margin)


def _moved(design: Design, c: PointMass | Battery, position: Vec3) -> Design:
    if isinstance(c, Battery):
        battery = dataclasses.replace(c, position_m=position)
        return dataclasses.replace(design, electrical=dataclasses.replace(design.electrical, battery=battery))
    comps = tuple(
        dataclasses.replace(x, position_m=position) if x.name == c.name else x for x in design.mass.components
    )
    return dataclasses.replace(design, mass=dataclasses.replace(design.mass, components=comps))


def _shift_text(shift: np.ndarray) -> str:
    words = []
    for k, (plus, minus) in enumerate((("forward", "aft"), ("to starboard", "to port"), ("down", "up"))):
        v = float(shift[k])
        if abs(v) >= 5e-5:
            words.append(f"{_mm(abs(v))} mm {plus if v > 0 else minus}")
    return " and ".join(words) or "0.0 mm"


def _move(a: Analysis, d: np.ndarray, move: str | None, margin: float) -> BalanceProposal:
    design = a.design
    hs = a.hydrostatics
    w = design.water
    short = max(0.0, margin - hs.metacentric_height_m)
    if design.mass.centre_of_gravity_m is not None:
        shift = np.array([-d[0] / hs.weight_n, -d[1] / hs.weight_n, short])
        cg = np.asarray(design.mass.centre_of_gravity_m, dtype=float) + shift
        moved = dataclasses.replace(
            design,
            mass=dataclasses.replace(
                design.mass, centre_of_gravity_m=(float(cg[0]), float(cg[1]), float(cg[2]))
            ),
        )
        return _checked(
            moved, "move-cg", "centre of gravity", f"move the given CG {_shift_text(shift)}", margin
        )
    candidates = movable_components(design)
    if move is not None:
        candidates = tuple(c for c in candidates if c.name == move)
        if not candidates:
            names = ", ".join(c.name for c in movable_components(design)) or "none"
            return BalanceProposal(
                "impossible", f"there is no component {move!r} to move (components: {names})", None
            )
    if not candidates:
        return BalanceProposal(
            "impossible", "the design has no component to move: add one, or ballast/foam to trim it", None
        )
    volume = a.displaced_volume_m3
    tried = []
    for c in candidates:
        weight = component_weight_in_water_n(c, w.density_kg_m3, w.gravity_m_s2)
        disp = (
            (c.volume_m3 if c.mount == "external" else 0.0)
            if isinstance(c, Battery)
            else c.displaced_volume_m3
        )
        bg_per_m = c.mass_kg / hs.weight_n * w.gravity_m_s2 - disp / volume
        if abs(weight) < 1e-9 or (short > 0.0 and bg_per_m <= 0.0):
            tried.append(f"{c.name} weighs nothing in water")
            continue
        shift = np.array([-d[0] / weight, -d[1] / weight, short / bg_per_m if short > 0.0 else 0.0])
        target = np.asarray(c.position_m, dtype=float) + shift
        position: Vec3 = (float(target[0]), float(target[1]), float(target[2]))
        moved_c = dataclasses.replace(c, position_m=position)
        depth = outside_depth_m(a.design.hull, a.hull.mesh, sample_points_m(moved_c))
        fits = (
            float(depth.max()) <= PLACEMENT_TOLERANCE_M
            if c.mount == "internal"
            else float(outside_depth_m(a.design.hull, a.hull.mesh, target)[0]) >= -PLACEMENT_TOLERANCE_M
        )
        if not fits:
            tried.append(f"{c.name} would have to move {_shift_text(shift)}, out of the hull")
            continue
        return _checked(
            _moved(design, c, position),
            "move-component",
            c.name,
            f"move {c.name} {_shift_text(shift)}",
            margin,
        )
    return BalanceProposal(
        "impossible",
        "no placement inside the hull can do it: " + "; ".join(tried) + " — add ballast or foam",
        None,
    )


def make_neutral_and_level(
    design: Design,
    *,
    bg_margin_m: float = DEFAULT_BG_MARGIN_M,
    move: str | None = None,
    foam_density_kg_m3: float = FOAM_DENSITY_KG_M3,
    ballast_density_kg_m3: float = BALLAST_DENSITY_KG_M3,
) -> BalanceProposal:
    """Return the one edit that makes ``design`` neutral, level within 0.1° and keeps BG ≥ ``bg_margin_m``
    (module docstring); ``move`` names the component to move when the design is neutral but not level."""
    if not (math.isfinite(bg_margin_m) and bg_margin_m >= 0.0):
        raise ValueError(f"bg_margin_m must be a length ≥ 0 m, got {bg_margin_m!r}")
    a = analyze(design)
    hs = a.hydrostatics
    rho = design.water.density_kg_m3
    if not 0.0 <= foam_density_kg_m3 < rho:
        raise ValueError(
            f"foam_density_kg_m3 must be in [0, {rho:g}) (lighter than the water), got {foam_density_kg_m3!r}"
        )
    if not ballast_density_kg_m3 > rho:
        raise ValueError(
            f"ballast_density_kg_m3 must exceed the water's {rho:g}, got {ballast_density_kg_m3!r}"
        )
    d = moment_vector(a)
    g = design.water.gravity_m_s2
    if abs(hs.net_buoyancy_n) > NEUTRAL_TOLERANCE * hs.weight_n:
        if hs.net_buoyancy_n < 0.0:
            return _add_foam(a, d, -hs.net_buoyancy_n / g, foam_density_kg_m3, bg_margin_m)
        return _add_ballast(a, d, hs.net_buoyancy_n / g, ballast_density_kg_m3, bg_margin_m)
    roll, pitch = hs.trim_roll_rad, hs.trim_pitch_rad
    level = roll is not None and pitch is not None and max(abs(roll), abs(pitch)) <= LEVEL_TOLERANCE_RAD
    if level and hs.metacentric_height_m >= bg_margin_m:
        return BalanceProposal(
            "none",
            f"already neutral and level (B − W {abs(hs.net_buoyancy_n):.3f} N, BG {_mm(hs.metacentric_height_m)} mm): "
            "nothing to do",
            design,
            None,
            hs.net_buoyancy_n,
            roll,
            pitch,
            hs.metacentric_height_m,
        )
    return _move(a, d, move, bg_margin_m)
