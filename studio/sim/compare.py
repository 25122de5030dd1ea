"""Side-by-side comparison of designs: one column per design, one row per figure of merit.

Every number comes from the same analysis and simulator the studio uses. Rows that have a better
direction (more capacity, less drag, faster settling) mark their best value; rows without one (mass,
volume) are information. Simulated rows use the model-derived controller:

- max surge speed: attitude hold (the studio's one controller, as ``simulate`` uses it) under the full
  forward surge capacity for 20 s, started at the steady top speed ahead — where that thrust, falling with
  the inflow, meets the drag (``Performance.top_speeds_m_s``, the power report's) — and disturbed there by
  small body rates (a perfectly symmetric model is otherwise never disturbed, and holds any attitude by
  symmetry alone). If the attitude holds, the row is that top speed: one figure, computed once, which the
  run confirms. If it departs (``studio.sim.departure``: more than 3° from the commanded one) — the Munk
  moment outgrows the moment authority left beside the surge thrust — the largest thrust at which it
  holds, found by bisection: the speed a designer can actually use, and the one ``simulate`` finds;
- step responses: the standard manoeuvres (1 m, 20°, 45° steps) with rise, overshoot and settling;
- station keeping: pose tracking at the origin heading into a current of 0.4, 0.8 and 1.2 m/s (the
  paper's range) for 40 s; the steady force needed to hold there (the magnitude of the commanded force,
  N), the thrusters' summed effort Σ|fᵢ| (N; more than the force when thrusters push against each
  other or at an angle to it), and the margin 1 − max |cᵢ|/limitᵢ of the commands (the share of the
  busiest thruster's full throttle left over, its thrust falling with the inflow; "cannot hold" when the
  current wins).
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from studio.errors import DesignError
from studio.findings import of_code
from studio.physics.allocation import DOF_NAMES
from studio.sim.departure import DEPARTURE_THRESHOLD_RAD
from studio.sim.manoeuvres import STEP_SIZES, standard_manoeuvres
from studio.sim.model import SimModel
from studio.sim.simulate import simulate
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design
from studio.vehicle.performance import PowerCase, power_case, steady_wrench, thruster_curves
from studio.vehicle.report import POWER_RESOLUTION_W, resolved

__all__ = [
    "FORMATS",
    "Comparison",
    "Row",
    "compare",
    "endurance_needs",
    "markdown_table",
    "max_surge_speed",
    "power_needs",
    "render",
    "steady_speed",
    "straight_run",
]

FORMATS = ("table", "markdown", "csv", "json", "html")
#: A straight run counts only while the attitude stays within this of the commanded one (rad, 3°): the
#: departure threshold of every run.
HELD_ATTITUDE_RAD = DEPARTURE_THRESHOLD_RAD
SPEED_BISECTIONS = 8
STRAIGHT_RUN_S = 20.0
#: The straight runs start with these body rates (rad/s), so the controller really has to hold them.
STRAIGHT_RUN_DISTURBANCE_RAD_S = (0.02, 0.02, 0.02)
CURRENTS_M_S = (0.4, 0.8, 1.2)
Better = Literal["higher", "lower"] | None


@dataclass(frozen=True)
class Row:
    """One figure of merit across designs; ``best`` holds the column indices of the best value."""

    group: str
    name: str
    unit: str
    values: tuple[Any, ...]
    better: Better = None
    best: frozenset[int] = field(default_factory=frozenset)
    resolution: float | None = None
    """The smallest step worth showing, in ``unit`` (None: four significant figures): a value below it shows
    as "< resolution", others to three significant figures, never finer than it."""
    missing: tuple[str | None, ...] = ()
    """Per design, what a figure that cannot be given (None, or endless) needs that the design lacks, in
    words naming the field ("needs electrical.battery"); shown beside the "—"."""


@dataclass(frozen=True)
class Comparison:
    """The comparison table plus the series the HTML report plots."""

    names: tuple[str, ...]
    rows: tuple[Row, ...]
    capacities: np.ndarray
    """(D, 6, 2) max pure wrench per design, axis, [negative, positive]."""
    step_traces: tuple[dict[str, tuple[np.ndarray, np.ndarray]], ...]
    """Per design: DoF → (t, response normalised to the step)."""


def _mark(values: tuple[Any, ...], better: Better) -> frozenset[int]:
    """Indices of the best numeric value(s); ties (within round-off) all count as best."""
    if better is None:
        return frozenset()
    nums = [
        (i, float(v))
        for i, v in enumerate(values)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    ]
    if len(nums) < 2:
        return frozenset()
    target = max(v for _, v in nums) if better == "higher" else min(v for _, v in nums)
    return frozenset(i for i, v in nums if math.isclose(v, target, rel_tol=1e-9, abs_tol=1e-9))


def _row(
    group: str,
    name: str,
    unit: str,
    values: list[Any],
    better: Better = None,
    *,
    resolution: float | None = None,
    missing: list[str | None] | None = None,
) -> Row:
    vals = tuple(values)
    return Row(group, name, unit, vals, better, _mark(vals, better), resolution, tuple(missing or ()))


def power_needs(a: Analysis) -> str | None:
    """What ``a``'s power figures need that its design lacks: a catalog model (with a curve) on every
    thruster (``studio.vehicle.performance.thruster_curves``); None when nothing is missing."""
    curves, _ = thruster_curves(a)
    lacking = [i for i, c in enumerate(curves) if c is None]
    if not lacking:
        return None
    more = f" and {len(lacking) - 1} more" if len(lacking) > 1 else ""
    return f"needs thrusters[{lacking[0]}].model{more}: a catalog model with a curve"


def endurance_needs(a: Analysis, endurance_h: float | None) -> str | None:
    """What an endurance figure of ``a`` (``endurance_h``, None or endless when it cannot be given) needs
    that the design lacks: a power figure, a battery, or a load to drain it; None when it is given."""
    if endurance_h is not None and math.isfinite(endurance_h):
        return None
    if a.design.electrical.battery is None:
        return "needs electrical.battery"
    needs = power_needs(a)
    if needs is not None:
        return needs
    return "no load drains the battery: needs electrical.hotel_load_w"


def steady_speed(model: SimModel, axis: int, force_n: float) -> float:
    """Return the speed (m/s) at which ``force_n`` along translation ``axis`` balances its damping,
    d_l·u + d_q·u² = F."""
    d_l, d_q = float(model.d_lin[axis]), float(model.d_quad[axis])
    if d_q == 0.0:
        return force_n / d_l
    return (-d_l + math.sqrt(d_l * d_l + 4.0 * d_q * force_n)) / (2.0 * d_q)


def straight_run(
    a: Analysis,
    model: SimModel,
    thrust_n: float,
    *,
    axis: int = 0,
    duration_s: float = STRAIGHT_RUN_S,
    start_speed_m_s: float | None = None,
):
    """Return the run of ``thrust_n`` along translation ``axis`` with the attitude held, in still water,
    started at ``start_speed_m_s`` (by default the steady speed of that thrust) and disturbed by small body
    rates (module doc): what ``simulate`` says of that straight run."""
    wrench = [0.0] * 6
    wrench[axis] = thrust_n
    velocity = [0.0] * 6
    velocity[axis] = steady_speed(model, axis, thrust_n) if start_speed_m_s is None else start_speed_m_s
    velocity[3:] = STRAIGHT_RUN_DISTURBANCE_RAD_S
    return simulate(
        a,
        duration_s=duration_s,
        wrench=wrench,
        hold_attitude=True,
        model=model,
        current_ned_m_s=(0.0, 0.0, 0.0),
        initial_velocity=tuple(velocity),
    )


def _surge_run(a: Analysis, model: SimModel, thrust: float, start: float | None = None) -> tuple[float, bool]:
    """Speed of a straight run under ``thrust`` of surge force with the attitude held, and whether the
    attitude was held (no departure) all along."""
    run = straight_run(a, model, thrust, start_speed_m_s=start)
    held = not run.diverged and run.departure is None
    return float(run.velocity_body[-100:, 0].mean()), held


def max_surge_speed(a: Analysis, model: SimModel | None = None) -> tuple[float | None, float]:
    """Return (the fastest straight run with the attitude held (m/s), the surge force it takes (N)):
    the steady top speed ahead (``Performance.top_speeds_m_s``: full throttle, thrust falling with the
    inflow) if the attitude holds there at full throttle, else the largest thrust (found by bisection) at
    which it does — the real limit of a streamlined hull with little moment authority."""
    model = model or SimModel.from_analysis(a)
    full = float(a.max_wrench[0, 1])
    if full <= 0.0:
        return None, 0.0
    top = float(a.performance.top_speeds_m_s[0])
    if not top > 0.0:
        return 0.0, 0.0
    if math.isfinite(top):
        # The surge force that holds the top speed: the drag there (the power report's steady wrench).
        at_top = float(steady_wrench(a, np.array([top, 0.0, 0.0, 0.0, 0.0, 0.0]))[0])
        _, held = _surge_run(a, model, full, start=top)
        if held:
            return top, at_top
        hi = at_top
    else:
        speed, held = _surge_run(a, model, full)
        if held:
            return speed, full
        hi = full
    lo, best = 0.0, 0.0
    for _ in range(SPEED_BISECTIONS):
        mid = 0.5 * (lo + hi)
        speed, held = _surge_run(a, model, mid)
        if held:
            lo, best = mid, speed
        else:
            hi = mid
    return best, lo


def _station_keeping(
    a: Analysis, model: SimModel, speed: float
) -> tuple[float | None, float | None, float | str]:
    """(force needed N, summed thruster effort Σ|f| N, margin) holding station in a current of ``speed``."""
    run = simulate(
        a,
        duration_s=40.0,
        target=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        model=model,
        current_ned_m_s=(-speed, 0.0, 0.0),
    )
    held = not run.diverged and not of_code(run.warnings, "target-not-settled")
    if not held:
        return None, None, "cannot hold"
    f = run.thrust_command_n[-100:].mean(axis=0)
    force = float(np.linalg.norm(run.wrench_command[-100:, 0:3].mean(axis=0)))
    # The margin is in commands: the share of full throttle each thruster has left (thrust at inflow
    # takes more command than the same thrust at rest).
    c = run.thruster_command_n[-100:].mean(axis=0)
    limits = np.where(c >= 0.0, a.thrust_max_n, -a.thrust_min_n)
    use = float(np.max(np.abs(c) / np.maximum(limits, 1e-12)))
    return force, float(np.abs(f).sum()), 1.0 - use


def compare(designs: list[Design], *, simulate_rows: bool = True) -> Comparison:
    """Compare ``designs`` (two or more, names unique) on every row described in the module doc."""
    if len(designs) < 1:
        raise DesignError("designs", "compare needs at least one design")
    names = [d.name for d in designs]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise DesignError(
                f"designs[{i}].name", f"{n!r} appears twice; the names head the columns, so they must differ"
            )
    analyses = [analyze(d) for d in designs]
    models = [SimModel.from_analysis(a) for a in analyses]
    rows: list[Row] = []

    def add(group: str, name: str, unit: str, fn, better: Better = None) -> None:
        rows.append(_row(group, name, unit, [fn(a) for a in analyses], better))

    add("mass", "mass", "kg", lambda a: a.mass.mass_kg)
    add("mass", "displaced volume", "L", lambda a: a.displaced_volume_m3 * 1e3)
    add("mass", "net buoyancy, size of B − W", "N", lambda a: abs(a.hydrostatics.net_buoyancy_n), "lower")
    add(
        "mass",
        "weight / volume W/V",
        "N/L",
        lambda a: a.hydrostatics.weight_n / (a.displaced_volume_m3 * 1e3),
    )
    add("mass", "BG (CG below CB)", "mm", lambda a: a.hydrostatics.metacentric_height_m * 1e3, "higher")
    add("mass", "roll period", "s", lambda a: a.hydrostatics.roll_period_s)
    add("mass", "pitch period", "s", lambda a: a.hydrostatics.pitch_period_s)
    add("allocation", "thrusters", "count", lambda a: len(a.design.thrusters))
    add("allocation", "rank", "of 6 DoF", lambda a: a.allocation.rank, "higher")
    add(
        "allocation", "lost DoF", "DoF names", lambda a: ", ".join(a.allocation.uncontrollable_dofs) or "none"
    )
    add(
        "allocation",
        "σ_min (scaled)",
        "N/N",
        lambda a: (
            float(a.allocation.singular_values[-1])
            if a.allocation.singular_values.size == 6 and a.allocation.rank == 6
            else 0.0
        ),
        "higher",
    )
    add(
        "allocation",
        "condition number",
        "ratio",
        lambda a: a.allocation.condition_number if math.isfinite(a.allocation.condition_number) else None,
        "lower",
    )
    add(
        "allocation",
        "worst N−1 capacity",
        "%",
        lambda a: (
            100
            * min(
                (
                    loss.worst_capacity_ratio
                    for loss in a.n_minus_one
                    if math.isfinite(loss.worst_capacity_ratio)
                ),
                default=0.0,
            )
        ),
        "higher",
    )
    for k, dof in enumerate(DOF_NAMES):
        unit = "N" if k < 3 else "N·m"
        add("capacity", f"{dof} +", unit, lambda a, k=k: float(a.max_wrench[k, 1]), "higher")
        add("capacity", f"{dof} −", unit, lambda a, k=k: float(-a.max_wrench[k, 0]), "higher")
    for k, dof in enumerate(DOF_NAMES[:3]):
        add(
            "alignment",
            f"{dof} thrust–drag offset",
            "mm",
            lambda a, k=k: (
                None if a.alignment[k].offset_distance_m is None else a.alignment[k].offset_distance_m * 1e3
            ),
            "lower",
        )
    for k, dof in enumerate(DOF_NAMES[:3]):
        add(
            "hydrodynamics",
            f"{dof} drag at 1 m/s",
            "N",
            lambda a, k=k: float(-a.linear_damping[k] - a.quadratic_damping[k]),
            "lower",
        )
    add("hydrodynamics", "surge added mass", "kg", lambda a: float(a.added_mass[0, 0]))
    add("hydrodynamics", "stall angle", "°", lambda a: a.stall_angle_deg)
    _power_rows(analyses, rows)

    traces: list[dict[str, tuple[np.ndarray, np.ndarray]]] = [{} for _ in analyses]
    if simulate_rows:
        rows.append(
            _row(
                "simulation",
                "max surge speed (attitude held)",
                "m/s",
                [max_surge_speed(a, m)[0] for a, m in zip(analyses, models)],
                "higher",
            )
        )
        manoeuvres = [standard_manoeuvres(a) for a in analyses]
        for k, dof in enumerate(DOF_NAMES):
            for label, attr in (
                ("rise time", "rise_time_s"),
                ("overshoot", "overshoot_percent"),
                ("settling time", "settling_time_s"),
            ):
                vals = [
                    "n/a" if res[k].skipped_because else getattr(res[k].metrics, attr) for res in manoeuvres
                ]
                unit = "s" if attr.endswith("_s") else "%"
                rows.append(_row("step response", f"{dof} {label}", unit, vals, "lower"))
        for speed in CURRENTS_M_S:
            results = [_station_keeping(a, m, speed) for a, m in zip(analyses, models)]
            rows.append(
                _row(
                    "station keeping",
                    f"force needed in {speed:g} m/s current",
                    "N",
                    [r[0] for r in results],
                    "lower",
                )
            )
            rows.append(
                _row(
                    "station keeping",
                    f"thruster effort Σ|f| in {speed:g} m/s current",
                    "N",
                    [r[1] for r in results],
                    "lower",
                )
            )
            rows.append(
                _row(
                    "station keeping",
                    f"margin in {speed:g} m/s current",
                    "%",
                    [r[2] * 100 if isinstance(r[2], float) else r[2] for r in results],
                    "higher",
                )
            )
        for i, a in enumerate(analyses):
            for k, dof in enumerate(DOF_NAMES):
                if dof not in a.allocation.controllable_dofs:
                    continue
                target = [0.0] * 6
                target[k] = STEP_SIZES[k]
                run = simulate(a, duration_s=30.0, target=tuple(target), model=models[i])
                y = run.position_m[:, k] if k < 3 else run.attitude_track()[:, k - 3]
                traces[i][dof] = (run.t_s[::10], y[::10] / STEP_SIZES[k])
    return Comparison(tuple(names), tuple(rows), np.array([a.max_wrench for a in analyses]), tuple(traces))


def _held_or_why(case: PowerCase, value: float | None) -> float | str | None:
    """A station-keeping figure, or why there is none: the thrusters cannot make the wrench ("cannot
    hold"), or the vehicle cannot stay level at that current (``PowerCase.level``), where the steady
    figure is for an attitude it does not keep."""
    if not case.held:
        return "cannot hold"
    if case.level:
        return "cannot stay level"
    return value


def _power_rows(analyses: list[Analysis], rows: list[Row]) -> None:
    """Append the power and endurance rows (``studio.vehicle.performance``: steady states, from the
    analysis and the thrusters' curves, not from the simulator): hover and station-keeping power against
    CURRENTS_M_S, the endurance of each with the design's battery and hotel load, the steady top speed
    ahead with thrust falling with advance speed, and how many jets meet the hull or a thruster."""
    cases = [
        [power_case(a, f"station keeping {u:g} m/s", "station-keeping", u) for u in CURRENTS_M_S]
        for a in analyses
    ]
    rows.append(
        _row(
            "power",
            "hover power",
            "W",
            [a.performance.hover.total_power_w for a in analyses],
            "lower",
            resolution=POWER_RESOLUTION_W,
            missing=[power_needs(a) for a in analyses],
        )
    )
    for k, u in enumerate(CURRENTS_M_S):
        rows.append(
            _row(
                "power",
                f"station-keeping power in {u:g} m/s current",
                "W",
                [_held_or_why(c[k], c[k].total_power_w) for c in cases],
                "lower",
                resolution=POWER_RESOLUTION_W,
                missing=[power_needs(a) for a in analyses],
            )
        )
    rows.append(
        _row(
            "power",
            "endurance hovering",
            "h",
            [a.performance.hover.endurance_h for a in analyses],
            "higher",
            missing=[endurance_needs(a, a.performance.hover.endurance_h) for a in analyses],
        )
    )
    for k, u in enumerate(CURRENTS_M_S):
        rows.append(
            _row(
                "power",
                f"endurance in {u:g} m/s current",
                "h",
                [_held_or_why(c[k], c[k].endurance_h) for c in cases],
                "higher",
                missing=[endurance_needs(a, c[k].endurance_h) for a, c in zip(analyses, cases)],
            )
        )
    rows.append(
        _row(
            "power",
            "steady top speed ahead (thrust falling with inflow)",
            "m/s",
            [a.performance.top_speeds_m_s[0] for a in analyses],
            "higher",
        )
    )
    rows.append(
        _row(
            "power",
            "jets meeting the hull or a thruster",
            "count",
            [len(a.jets.hits) for a in analyses],
            "lower",
        )
    )


# ----------------------------------------------------------------------------------------------------
# Rendering.


def _fmt(v: Any, resolution: float | None = None) -> str:
    if isinstance(v, float) and resolution is not None:
        return resolved(v, resolution)
    if v is None:
        return "—"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "—"
        # Round-off below a nanometre or a nano-newton is zero, and −0 is 0.
        return f"{(0.0 if abs(v) < 1e-9 else v):.4g}"
    return str(v)


def _value_text(row: Row, i: int) -> str:
    """Design ``i``'s value in ``row`` as text: a figure that cannot be given says what it needs."""
    v = row.values[i]
    needs = row.missing[i] if i < len(row.missing) else None
    if needs is not None and (v is None or (isinstance(v, float) and not math.isfinite(v))):
        return f"— ({needs})"
    return _fmt(v, row.resolution)


def _label(row: Row) -> str:
    return f"{row.name} ({row.unit})" if row.unit else row.name


def _table(c: Comparison, *, star: str = " *", cell: Callable[[str], str] = str) -> list[list[str]]:
    """The table's cells as text: ``cell`` escapes each name, label and value, then ``star`` marks the best."""
    return [
        ["", *map(cell, c.names)],
        *(
            [
                cell(_label(row)),
                *[
                    cell(_value_text(row, i)) + (star if i in row.best else "")
                    for i in range(len(row.values))
                ],
            ]
            for row in c.rows
        ),
    ]


def _text(c: Comparison) -> str:
    cells = _table(c)
    widths = [max(len(r[i]) for r in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + "\n\n* best in its row\n"


def _cell(text: str) -> str:
    """A Markdown table cell: a '|' in a name or value would end the cell and shift the row."""
    return text.replace("|", "\\|")


def markdown_table(c: Comparison, *, cell: Callable[[str], str] = _cell) -> str:
    """Return the comparison as a GFM table; ``cell`` makes a cell of a text (the studio passes one that
    escapes every Markdown and HTML character, for the browser renders raw HTML)."""
    cells = _table(c, star=" **★**", cell=cell)
    head = "| " + " | ".join(cells[0]) + " |"
    sep = "|" + "---|" * len(cells[0])
    body = ["| " + " | ".join(r) + " |" for r in cells[1:]]
    return "\n".join([head, sep, *body]) + "\n\n★ best in its row\n"


def _csv(c: Comparison) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["group", "row", "unit", *c.names, "best"])
    for row in c.rows:
        w.writerow(
            [
                row.group,
                row.name,
                row.unit,
                *[_value_text(row, i) for i in range(len(row.values))],
                ";".join(c.names[i] for i in sorted(row.best)),
            ]
        )
    return buf.getvalue()


def _json(c: Comparison) -> str:
    def clean(v: Any) -> Any:
        return None if isinstance(v, float) and not math.isfinite(v) else v

    return (
        json.dumps(
            {
                "designs": list(c.names),
                "rows": [
                    {
                        "group": r.group,
                        "row": r.name,
                        "unit": r.unit,
                        "values": [clean(v) for v in r.values],
                        "better": r.better,
                        "best": [c.names[i] for i in sorted(r.best)],
                        **({"missing": list(r.missing)} if any(m is not None for m in r.missing) else {}),
                    }
                    for r in c.rows
                ],
            },
            indent=2,
            allow_nan=False,
        )
        + "\n"
    )


_PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f")


def _svg_capacities(c: Comparison) -> str:
    """Grouped bars of the positive and negative capacity per axis (inline SVG, no scripts)."""
    w, h, pad = 720, 260, 40
    n = len(c.names)
    peak = float(np.abs(c.capacities).max()) or 1.0
    group_w = (w - 2 * pad) / 6
    bar_w = group_w / (n + 1)
    mid = h / 2
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-size="11">',
        f'<line x1="{pad}" y1="{mid}" x2="{w - pad}" y2="{mid}" stroke="#444"/>',
    ]
    for k, dof in enumerate(DOF_NAMES):
        x0 = pad + k * group_w
        parts.append(f'<text x="{x0 + group_w / 2:.1f}" y="{h - 6}" text-anchor="middle">{dof}</text>')
        for i in range(n):
            color = _PALETTE[i % len(_PALETTE)]
            x = x0 + (i + 0.5) * bar_w
            up = c.capacities[i, k, 1] / peak * (mid - pad / 2)
            down = -c.capacities[i, k, 0] / peak * (mid - pad / 2)
            parts.append(
                f'<rect x="{x:.1f}" y="{mid - up:.1f}" width="{bar_w * 0.9:.1f}" height="{up:.1f}" '
                f'fill="{color}"><title>{html.escape(c.names[i])} {dof} +{c.capacities[i, k, 1]:.3g}</title></rect>'
            )
            parts.append(
                f'<rect x="{x:.1f}" y="{mid:.1f}" width="{bar_w * 0.9:.1f}" height="{down:.1f}" '
                f'fill="{color}" opacity="0.55"><title>{html.escape(c.names[i])} {dof} '
                f"{c.capacities[i, k, 0]:.3g}</title></rect>"
            )
    parts.append("</svg>")
    return "".join(parts)


def _svg_steps(c: Comparison, dof: str) -> str:
    w, h, pad = 340, 180, 30
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-size="10">',
        f'<text x="{w / 2}" y="12" text-anchor="middle">{dof} step (normalised)</text>',
        f'<line x1="{pad}" y1="{h - pad}" x2="{w - 5}" y2="{h - pad}" stroke="#444"/>',
        f'<line x1="{pad}" y1="{pad / 2}" x2="{pad}" y2="{h - pad}" stroke="#444"/>',
    ]
    y_of = lambda v: h - pad - float(v) / 1.5 * (h - 1.5 * pad)  # noqa: E731
    parts.append(
        f'<line x1="{pad}" y1="{y_of(1.0):.1f}" x2="{w - 5}" y2="{y_of(1.0):.1f}" stroke="#aaa" '
        'stroke-dasharray="3,3"/>'
    )
    for i, traces in enumerate(c.step_traces):
        if dof not in traces:
            continue
        t, y = traces[dof]
        xs = pad + t / max(float(t[-1]), 1e-9) * (w - pad - 5)
        pts = " ".join(f"{x:.1f},{y_of(min(max(v, -0.2), 1.5)):.1f}" for x, v in zip(xs, y))
        parts.append(
            f'<polyline fill="none" stroke="{_PALETTE[i % len(_PALETTE)]}" stroke-width="1.5" points="{pts}"/>'
        )
    parts.append("</svg>")
    return "".join(parts)


def _html(c: Comparison) -> str:
    legend = " ".join(
        f'<span style="color:{_PALETTE[i % len(_PALETTE)]}">■ {html.escape(n)}</span>'
        for i, n in enumerate(c.names)
    )
    rows = []
    group = None
    for row in c.rows:
        if row.group != group:
            group = row.group
            rows.append(f'<tr><th colspan="{len(c.names) + 1}" class="g">{html.escape(group)}</th></tr>')
        cells = "".join(
            f'<td class="{"best" if i in row.best else ""}">{html.escape(_value_text(row, i))}</td>'
            for i in range(len(row.values))
        )
        rows.append(f"<tr><td>{html.escape(_label(row))}</td>{cells}</tr>")
    head = "".join(f"<th>{html.escape(n)}</th>" for n in c.names)
    steps = "".join(_svg_steps(c, dof) for dof in DOF_NAMES) if any(c.step_traces) else ""
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>AUV Studio comparison</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;
padding:3px 8px;text-align:right}}td:first-child{{text-align:left}}th.g{{background:#eee;text-align:left}}
td.best{{font-weight:bold;background:#e6f4e6}}</style></head><body>
<h1>AUV Studio — layout comparison</h1>
<p>{legend}. Best value per row in <b>bold</b>. SI units; body frame x forward, y starboard, z down.</p>
<h2>Capacity per axis (positive up, negative down)</h2>{_svg_capacities(c)}
<h2>Step responses</h2><div>{steps}</div>
<h2>All figures</h2><table><tr><th></th>{head}</tr>{"".join(rows)}</table>
</body></html>
"""


def render(c: Comparison, fmt: str) -> str:
    """Return the comparison in ``fmt`` (one of FORMATS)."""
    renderers = {"table": _text, "markdown": markdown_table, "csv": _csv, "json": _json, "html": _html}
    if fmt not in renderers:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    return renderers[fmt](c)
