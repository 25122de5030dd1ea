"""A readable text report of an analysis (``auv-studio analyze``)."""

from __future__ import annotations

import math

import numpy as np

from studio.physics.added_mass import ADDED_MASS_NAMES
from studio.physics.allocation import DOF_NAMES
from studio.vehicle.analysis import TRANSLATION_NAMES, Analysis
from studio.vehicle.endurance import endurance_figure
from studio.vehicle.trim import static_trim
from studio.vehicle.verdict import neutral_advice, plain, trim_text, verdict_text

__all__ = ["POWER_RESOLUTION_W", "resolved", "text_report"]

#: Thruster power is shown to 10 mW: below that a hovering vehicle's draw is round-off of its trim.
POWER_RESOLUTION_W = 0.01


def resolved(value: float, resolution: float) -> str:
    """Return ``value`` to three significant figures but never finer than ``resolution`` (same unit), and
    below it as "< resolution": 0.004964 at 0.01 → "< 0.01", 0.0123 → "0.01", 12.345 → "12.3"."""
    if not math.isfinite(value):
        return "—"
    if value == 0.0:
        return "0"
    if abs(value) < resolution:
        return f"< {resolution:g}"
    finest = max(0, -math.floor(math.log10(resolution) + 1e-9))
    three = max(0, 2 - math.floor(math.log10(abs(value))))
    return f"{value:.{min(finest, three)}f}"


def _deg(rad: float | None) -> str:
    return "—" if rad is None else f"{plain(math.degrees(rad), '+.2f')}°"


def _opt(x: float | None, fmt: str, unit: str = "") -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:{fmt}}{unit}"


def _v(v: np.ndarray | None, scale: float = 1e3, fmt: str = "+.1f") -> str:
    return "—" if v is None else "[" + ", ".join(plain(x * scale, fmt) for x in v) + "]"


def _added_mass_sources(a: Analysis) -> list[str]:
    """One line per distinct source, naming the coefficients it gave (X_udot … N_rdot in order)."""
    groups: dict[str, list[str]] = {}
    for name, src in zip(ADDED_MASS_NAMES, a.added_mass_source):
        groups.setdefault(f"{src.kind}: {src.text}", []).append(name)
    return [f"    {', '.join(names)} from {line}" for line, names in groups.items()]


def text_report(a: Analysis) -> str:
    """Return the analysis of one design as a plain-text report."""
    d = a.design
    hs = a.hydrostatics
    al = a.allocation
    lines = [
        f"AUV Studio analysis — {d.name}",
        f"  {d.description}" if d.description else "",
        f"  body origin: {d.body_origin}; body axes x forward, y starboard, z down; SI units",
        "",
        "Verdict",
        verdict_text(a).rstrip("\n"),
        "",
        "Mass and buoyancy",
        f"  mass {a.mass.mass_kg:.3f} kg, weight {hs.weight_n:.2f} N",
        f"  displaced volume {a.displaced_volume_m3 * 1e3:.3f} L (hull {a.hull.volume_m3 * 1e3:.3f} L), "
        f"buoyancy {hs.buoyancy_n:.2f} N",
        f"  neutral volume V = m/ρ = {hs.neutral_volume_m3 * 1e3:.3f} L "
        f"({1.0 / d.water.density_kg_m3 * 1e3:.4f} L per kg at ρ = {d.water.density_kg_m3:g} kg/m³)",
        f"  net buoyancy B − W = {plain(hs.net_buoyancy_n, '+.3f')} N; for neutral: "
        + neutral_advice(hs.net_buoyancy_n, hs.volume_change_for_neutral_m3, hs.ballast_for_neutral_kg),
        f"  CG {_v(a.mass.centre_of_gravity_m)} mm ({'computed' if a.mass.cg_computed else 'given'}), "
        f"CB {_v(a.centre_of_buoyancy_m)} mm",
        f"  BG {hs.metacentric_height_m * 1e3:+.1f} mm ({'stable' if hs.statically_stable else 'NOT stable'}); "
        f"static trim roll {_deg(hs.trim_roll_rad)}, pitch {_deg(hs.trim_pitch_rad)}",
        *_trim_lines(a),
        f"  natural periods roll {_opt(hs.roll_period_s, '.2f', ' s')}, pitch {_opt(hs.pitch_period_s, '.2f', ' s')}",
        "",
        "Hydrodynamics",
        "  added mass diag (kg, kg·m²): " + ", ".join(f"{x:.4g}" for x in np.diag(a.added_mass)),
        *_added_mass_sources(a),
        "  linear damping X_u…N_r: " + ", ".join(f"{x:.4g}" for x in a.linear_damping),
        "  quadratic damping X_u|u|…N_r|r|: " + ", ".join(f"{x:.4g}" for x in a.quadratic_damping),
        "  projected areas (x, y, z): " + ", ".join(f"{x * 1e4:.1f} cm²" for x in a.hull.projected_areas_m2),
        *(
            f"  drag C_D {name}: {cd:.3g} — {src}"
            for name, cd, src in zip(TRANSLATION_NAMES, a.hull.drag_coefficients, a.hull.drag_sources)
        ),
        f"  stall angle (C_L table): {_opt(a.stall_angle_deg, '.0f', '°')}",
        *(f"  {line}" for line in a.open_loop.describe()),
        "  Re_V: " + ", ".join(f"{re:.3g} at {s:g} m/s" for s, re in a.reynolds_volumetric.items()),
        f"  absolute pressure at {d.water.max_depth_m:g} m: {a.pressure_at_max_depth_pa / 1e3:.0f} kPa "
        f"({a.pressure_at_max_depth_pa:.0f} Pa)",
        "",
        f"Allocation ({len(d.thrusters)} thrusters)",
        f"  rank {al.rank}; controllable: {', '.join(al.controllable_dofs) or 'none'}",
        f"  not controllable: {', '.join(al.uncontrollable_dofs) or 'none'}",
        *(f"  ! {s}" for s in al.describe()),
        "  singular values (moments / "
        + f"{a.reference_length_m:.3g} m): "
        + ", ".join(f"{s + 0.0:.3g}" for s in al.singular_values),
        f"  condition number {_opt(al.condition_number, '.3g')}; redundancy {al.redundancy}",
        "  max pure wrench (negative / positive):",
        *(
            f"    {name:<6} {a.max_wrench[k, 0]:9.2f} / {a.max_wrench[k, 1]:8.2f} {'N' if k < 3 else 'N·m'}"
            for k, name in enumerate(DOF_NAMES)
        ),
        "  N−1 (one thruster lost):",
        *(
            f"    without {loss.name:<14} rank {loss.rank}, worst capacity {_opt(loss.worst_capacity_ratio * 100, '.0f', ' %')}"
            + (f", loses {', '.join(loss.lost_dofs)}" if loss.lost_dofs else "")
            for loss in a.n_minus_one
        ),
        "",
        "Centre of thrust vs centre of drag (mm; per N of drag)",
    ]
    for name, ax in zip(TRANSLATION_NAMES, a.alignment):
        offset_m = ax.offset_distance_m  # None exactly when the axis is unattainable
        if not ax.attainable or offset_m is None:
            lines.append(
                f"  {name:<6} no thrust along this axis is attainable; drag centre {_v(ax.centre_of_drag_m)}"
            )
            continue
        extra = "unattainable" if ax.extra_thrust_n_per_n is None else f"{ax.extra_thrust_n_per_n:.3f} N/N"
        lines.append(
            f"  {name:<6} thrust {_v(ax.centre_of_thrust_m)} drag {_v(ax.centre_of_drag_m)} offset "
            f"{offset_m * 1e3:.1f} mm, parasitic moment {_v(ax.parasitic_moment_nm_per_n, 1.0, '+.4f')} N·m/N, "
            f"extra thrust {extra}"
        )
    lines += _power_lines(a)
    if a.warnings:
        lines += ["", "Warnings", *(f"  - {w}" for w in a.warnings)]
    return "\n".join(lines) + "\n"


def _trim_lines(a: Analysis) -> list[str]:
    """The static trim's cause and remedy, from the function the verdict's trim line uses."""
    t = static_trim(a)
    text, _ = trim_text(t)
    return [
        f"  moments at level attitude: pitch M = {plain(t.pitch_moment_nm, '+.4f')} N·m (+ nose up), "
        f"roll K = {plain(t.roll_moment_nm, '+.4f')} N·m (+ starboard down)",
        f"  trim: {text}",
    ]


def _power_lines(a: Analysis) -> list[str]:
    """The power report (studio.vehicle.performance): watts per case, which thrusters carry it and why the
    others idle, endurance with a battery."""
    p = a.performance
    volts = sorted({v for v in p.voltages_v if v is not None})
    e = a.design.electrical
    head = f"Power ({', '.join(f'{v:g} V' for v in volts) or 'no thruster curves'}"
    head += f"; battery {p.battery_energy_wh:g} Wh, hotel load {p.hotel_load_w:g} W)" if e.battery else ")"
    out = ["", head]
    for c in p.cases:
        power = "—" if c.total_power_w is None else f"{resolved(c.total_power_w, POWER_RESOLUTION_W)} W"
        held = "" if c.held else " (cannot hold: the figures are for the closest wrench)"
        endurance = f", endurance {_opt(c.endurance_h, '.2f', ' h')}" if c.endurance_h is not None else ""
        out.append(f"  {c.name:<26} {power}{endurance}{held}")
        if c.load:
            out.append(f"  {'':<26} {c.load}")  # which thrusters carry it, and why the others idle
        if c.level:
            out.append(f"  {'':<26} ! {c.level}")
    out.append(f"  endurance: {endurance_figure(a).text()}")
    limit = p.level_limit
    out.append(
        "  steady top speed (thrust falling with inflow): "
        + ", ".join(f"{n} {_opt(v, '.2f', ' m/s')}" for n, v in zip(TRANSLATION_NAMES, p.top_speeds_m_s))
        + (
            f" (surge held level, which the vehicle keeps only up to {limit.stable_up_to_m_s:.3g} m/s: "
            f"{limit.plane} is open-loop unstable above it and not controllable)"
            if limit is not None and limit.exceeded_by(p.top_speeds_m_s[0])
            else ""
        )
    )
    return out
