"""Power and endurance: what the thrusters deliver at speed, what they draw, and how long the battery lasts.

For each steady case the vehicle is level and still relative to itself, with the water flowing past it at
ν_r = [U 0 0 0 0 0] (body frame):

- ``hover``: U = 0; the thrusters hold neutral trim — the net buoyancy and the moment of CG against CB at
  level attitude;
- ``station-keeping`` at each of ``AnalysisSettings.currents_m_s``: a current of U from ahead, the vehicle
  holding its position heading into it (as compare's station-keeping runs do);
- ``transit`` at each design speed ``AnalysisSettings.speeds_m_s``: moving ahead at U through still water.
  The flow past the hull is the same as in a current of U, so for equal speeds the two cases agree; they are
  kept apart because a design states the currents it must hold and the speeds it must make separately.

The wrench the thrusters must make is minus the sum of the terms of the 6-DoF equations of motion at that
state (``studio.sim.dynamics``, the paper's Eq. 7 after Fossen 2021): damping D(ν_r)ν_r at each axis' drag
centre, the added-mass Coriolis (Munk) moment −v_r × (M_A ν_r), table lift, and restoring g(q) at level
attitude; rigid-body Coriolis vanishes for pure translation. A test checks that the simulator's
``state_derivative`` gives zero acceleration at the thrusts found here.

The thrusts come from bounded least-squares allocation (the studio's allocator problem, Fossen 2021 §11.2:
min ‖W^½(Bf − τ)‖² over f_min ≤ f ≤ f_max, W = diag(1, 1, 1, 1/L², 1/L², 1/L²)), solved by
``studio.physics.box_qp`` with a vanishing regulariser, so among exact solutions the least-norm one is taken
as the simulator's allocator does. The bounds are each thruster's limits after jet obstruction
(``studio.vehicle.jets``) and after advance speed: at inflow V_a a thruster at full throttle keeps
1 − V_a/(n_max·D·J₀) of its thrust (``studio.physics.propeller``). Each thrust is then turned back into the
bollard thrust of the same command (divided by its jet share, and through the bilinear model at its
inflow), and the curve at the design's supply voltage (``studio.vehicle.catalog``) gives its electrical
power. A thruster without a curve has no power figure, and neither has any case it is part of.

Endurance is the battery's usable energy over the thrusters' power plus the hotel load (and, for
comparison, over the thrusters' power alone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.findings import Finding
from studio.physics.box_qp import default_max_iterations, new_workspace, solve_box_qp
from studio.physics.envelope import wrench_envelope
from studio.physics.propeller import advance_speeds, bollard_equivalent, thrust_left
from studio.physics.thruster_curve import VoltageCurve
from studio.vehicle import catalog
from studio.vehicle.jets import propeller_diameters

if TYPE_CHECKING:
    from studio.vehicle.analysis import Analysis

__all__ = [
    "Held",
    "Performance",
    "PowerCase",
    "PowerLayout",
    "ThrustLeft",
    "bounded_allocation",
    "performance",
    "power_case",
    "steady_wrench",
    "thruster_curves",
]

FloatArray = NDArray[np.float64]
CaseKind = Literal["hover", "station-keeping", "transit"]
#: A wrench counts as held when the weighted residual is below this share of the weighted wrench scale.
HOLD_REL_TOL = 1e-6
#: Bisection steps for a steady top speed (relative accuracy ≈ 2⁻⁴⁰).
TOP_SPEED_STEPS = 40
_REGULARIZATION = 1e-9
_REFINEMENTS = 6


@dataclass(frozen=True, eq=False)
class PowerCase:
    """One steady case: the wrench to make, the thrusts that make it, their power, and the endurance.

    Thrusts in N, power in W, endurance in h; arrays are per thruster, in thruster order.
    """

    name: str
    kind: CaseKind
    speed_m_s: float
    wrench: FloatArray
    """(6,) [X Y Z K M N] the thrusters must make (N, N·m)."""
    thrust_n: FloatArray
    thrust_max_n: FloatArray
    """Forward limits at this inflow (after jets and advance speed)."""
    thrust_min_n: FloatArray
    held: bool
    """Whether the thrusters make the wrench (within HOLD_REL_TOL); when False the figures are those of
    the closest wrench they can make."""
    bollard_thrust_n: FloatArray
    """|thrust| turned back into the bollard thrust of the same command (jets and inflow undone)."""
    power_w: FloatArray | None
    total_power_w: float | None
    """Thrusters only; None when a thruster has no curve."""
    endurance_h: float | None
    """Battery energy over thruster power plus hotel load; None without a battery or a power figure."""
    endurance_thrusters_only_h: float | None

    def to_dict(self) -> dict[str, Any]:
        """Return the case as JSON-ready data (an endless endurance, at zero load, as None)."""
        return {
            "name": self.name,
            "kind": self.kind,
            "speed_m_s": self.speed_m_s,
            "wrench": [float(v) for v in self.wrench],
            "held": self.held,
            "thrust_n": [float(v) for v in self.thrust_n],
            "power_w": None if self.power_w is None else [float(v) for v in self.power_w],
            "total_power_w": self.total_power_w,
            "endurance_h": _finite(self.endurance_h),
            "endurance_thrusters_only_h": _finite(self.endurance_thrusters_only_h),
        }


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass(frozen=True, eq=False)
class ThrustLeft:
    """At a design speed (surge, through still water): the share of bollard thrust each thruster keeps at
    full throttle, forward and reverse, and the pure surge force the layout can still make (N)."""

    speed_m_s: float
    forward: FloatArray
    reverse: FloatArray
    surge_capacity_n: float
    bollard_surge_capacity_n: float


@dataclass(frozen=True, eq=False)
class Performance:
    """The power report of an analysed design (see the module docstring)."""

    voltages_v: tuple[float | None, ...]
    """The voltage each thruster runs at (None: no curve)."""
    hover: PowerCase
    station_keeping: tuple[PowerCase, ...]
    transit: tuple[PowerCase, ...]
    thrust_left: tuple[ThrustLeft, ...]
    top_speeds_m_s: tuple[float, float, float]
    """Steady top speed ahead, to starboard and down, attitude held, thrust falling with advance speed."""
    battery_energy_wh: float | None
    hotel_load_w: float
    findings: tuple[Finding, ...]

    @property
    def cases(self) -> tuple[PowerCase, ...]:
        """Every case: hover, then station keeping, then transit."""
        return (self.hover, *self.station_keeping, *self.transit)

    def to_dict(self) -> dict[str, Any]:
        """Return the report as JSON-ready data: ``power_w`` per case, ``endurance_h`` with a battery."""
        return {
            "voltages_v": list(self.voltages_v),
            "battery_energy_wh": self.battery_energy_wh,
            "hotel_load_w": self.hotel_load_w,
            "power_w": {c.name: c.total_power_w for c in self.cases},
            "endurance_h": (
                None
                if self.battery_energy_wh is None
                else {c.name: _finite(c.endurance_h) for c in self.cases}
            ),
            "cases": [c.to_dict() for c in self.cases],
            "thrust_left": [
                {
                    "speed_m_s": t.speed_m_s,
                    "forward": [float(v) for v in t.forward],
                    "reverse": [float(v) for v in t.reverse],
                    "surge_capacity_n": t.surge_capacity_n,
                    "bollard_surge_capacity_n": t.bollard_surge_capacity_n,
                }
                for t in self.thrust_left
            ],
            "top_speeds_m_s": dict(zip(("surge", "sway", "heave"), map(_finite, self.top_speeds_m_s))),
            "findings": [f.to_dict() for f in self.findings],
        }


# ----------------------------------------------------------------------------------------------------
# Pure pieces, arrays in and out (the optimiser calls them per candidate).


def bounded_allocation(
    B: FloatArray, f_min: FloatArray, f_max: FloatArray, tau: FloatArray, reference_length_m: float
) -> tuple[FloatArray, bool]:
    """Return (thrusts (N,), whether they make τ) minimising ‖W^½(Bf − τ)‖² over the box (module docstring).

    A regulariser of 1e-9 of the mean curvature keeps the QP strictly convex; proximal passes remove its
    bias (Rockafellar 1976), so the result is the exact bounded least-squares solution, least-norm among
    equals.
    """
    B = np.ascontiguousarray(B, dtype=float)
    n = B.shape[1]
    w = np.array([1.0, 1.0, 1.0, *(3 * [1.0 / reference_length_m**2])])
    btw = np.ascontiguousarray(B.T * w[None, :])
    H = btw @ B
    eps = _REGULARIZATION * (float(np.trace(H)) / n if np.trace(H) > 0.0 else 1.0)
    H = np.ascontiguousarray(H + eps * np.eye(n))
    c0 = -btw @ np.asarray(tau, dtype=float)
    lo = np.ascontiguousarray(np.minimum(f_min, 0.0), dtype=float)
    hi = np.ascontiguousarray(np.maximum(f_max, 0.0), dtype=float)
    f = np.zeros(n)
    state, fwork, iwork = new_workspace(n)
    it = solve_box_qp(H, c0, lo, hi, f, state, fwork, iwork, default_max_iterations(n), False)
    for _ in range(_REFINEMENTS):
        if it < 0:
            break
        it = solve_box_qp(
            H,
            np.ascontiguousarray(c0 - eps * f),
            lo,
            hi,
            f,
            state,
            fwork,
            iwork,
            default_max_iterations(n),
            True,
        )
    if it < 0:
        raise RuntimeError(f"box QP failed with code {it}; H is positive definite by construction")
    sw = np.sqrt(w)
    scale = max(
        float(np.max(np.abs(tau) * sw)), float((np.abs(B * f[None, :]).sum(axis=1) * sw).max(initial=0.0))
    )
    held = bool(np.all(np.abs(tau - B @ f) * sw <= HOLD_REL_TOL * max(scale, 1e-12)))
    return f, held


def _lift_coefficient(alpha: float, table_alpha: FloatArray, table_cl: FloatArray) -> float:
    """C_L at α (rad), as the simulator takes it: odd in α, tapering to 0 at 90° beyond the table."""
    a = abs(alpha)
    last = table_alpha[-1]
    if a >= last:
        cl = (
            table_cl[-1] * (0.5 * math.pi - a) / (0.5 * math.pi - last)
            if last < 0.5 * math.pi
            else table_cl[-1]
        )
    elif a <= table_alpha[0]:
        cl = table_cl[0]
    else:
        cl = float(np.interp(a, table_alpha, table_cl))
    return cl if alpha >= 0.0 else -cl


def steady_wrench(analysis: Analysis, relative_velocity_body: ArrayLike) -> FloatArray:
    """Return the wrench (6,) the thrusters must make to hold the vehicle level at body velocity through the
    water ``relative_velocity_body`` (translation only; ω = 0). See the module docstring for the terms."""
    nu = np.asarray(relative_velocity_body, dtype=float)
    ur, vr, wr = float(nu[0]), float(nu[1]), float(nu[2])
    t = np.zeros(6)
    # Added-mass Coriolis with ω = 0: C_A(ν_r)ν_r = [0; v_r × a], a = (M_A ν_r)[0:3].
    a = analysis.added_mass[:3, :3] @ nu[:3]
    t[3:] -= np.cross(nu[:3], a)
    # Damping at the drag centres.
    d_lin = -analysis.linear_damping
    d_quad = -analysis.quadratic_damping
    c = analysis.hull.drag_centres_m
    fx = -(d_lin[0] + d_quad[0] * abs(ur)) * ur
    fy = -(d_lin[1] + d_quad[1] * abs(vr)) * vr
    fz = -(d_lin[2] + d_quad[2] * abs(wr)) * wr
    t[:3] += (fx, fy, fz)
    t[3] += -c[1, 2] * fy + c[2, 1] * fz
    t[4] += c[0, 2] * fx - c[2, 0] * fz
    t[5] += -c[0, 1] * fx + c[1, 0] * fy
    # Lift from a given table, the excess over D's normal component, at the surge drag centre.
    if analysis.lift_drag_given:
        table = analysis.lift_drag
        speed = math.hypot(ur, wr)
        if speed > 1e-9:
            ref_area = table.reference_area_m2 or analysis.hull.reference_area_m2
            half_rho_area = 0.5 * analysis.design.water.density_kg_m3 * ref_area
            s = 1.0 if ur >= 0.0 else -1.0
            alpha = math.atan2(wr, abs(ur))
            cl = _lift_coefficient(alpha, np.radians(table.alpha_deg), np.asarray(table.lift_coefficient))
            lift_x, lift_z = half_rho_area * speed * cl * s * wr, -half_rho_area * speed * cl * abs(ur)
            nx, nz = s * wr / speed, -abs(ur) / speed
            along = fx * nx + fz * nz
            lx, lz = lift_x - along * nx, lift_z - along * nz
            t[0] += lx
            t[2] += lz
            t[3] += c[0, 1] * lz
            t[4] += c[0, 2] * lx - c[0, 0] * lz
            t[5] -= c[0, 1] * lx
    # Restoring at level attitude: net weight down, and the moments of W at the CG and B at the CB.
    hs = analysis.hydrostatics
    w_n, b_n = hs.weight_n, hs.buoyancy_n
    rg, rb = analysis.mass.centre_of_gravity_m, analysis.centre_of_buoyancy_m
    t[2] += w_n - b_n
    t[3] += rg[1] * w_n - rb[1] * b_n
    t[4] += -rg[0] * w_n + rb[0] * b_n
    return -t


def thruster_curves(analysis: Analysis) -> tuple[tuple[VoltageCurve | None, ...], tuple[float | None, ...]]:
    """Return each thruster's curve at the voltage it runs at, and that voltage (None: no curve)."""
    supply = analysis.design.electrical.voltage_v
    curves: list[VoltageCurve | None] = []
    volts: list[float | None] = []
    for t in analysis.design.thrusters:
        entry = catalog.CATALOG.get(t.model) if t.model is not None else None
        v = catalog.model_voltage(entry, supply) if entry is not None else None
        curves.append(None if entry is None or v is None else catalog.voltage_curve(entry.name, v))
        volts.append(v)
    return tuple(curves), tuple(volts)


@dataclass(frozen=True, eq=False)
class Held:
    """How a layout holds one steady state: thrusts, whether they make the wrench, bollard thrusts, power."""

    thrust_n: FloatArray
    held: bool
    shortfall: float
    """‖W^½(τ − Bf)‖ of what the thrusters cannot make (N; moments over L)."""
    thrust_min_n: FloatArray
    thrust_max_n: FloatArray
    bollard_thrust_n: FloatArray
    power_w: FloatArray | None
    total_power_w: float | None


@dataclass(frozen=True, eq=False)
class PowerLayout:
    """What every case of one layout shares: matrix, jet-deducted limits, diameters, curves.

    Build it with ``of(analysis)``, or from arrays (the optimiser, per candidate).
    """

    B: FloatArray
    positions: FloatArray
    directions: FloatArray
    f_max: FloatArray
    f_min: FloatArray
    jet_forward: FloatArray
    jet_reverse: FloatArray
    diameters: FloatArray
    j0: FloatArray
    curves: tuple[VoltageCurve | None, ...]
    reference_length_m: float

    @classmethod
    def of(cls, analysis: Analysis) -> PowerLayout:
        """Return the layout of an analysed design (its jet-deducted limits and curves)."""
        d = analysis.design
        ones = np.ones(len(d.thrusters))
        jets = analysis.jets
        curves, _ = thruster_curves(analysis)
        j0 = [
            catalog.CATALOG[t.model].zero_thrust_advance_ratio
            if t.model in catalog.CATALOG
            else catalog.ASSUMED_J0
            for t in d.thrusters
        ]
        return cls(
            B=analysis.allocation_matrix,
            positions=np.array([t.position_m for t in d.thrusters], dtype=float),
            directions=np.array([t.direction for t in d.thrusters], dtype=float),
            f_max=np.asarray(analysis.thrust_max_n),
            f_min=np.asarray(analysis.thrust_min_n),
            jet_forward=ones if jets is None else np.asarray(jets.forward_ratio),
            jet_reverse=ones if jets is None else np.asarray(jets.reverse_ratio),
            diameters=propeller_diameters(d),
            j0=np.array(j0, dtype=float),
            curves=curves,
            reference_length_m=analysis.reference_length_m,
        )

    def full_speeds(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Full-throttle shaft speeds (rev/s) and bollard thrusts (N), forward and reverse; NaN without a curve."""
        nf, nr, tf, tr = (np.full(len(self.curves), np.nan) for _ in range(4))
        for i, c in enumerate(self.curves):
            if c is not None:
                nf[i], nr[i] = c.full_throttle_speed_rps
                tf[i], tr[i] = c.max_forward_n, c.max_reverse_n
        return nf, nr, tf, tr

    def limits_at(self, nu_r: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Return (f_min, f_max, V_a forward, V_a reverse) at relative velocity ν_r."""
        va_f, va_r = advance_speeds(nu_r, self.positions, self.directions)
        nf, nr, _, _ = self.full_speeds()
        keep_f = np.where(
            np.isnan(nf), 1.0, thrust_left(va_f, np.nan_to_num(nf, nan=1.0), self.diameters, self.j0)
        )
        keep_r = np.where(
            np.isnan(nr), 1.0, thrust_left(va_r, np.nan_to_num(nr, nan=1.0), self.diameters, self.j0)
        )
        return self.f_min * keep_r, self.f_max * keep_f, va_f, va_r

    def hold(self, tau: FloatArray, nu_r: FloatArray) -> Held:
        """Allocate the wrench ``tau`` at relative velocity ``nu_r`` and price it (the module docstring)."""
        f_min, f_max, va_f, va_r = self.limits_at(nu_r)
        f, held = bounded_allocation(self.B, f_min, f_max, tau, self.reference_length_m)
        w = np.array([1.0, 1.0, 1.0, *(3 * [1.0 / self.reference_length_m])])
        shortfall = float(np.linalg.norm((np.asarray(tau) - self.B @ f) * w))
        nf, nr, tf, tr = self.full_speeds()
        forward = f >= 0.0
        jet = np.where(forward, self.jet_forward, self.jet_reverse)
        prop = np.abs(f) / np.maximum(jet, 1e-12)
        bollard = np.where(
            np.isnan(nf),
            prop,
            bollard_equivalent(
                prop,
                np.where(forward, va_f, va_r),
                np.nan_to_num(np.where(forward, tf, tr), nan=1.0),
                np.nan_to_num(np.where(forward, nf, nr), nan=1.0),
                self.diameters,
                self.j0,
            ),
        )
        power = total = None
        curves = [c for c in self.curves if c is not None]
        if len(curves) == len(self.curves):
            power = np.array(
                [
                    float(c.power_for_thrust(np.array(math.copysign(b, fi))))
                    for c, b, fi in zip(curves, bollard, f)
                ]
            )
            total = float(power.sum())
        return Held(f, held, shortfall, f_min, f_max, bollard, power, total)


def power_case(
    analysis: Analysis, name: str, kind: CaseKind, speed_m_s: float, *, _layout: PowerLayout | None = None
) -> PowerCase:
    """Return one steady case of ``analysis`` with the water flowing past at ``speed_m_s`` from ahead."""
    lay = _layout or PowerLayout.of(analysis)
    nu_r = np.array([speed_m_s, 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = steady_wrench(analysis, nu_r)
    h = lay.hold(tau, nu_r)
    f, held, f_min, f_max, bollard, power, total = (
        h.thrust_n,
        h.held,
        h.thrust_min_n,
        h.thrust_max_n,
        h.bollard_thrust_n,
        h.power_w,
        h.total_power_w,
    )
    e = analysis.design.electrical
    endurance = thrusters_only = None
    if e.battery is not None and total is not None:
        load = total + e.hotel_load_w
        endurance = e.battery.energy_wh / load if load > 0.0 else math.inf
        thrusters_only = e.battery.energy_wh / total if total > 0.0 else math.inf
    for arr in (tau, f, f_max, f_min, bollard) + ((power,) if power is not None else ()):
        arr.setflags(write=False)
    return PowerCase(
        name=name,
        kind=kind,
        speed_m_s=float(speed_m_s),
        wrench=tau,
        thrust_n=f,
        thrust_max_n=f_max,
        thrust_min_n=f_min,
        held=held,
        bollard_thrust_n=bollard,
        power_w=power,
        total_power_w=total,
        endurance_h=endurance,
        endurance_thrusters_only_h=thrusters_only,
    )


def _top_speed(analysis: Analysis, lay: PowerLayout, axis: int) -> float:
    """The largest steady speed along +e_axis at which the wrench to hold it level is still made (m/s)."""

    def holds(u: float) -> bool:
        nu = np.zeros(6)
        nu[axis] = u
        f_min, f_max, _, _ = lay.limits_at(nu)
        return bounded_allocation(lay.B, f_min, f_max, steady_wrench(analysis, nu), lay.reference_length_m)[1]

    if not holds(0.0):
        return 0.0
    hi = 0.5
    while holds(hi):
        hi *= 2.0
        if hi > 64.0:
            return math.inf
    lo = 0.0
    for _ in range(TOP_SPEED_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return lo


def performance(analysis: Analysis) -> Performance:
    """Return the power report of ``analysis`` (the module docstring says what each figure is)."""
    lay = PowerLayout.of(analysis)
    settings = analysis.design.analysis
    hover = power_case(analysis, "hover", "hover", 0.0, _layout=lay)
    station = tuple(
        power_case(analysis, f"station keeping {u:g} m/s", "station-keeping", u, _layout=lay)
        for u in settings.currents_m_s
    )
    transit = tuple(
        power_case(analysis, f"transit {u:g} m/s", "transit", u, _layout=lay) for u in settings.speeds_m_s
    )
    left = []
    bollard_env = analysis.envelope
    for u in settings.speeds_m_s:
        nu = np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0])
        f_min, f_max, _, _ = lay.limits_at(nu)
        env = wrench_envelope(lay.B, f_min, f_max, reference_length_m=lay.reference_length_m)
        left.append(
            ThrustLeft(
                float(u),
                np.divide(f_max, lay.f_max, out=np.ones_like(f_max), where=lay.f_max != 0.0),
                np.divide(f_min, lay.f_min, out=np.ones_like(f_min), where=lay.f_min != 0.0),
                float(env.max_wrench[0, 1]),
                float(bollard_env.max_wrench[0, 1]),
            )
        )
    tops = tuple(_top_speed(analysis, lay, k) for k in range(3))
    e = analysis.design.electrical
    findings: list[Finding] = []
    for case in (hover, *station):
        if not case.held:
            achieved = lay.B @ case.thrust_n
            findings.append(
                Finding(
                    "cannot-hold-station",
                    "warning",
                    f"cannot hold {case.name}: the thrusters make at most {np.linalg.norm(achieved[:3]):.3g} N of "
                    f"the {np.linalg.norm(case.wrench[:3]):.3g} N needed (thrust falls with the inflow)",
                    {"speed_m_s": case.speed_m_s, "needed_n": float(np.linalg.norm(case.wrench[:3]))},
                )
            )
    _, volts = thruster_curves(analysis)
    return Performance(
        voltages_v=volts,
        hover=hover,
        station_keeping=station,
        transit=transit,
        thrust_left=tuple(left),
        top_speeds_m_s=tops,  # type: ignore[arg-type]
        battery_energy_wh=None if e.battery is None else e.battery.energy_wh,
        hotel_load_w=e.hotel_load_w,
        findings=tuple(findings),
    )
