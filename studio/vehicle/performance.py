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

The thrusts come from the studio's allocation (``allocation``, Fossen 2021 §11.2): the wrench first —
min ‖W^½(Bf − τ)‖² over f_min ≤ f ≤ f_max, W = diag(1, 1, 1, 1/L², 1/L², 1/L²) — and among the thrusts that
make it, by default (``least-power``) those that draw least electrical power, priced on each thruster's
curve at its voltage, its jet shares and its inflow (``studio.physics.power_allocation``, the function the
simulator, the live studio and the optimiser use too); ``least-norm`` takes the least-norm ones instead
(``bounded_allocation``, solved by ``studio.physics.box_qp`` with a vanishing regulariser), as the studio
did before. A layout with a thruster that has no curve has no power to minimise and takes least-norm. Each
case says which thrusters carry the load and why the others do not (``PowerCase.load``). The bounds are each thruster's limits after jet obstruction
(``studio.vehicle.jets``) and after advance speed: at inflow V_a a thruster at full throttle keeps
1 − V_a/(n_max·D·J₀) of its thrust (``studio.physics.propeller``). Each thrust is then turned back into the
bollard thrust of the same command (divided by its jet share, and through the bilinear model at its
inflow), and the curve at the design's supply voltage (``studio.vehicle.catalog``) gives its electrical
power. A thruster without a curve has no power figure, and neither has any case it is part of.

Endurance is the battery's usable energy over the thrusters' power plus the hotel load (and, for
comparison, over the thrusters' power alone).

A level attitude the vehicle cannot keep is said: where the thrusters make no pure pitch (or yaw) moment,
only the vehicle's own stability holds it level, and above the speed where straight motion turns open-loop
unstable in that plane (``Analysis.open_loop``) nothing does. Each case above it carries why
(``PowerCase.level``), the report a ``cannot-stay-level`` finding, and ``Performance.level_limit`` the speed
(``level_limit``); the figures stay those of the level attitude, which is what they are said to be.

What a case is computed from is kept by content (``studio.physics.memo``), never by identity: each thruster's
power-table branch per curve, jet share and inflow, the QP matrices per B, each held case per layout, wrench
and inflow, the top speeds per layout and steady-wrench inputs, and within a case each distinct least-power
solve. A drag rebuilds only the moved thruster's branches; a layout seen before (a release, an undo, a new
tab) has its whole report from the memos; the numbers are those computed afresh
(``tests/test_incremental_analysis.py``). Each candidate of the least-power search is priced and tested in a
small compiled loop (``studio.physics.report_kernels``) that gives numpy's bits, or asks numpy where its
rounding could decide otherwise; the report's numbers are those of the numpy computation
(``tests/test_report_bits.py``). The top-speed searches step by secants on how far the wrench is
missed and end on the 40-step bisection's speed (``edge_top_speed``), each step settled from the first
box-QP solve where that decides it (``makes_wrench``), with the answer the full computation gives.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.findings import Finding
from studio.physics.box_qp import default_max_iterations, new_workspace, solve_box_qp
from studio.physics.envelope import wrench_envelope
from studio.physics.memo import ContentMemo, array_key
from studio.physics.power_allocation import Allocation, least_power, new_reweight_memo
from studio.physics.propeller import advance_speeds, bollard_equivalent, delivered_thrust, thrust_left
from studio.physics.report_kernels import hold_verdict, price_thrusts
from studio.physics.thruster_curve import VoltageCurve
from studio.vehicle import catalog
from studio.vehicle.jets import propeller_diameters

if TYPE_CHECKING:
    from studio.vehicle.analysis import Analysis
    from studio.vehicle.design import Design, Thruster

__all__ = [
    "Held",
    "LevelLimit",
    "Performance",
    "PowerCase",
    "PowerLayout",
    "ThrustLeft",
    "bounded_allocation",
    "level_limit",
    "makes_wrench",
    "performance",
    "power_case",
    "steady_wrench",
    "thruster_curve",
    "thruster_curves",
]

FloatArray = NDArray[np.float64]
CaseKind = Literal["hover", "station-keeping", "transit"]
#: A wrench counts as held when the weighted residual is below this share of the weighted wrench scale.
HOLD_REL_TOL = 1e-6
#: Bisection steps for a steady top speed (relative accuracy ≈ 2⁻⁴⁰).
TOP_SPEED_STEPS = 40
#: Secant steps ``edge_top_speed`` takes at most before it bisects what is left.
_SECANT_STEPS = 16
_REGULARIZATION = 1e-9
#: A least-power thrust below this share of the largest is a trace the reweighting left; it is tried off.
_IDLE_SHARE = 0.02
_REFINEMENTS = 6
#: The key of a cold start (no warm start) in ``PowerLayout._least_power``'s solve memo.
_NO_START = np.zeros(0)
#: numpy's ufuncs, called through their methods (``_abs(x).max()``, ``_add_rows(x, axis=1)``) where the hold
#: tests ask them: the same reductions as ``np.max``/``np.sum``, without the wrappers' cost.
_abs = np.abs
_add_rows = np.add.reduce


@dataclass(frozen=True)
class LevelLimit:
    """The speed ahead above which the vehicle cannot stay level: ``plane`` (pitch or yaw) is a moment the
    thrusters cannot make on its own (``AllocationReport.uncontrollable_dofs``), and its straight motion is
    open-loop unstable above ``stable_up_to_m_s`` (``Analysis.open_loop``: the Munk moment outgrows the
    restoring moment and the fins), so nothing holds the vehicle level there: it pitches (or yaws) away,
    as the simulator's departure watch finds (``studio.sim.departure``)."""

    plane: str
    stable_up_to_m_s: float

    def exceeded_by(self, speed_m_s: float) -> bool:
        """Whether the vehicle cannot stay level at ``speed_m_s`` ahead: the one test every case, the surge
        top speed and the report's line ask."""
        return speed_m_s > self.stable_up_to_m_s

    def text(self, speed_m_s: float) -> str:
        """Say why the vehicle cannot stay level at ``speed_m_s`` (above the limit), with the numbers."""
        p = self.plane
        return (
            f"cannot stay level at {speed_m_s:g} m/s: {p} is open-loop unstable above "
            f"{self.stable_up_to_m_s:.3g} m/s and the thrusters make no pure {p} moment, so these figures are "
            "for a level attitude it does not keep"
        )


def level_limit(analysis: Analysis) -> LevelLimit | None:
    """The lowest speed ahead at which a plane the thrusters cannot control turns open-loop unstable, or
    None (every such plane stable at every speed, or pitch and yaw both controllable). A layout that
    controls pitch and yaw never asks for the open-loop analysis here."""
    lost = analysis.allocation.uncontrollable_dofs
    if "pitch" not in lost and "yaw" not in lost:
        return None
    found: LevelLimit | None = None
    for plane in (analysis.open_loop.pitch, analysis.open_loop.yaw):
        limit = plane.stable_up_to_m_s
        if plane.plane in lost and math.isfinite(limit) and (found is None or limit < found.stable_up_to_m_s):
            found = LevelLimit(plane.plane, float(limit))
    return found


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
    allocation: Allocation = "least-norm"
    """How the thrusts were chosen among those that make the wrench."""
    load: str = ""
    """Which thrusters carry the load and why the others do not, in words."""
    level: str = ""
    """Empty, or why the vehicle cannot stay level at this speed (``level_limit``): the figures are then
    for a level attitude it does not keep."""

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
            "allocation": self.allocation,
            "load": self.load,
            "level": self.level or None,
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
    """Steady top speed ahead, to starboard and down, attitude held, thrust falling with advance speed: the
    fastest held speed on the grid hi·2⁻⁴⁰ (hi the first of 0.5, 1, 2, … 64 m/s that is not held), so
    within 6e-11 m/s below the edge; inf when 64 m/s is held, 0 when rest is not."""
    battery_energy_wh: float | None
    hotel_load_w: float
    findings: tuple[Finding, ...]
    level_limit: LevelLimit | None = None
    """The speed ahead above which the vehicle cannot stay level, and why; None when it can at any speed
    its thrusters make (``level_limit``)."""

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
            "level_limit": (
                None
                if self.level_limit is None
                else {
                    "plane": self.level_limit.plane,
                    "stable_up_to_m_s": _finite(self.level_limit.stable_up_to_m_s),
                }
            ),
        }


# ----------------------------------------------------------------------------------------------------
# Pure pieces, arrays in and out (the optimiser calls them per candidate).


def _qp_matrices(B: FloatArray, reference_length_m: float) -> tuple[FloatArray, FloatArray, float]:
    """Return (BᵀW, H = BᵀWB + εI, ε) of the bounded least-squares QP (``bounded_allocation``)."""
    B = np.ascontiguousarray(B, dtype=float)
    n = B.shape[1]
    w = np.array([1.0, 1.0, 1.0, *(3 * [1.0 / reference_length_m**2])])
    btw = np.ascontiguousarray(B.T * w[None, :])
    H = btw @ B
    eps = _REGULARIZATION * (float(np.trace(H)) / n if np.trace(H) > 0.0 else 1.0)
    H = np.ascontiguousarray(H + eps * np.eye(n))
    for arr in (btw, H):
        arr.setflags(write=False)
    return btw, H, eps


def bounded_allocation(
    B: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    tau: FloatArray,
    reference_length_m: float,
    *,
    _qp: tuple[FloatArray, FloatArray, float] | None = None,
) -> tuple[FloatArray, bool]:
    """Return (thrusts (N,), whether they make τ) minimising ‖W^½(Bf − τ)‖² over the box (module docstring).

    A regulariser of 1e-9 of the mean curvature keeps the QP strictly convex; proximal passes remove its
    bias (Rockafellar 1976), so the result is the exact bounded least-squares solution, least-norm among
    equals. ``_qp`` is ``_qp_matrices(B, reference_length_m)`` when the caller keeps it (a layout's many
    cases share it). The passes stop at the first that changes nothing, byte for byte (the rest would
    repeat it), so the result is that of all ``_REFINEMENTS`` passes.
    """
    B = np.ascontiguousarray(B, dtype=float)
    btw, H, eps = _qp_matrices(B, reference_length_m) if _qp is None else _qp
    c0 = -btw @ np.asarray(tau, dtype=float)
    lo = np.ascontiguousarray(np.minimum(f_min, 0.0), dtype=float)
    hi = np.ascontiguousarray(np.maximum(f_max, 0.0), dtype=float)
    f = _bounded_solve(H, c0, eps, lo, hi)
    return f, _holds(B, f, tau, reference_length_m)


def _bounded_solve(H: FloatArray, c0: FloatArray, eps: float, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """``bounded_allocation``'s thrusts from its QP (H, linear term c0, regulariser eps) and clipped box: a
    cold box-QP solve, then the proximal passes."""
    n = c0.size
    f = np.zeros(n)
    state, fwork, iwork = new_workspace(n)
    it = solve_box_qp(H, c0, lo, hi, f, state, fwork, iwork, default_max_iterations(n), False)
    _proximal_passes(H, c0, eps, lo, hi, f, state, fwork, iwork, it)
    return f


def _proximal_passes(
    H: FloatArray,
    c0: FloatArray,
    eps: float,
    lo: FloatArray,
    hi: FloatArray,
    f: FloatArray,
    state: NDArray[np.int64],
    fwork: FloatArray,
    iwork: NDArray[np.int64],
    it: int,
) -> None:
    """Run ``bounded_allocation``'s proximal passes on f in place, after the first solve returned ``it``
    into these work arrays; raise when a solve failed."""
    steps = default_max_iterations(f.size)
    after: tuple[bytes, ...] | None = None
    for _ in range(_REFINEMENTS):
        if it < 0:
            break
        # (What a pass starts from is what the last one left: nothing touches the arrays in between.)
        before = _snapshot(f, state, fwork, iwork) if after is None else after
        it = solve_box_qp(H, np.ascontiguousarray(c0 - eps * f), lo, hi, f, state, fwork, iwork, steps, True)
        if it < 0:
            break
        after = _snapshot(f, state, fwork, iwork)
        if after == before:
            # A fixed point, byte for byte: the next pass would take exactly these inputs (the thrusts, the
            # linear term made from them, the work arrays) into the deterministic kernel and give exactly
            # this again, so every remaining pass is this one (most solves get there after one or two).
            break
    if it < 0:
        raise RuntimeError(f"box QP failed with code {it}; H is positive definite by construction")


def _snapshot(*arrays: np.ndarray) -> tuple[bytes, ...]:
    """Every byte of the kernel's inputs and work arrays (signed zeros and NaN payloads included)."""
    return tuple([a.tobytes() for a in arrays])


def makes_wrench(
    B: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    tau: FloatArray,
    reference_length_m: float,
    qp: tuple[FloatArray, FloatArray, float],
) -> bool:
    """Return ``bounded_allocation(B, f_min, f_max, tau, L, _qp=qp)[1]``, settled by its first QP solve where
    that alone decides it (the top-speed searches ask only this, about forty times per axis).

    The first solve f₁ minimises ‖r(f)‖² + ε‖f‖² over the box (r = W^½(Bf − τ)), and each proximal pass
    after it minimises ‖r‖² + ε‖f − f_prev‖², so ‖r‖ never grows from f₁ to the final f (Rockafellar 1976).
    Every component of the final residual is then at most ‖r(f₁)‖: when that is below half the hold
    tolerance of τ's own scale (the smallest the test's scale can be), the answer is yes. And optimality of
    f₁ gives ‖r_final‖² ≥ ‖r(f₁)‖² − ε·Σ max(f_min², f_max²), some component of the final residual is at
    least ‖r_final‖/√6: when that exceeds twice the tolerance of the largest scale any thrusts in the box
    could give, the answer is no. Between the two (wrenches within about 1e-6 of the edge of what the
    layout can make) the full computation decides, so the answer is always the one it gives.
    """
    return _wrench_miss(B, f_min, f_max, tau, reference_length_m, qp)[0]


def _wrench_miss(
    B: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    tau: FloatArray,
    reference_length_m: float,
    qp: tuple[FloatArray, FloatArray, float],
    abs_b: FloatArray | None = None,
) -> tuple[bool, float]:
    """Return (``makes_wrench``'s answer, by how much the thrusts it decided on miss the hold test).

    The miss is max_k |τ − Bf|_k·√W_k − HOLD_REL_TOL·scale with ``_holds``'s scale, at the thrusts the answer
    was decided from (the first QP solve's, or the full allocation's near the edge): positive where the
    wrench is not made, growing with the distance past the edge. Only the top-speed search reads it, to
    place its next step; the answer is always the first element. ``abs_b`` is |B| when the caller keeps it
    (a top-speed search asks a dozen speeds of one layout).
    """
    btw, H, eps = qp
    B = np.ascontiguousarray(B, dtype=float)
    n = B.shape[1]
    tau = np.asarray(tau, dtype=float)
    lo = np.ascontiguousarray(np.minimum(f_min, 0.0), dtype=float)
    hi = np.ascontiguousarray(np.maximum(f_max, 0.0), dtype=float)
    f = np.zeros(n)
    state, fwork, iwork = new_workspace(n)
    c0 = -btw @ tau
    it = solve_box_qp(H, c0, lo, hi, f, state, fwork, iwork, default_max_iterations(n), False)
    if it >= 0:
        sw = _root_weights(reference_length_m)
        weighted = (tau - B @ f) * sw
        residual_sq = float(weighted @ weighted)
        tau_scale = max(float((_abs(tau) * sw).max()), 1e-12)
        if math.sqrt(residual_sq) <= 0.5 * HOLD_REL_TOL * tau_scale:
            return True, -math.inf
        reach = np.maximum(-lo, hi)
        box = (_abs(B) if abs_b is None else abs_b) @ reach
        box_scale = max(tau_scale, float((box * sw).max(initial=0.0)))
        floor_sq = residual_sq - eps * float(reach @ reach)
        if floor_sq > 0.0 and math.sqrt(floor_sq / 6.0) > 2.0 * HOLD_REL_TOL * box_scale:
            return False, _miss(B, f, tau, reference_length_m)
    # Undecided: the rest of ``bounded_allocation``, from the very first solve it would make (same inputs,
    # same fresh work arrays, so the same bits).
    _proximal_passes(H, c0, eps, lo, hi, f, state, fwork, iwork, it)
    return _holds(B, f, tau, reference_length_m), _miss(B, f, tau, reference_length_m)


@functools.lru_cache(maxsize=64)
def _root_weights(reference_length_m: float) -> FloatArray:
    """W^½ = diag(1, 1, 1, 1/L, 1/L, 1/L) of the allocation's wrench weights, read-only."""
    sw = np.sqrt(np.array([1.0, 1.0, 1.0, *(3 * [1.0 / reference_length_m**2])]))
    sw.setflags(write=False)
    return sw


def _miss(B: FloatArray, f: FloatArray, tau: FloatArray, reference_length_m: float) -> float:
    """``_holds``'s test as a number: max_k |τ − Bf|_k·√W_k − HOLD_REL_TOL·scale (positive: not made)."""
    sw = _root_weights(reference_length_m)
    return float((_abs(tau - B @ f) * sw).max()) - HOLD_REL_TOL * _hold_scale(B, f, tau, sw)


def _holds(B: FloatArray, f: FloatArray, tau: FloatArray, reference_length_m: float) -> bool:
    """Whether B f makes τ within HOLD_REL_TOL of the weighted wrench scale.

    Asked about 100 times per report: a compiled loop answers where its rounding cannot decide otherwise
    (``report_kernels.hold_verdict``), numpy's arithmetic (``_holds_numpy``, the definition) elsewhere.
    """
    sw = _root_weights(reference_length_m)
    B = np.ascontiguousarray(B, dtype=float)
    f = np.ascontiguousarray(f, dtype=float)
    tau = np.ascontiguousarray(tau, dtype=float)
    verdict = hold_verdict(B, f, tau, sw)
    return verdict == 1 if verdict >= 0 else _holds_numpy(B, f, tau, sw)


def _holds_numpy(B: FloatArray, f: FloatArray, tau: FloatArray, sw: FloatArray) -> bool:
    """``_holds`` in numpy's arithmetic, with W^½ given."""
    return bool((_abs(tau - B @ f) * sw <= HOLD_REL_TOL * _hold_scale(B, f, tau, sw)).all())


def _hold_scale(B: FloatArray, f: FloatArray, tau: FloatArray, sw: FloatArray) -> float:
    """The weighted wrench scale the hold test measures its residual against: the larger of τ and of the
    thrusts' summed contributions to each axis, weighted by W^½, at least 1e-12."""
    scale = max(float((_abs(tau) * sw).max()), float((_add_rows(_abs(B * f), axis=1) * sw).max(initial=0.0)))
    return max(scale, 1e-12)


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
    # The sums on Python's floats (the report asks about 40 wrenches; numpy's scalars cost more): each is
    # the same IEEE operation, in the same order, from zero, as on an array of zeros.
    t0 = t1 = t2 = t3 = t4 = t5 = 0.0
    # Added-mass Coriolis with ω = 0: C_A(ν_r)ν_r = [0; v_r × a], a = (M_A ν_r)[0:3].
    a0, a1, a2 = (analysis.added_mass[:3, :3] @ nu[:3]).tolist()
    # v_r × a written out (np.cross costs ~25 µs on two 3-vectors; the same products and differences).
    t3 -= vr * a2 - wr * a1
    t4 -= wr * a0 - ur * a2
    t5 -= ur * a1 - vr * a0
    # Damping at the drag centres.
    d_lin = (-analysis.linear_damping).tolist()
    d_quad = (-analysis.quadratic_damping).tolist()
    c = np.asarray(analysis.hull.drag_centres_m, dtype=float).tolist()
    fx = -(d_lin[0] + d_quad[0] * abs(ur)) * ur
    fy = -(d_lin[1] + d_quad[1] * abs(vr)) * vr
    fz = -(d_lin[2] + d_quad[2] * abs(wr)) * wr
    t0 += fx
    t1 += fy
    t2 += fz
    t3 += -c[1][2] * fy + c[2][1] * fz
    t4 += c[0][2] * fx - c[2][0] * fz
    t5 += -c[0][1] * fx + c[1][0] * fy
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
            t0 += lx
            t2 += lz
            t3 += c[0][1] * lz
            t4 += c[0][2] * lx - c[0][0] * lz
            t5 -= c[0][1] * lx
    # Restoring at level attitude: net weight down, and the moments of W at the CG and B at the CB.
    hs = analysis.hydrostatics
    w_n, b_n = float(hs.weight_n), float(hs.buoyancy_n)
    rg = np.asarray(analysis.mass.centre_of_gravity_m, dtype=float).tolist()
    rb = np.asarray(analysis.centre_of_buoyancy_m, dtype=float).tolist()
    t2 += w_n - b_n
    t3 += rg[1] * w_n - rb[1] * b_n
    t4 += -rg[0] * w_n + rb[0] * b_n
    return np.array([-t0, -t1, -t2, -t3, -t4, -t5])


def thruster_curve(design: Design, thruster: Thruster) -> tuple[VoltageCurve | None, float | None]:
    """Return ``thruster``'s curve (catalog model or the design's own) at the voltage it runs at, and that
    voltage; (None, None) without a model that has a curve."""
    entry = catalog.resolve(thruster.model, design.thruster_curves)
    v = catalog.model_voltage(entry, design.electrical.voltage_v) if entry is not None else None
    return (None if entry is None or v is None else catalog.curve_at(entry, v)), v


def thruster_curves(analysis: Analysis) -> tuple[tuple[VoltageCurve | None, ...], tuple[float | None, ...]]:
    """Return each thruster's curve at the voltage it runs at, and that voltage (None: no curve)."""
    pairs = [thruster_curve(analysis.design, t) for t in analysis.design.thrusters]
    return tuple(c for c, _ in pairs), tuple(v for _, v in pairs)


def _power_branch(
    c: VoltageCurve,
    sign: float,
    share: float,
    va: float,
    t_max: float,
    n_max: float,
    diameter_m: float,
    j0: float,
) -> tuple[FloatArray, FloatArray]:
    """One branch (forward: sign 1, reverse: −1) of ``PowerLayout.power_tables``: delivered thrust and power
    at advance speed ``va``, read-only (kept by content and shared)."""
    table_n, table_w = (
        (c.forward_thrust_n, c.forward_power_w) if sign > 0.0 else (c.reverse_thrust_n, c.reverse_power_w)
    )
    got = share * delivered_thrust(np.asarray(table_n), va, t_max, n_max, diameter_m, j0)
    keep = np.concatenate([[True], got[1:] > np.maximum.accumulate(got)[:-1]])
    t, w = got[keep], np.asarray(table_w)[keep]
    t[0], w[0] = 0.0, 0.0
    # Against an inflow the smallest thrust already takes the command that holds the propeller against it
    # (bollard T_max·a², ``propeller.bollard_equivalent`` at zero): from just above zero it costs that
    # command's power.
    start = float(bollard_equivalent(0.0, va, t_max, n_max, diameter_m, j0))
    if start > 0.0 and t.size > 1:
        t = np.concatenate([[0.0, 1e-6 * t[1]], t[1:]])
        # (On its own branch: the reverse one's start was read on the forward curve.)
        w = np.concatenate([[0.0, float(c.power_for_thrust(np.array(sign * start)))], w[1:]])
    for arr in (t, w):
        arr.setflags(write=False)
    return t, w


def _assemble_tables(
    branches: list[tuple[FloatArray, FloatArray]],
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Pad the branches (two per thruster) into the (N, 2, m) tables of ``studio.physics.power_allocation``."""
    m = max(t.size for t, _ in branches) + 1
    n = len(branches) // 2
    # All rows at once (one concatenation, masks in row order): the same numbers as filled into zeros
    # branch by branch, each padding step t[-1] + 1e-9·k an elementwise sum.
    sizes = np.array([t.size for t, _ in branches])
    ends = np.cumsum(sizes) - 1
    flat_n = np.concatenate([t for t, _ in branches])
    flat_w = np.concatenate([w for _, w in branches])
    past = np.arange(m)[None, :] - sizes[:, None]  # ≥ 0 on the padding: its step's index
    real = past < 0
    steps = 1e-9 * np.arange(1, m + 1)
    tn, tw = np.empty((2 * n, m)), np.empty((2 * n, m))
    tn[real], tw[real] = flat_n, flat_w
    pad = ~real
    tn[pad] = (flat_n[ends][:, None] + steps[np.maximum(past, 0)])[pad]
    tw[pad] = np.broadcast_to(flat_w[ends][:, None], (2 * n, m))[pad]
    tn, tw = tn.reshape(n, 2, m), tw.reshape(n, 2, m)
    full = flat_n[ends].reshape(n, 2)
    for arr in (tn, tw, full):
        arr.setflags(write=False)
    return tn, tw, full


#: One branch of the power tables per curve, jet share and inflow (``PowerLayout.power_tables``).
_BRANCH_MEMO: ContentMemo[tuple[FloatArray, FloatArray]] = ContentMemo(maxsize=512)
#: The assembled tables per set of branches.
_TABLES_MEMO: ContentMemo[tuple[FloatArray, FloatArray, FloatArray]] = ContentMemo(maxsize=64)
#: The bounded least-squares QP's matrices per B and reference length (``_qp_matrices``).
_QP_MEMO: ContentMemo[tuple[FloatArray, FloatArray, float]] = ContentMemo(maxsize=32)
#: How a layout holds one steady state, per layout, wrench, inflow and allocation (``PowerLayout.hold``).
_HELD_MEMO: ContentMemo[Held] = ContentMemo(maxsize=128)
#: A layout's power tables per inflow (``PowerLayout.power_tables``).
_LAYOUT_TABLES_MEMO: ContentMemo[tuple[FloatArray, FloatArray, FloatArray]] = ContentMemo(maxsize=64)


def clear_caches() -> None:
    """Forget the power tables, QP matrices, held cases, top speeds and surge capacities kept by content (``studio.vehicle.analysis.clear_caches``)."""
    for memo in (
        _BRANCH_MEMO,
        _TABLES_MEMO,
        _LAYOUT_TABLES_MEMO,
        _QP_MEMO,
        _HELD_MEMO,
        _TOP_SPEED_MEMO,
        _SURGE_CAPACITY_MEMO,
    ):
        memo.clear()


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
    allocation: Allocation = "least-norm"
    least_norm_thrust_n: FloatArray | None = None
    """The least-norm thrusts of the same wrench (for saying why a thruster idles)."""
    least_norm_power_w: FloatArray | None = None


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
        return self._full_speeds

    @functools.cached_property
    def _full_speeds(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        # Once per layout (read-only): every case, every step of the top-speed search and every price
        # asks for them.
        nf, nr, tf, tr = (np.full(len(self.curves), np.nan) for _ in range(4))
        for i, c in enumerate(self.curves):
            if c is not None:
                nf[i], nr[i] = c.full_throttle_speed_rps
                tf[i], tr[i] = c.max_forward_n, c.max_reverse_n
        for arr in (nf, nr, tf, tr):
            arr.setflags(write=False)
        return nf, nr, tf, tr

    @functools.cached_property
    def _curve_speeds(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_], FloatArray, FloatArray]:
        # Which thrusters have no curve (forward, reverse), and the full speeds with 1 where they have none.
        nf, nr, _, _ = self._full_speeds
        out = (np.isnan(nf), np.isnan(nr), np.nan_to_num(nf, nan=1.0), np.nan_to_num(nr, nan=1.0))
        for arr in out:
            arr.setflags(write=False)
        return out

    @functools.cached_property
    def qp(self) -> tuple[FloatArray, FloatArray, float]:
        """The bounded least-squares QP's matrices of this layout (``_qp_matrices``), built once per content
        of B and L (the verdict's hover case and the report's share them)."""
        B, L = self.B, float(self.reference_length_m)
        return _QP_MEMO.get((array_key(np.asarray(B, dtype=float)), L), lambda: _qp_matrices(B, L))

    def limits_at(self, nu_r: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Return (f_min, f_max, V_a forward, V_a reverse) at relative velocity ν_r, read-only (kept per
        layout and ν_r: a report asks each current's twice, for its case and for the thrust left)."""
        nu_r = np.asarray(nu_r, dtype=float)
        return self._limits.get(nu_r.tobytes(), functools.partial(self._limits_at, nu_r))

    def _limits_at(self, nu_r: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``limits_at`` computed afresh."""
        va_f, va_r = advance_speeds(nu_r, self.positions, self.directions)
        no_f, no_r, nf, nr = self._curve_speeds
        keep_f = np.where(no_f, 1.0, thrust_left(va_f, nf, self.diameters, self.j0))
        keep_r = np.where(no_r, 1.0, thrust_left(va_r, nr, self.diameters, self.j0))
        got = (self.f_min * keep_r, self.f_max * keep_f, va_f, va_r)
        for arr in got:
            arr.setflags(write=False)
        return got

    @functools.cached_property
    def _limits(self) -> ContentMemo[tuple[FloatArray, FloatArray, FloatArray, FloatArray]]:
        # ``limits_at``'s answers per ν_r (its bytes) for this layout.
        return ContentMemo(maxsize=16)

    @functools.cached_property
    def _axis_loading(self) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_], FloatArray]:
        # (directions transposed, no curve forward, no curve reverse, n_max·D·J₀ forward and reverse
        # stacked): what ``axis_limits`` needs of the layout, once per layout.
        no_f, no_r, nf, nr = self._curve_speeds
        out = (
            np.ascontiguousarray(np.asarray(self.directions, dtype=float).reshape(-1, 3).T),
            no_f,
            no_r,
            np.stack([nf * self.diameters * self.j0, nr * self.diameters * self.j0]),
        )
        for arr in out:
            arr.setflags(write=False)
        return out

    def axis_limits(self, axis: int, speed_m_s: float) -> tuple[FloatArray, FloatArray]:
        """Return (f_min, f_max) of ``limits_at`` at ν_r = speed·e_axis (axis 0, 1 or 2: pure translation),
        bit for bit, for the top-speed searches that ask it at every step.

        With ω = 0 the velocity at each thruster is v_r itself, and its advance speed u·d_axis is the only
        nonzero product of ``advance_speeds``'s dot product (the others are exact zeros; a zero advance
        speed gives full thrust whatever its sign), so the loading ``propeller.thrust_left`` takes
        (max(V_a, 0)/(n_max·D·J₀), the product in its order) and its clip to [0, 1] are the same numbers.
        The clip is min(max(x, 0), 1): numpy's ``clip`` and the pair differ only on x = −0.0, which 1 − y
        never is (round to nearest gives x − x = +0), and both keep a NaN; where every thruster has a curve
        the choice of 1 for those without is no choice.
        """
        d_t, no_f, no_r, loading = self._axis_loading
        along = speed_m_s * d_t[axis]
        maximum, minimum = np.maximum, np.minimum
        keep_f = minimum(maximum(1.0 - maximum(along, 0.0) / loading[0], 0.0), 1.0)
        keep_r = minimum(maximum(1.0 - maximum(-along, 0.0) / loading[1], 0.0), 1.0)
        if self._some_without_curve:
            keep_f, keep_r = np.where(no_f, 1.0, keep_f), np.where(no_r, 1.0, keep_r)
        return self.f_min * keep_r, self.f_max * keep_f

    @functools.cached_property
    def _some_without_curve(self) -> bool:
        # Whether a thruster has no curve in some direction (``axis_limits`` then keeps its full thrust).
        no_f, no_r, _, _ = self._curve_speeds
        return bool(no_f.any() or no_r.any())

    @property
    def has_power(self) -> bool:
        """Whether every thruster has a curve (so that power can be minimised and reported)."""
        return all(c is not None for c in self.curves)

    def power_tables(self, va_f: FloatArray, va_r: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return the power tables (``studio.physics.power_allocation``) at advance speeds V_a (m/s).

        Each curve point of bollard thrust T and power P becomes the delivered thrust s·T_d(T, V_a) (the jet
        share s times the bilinear model's thrust at the inflow, ``propeller.delivered_thrust``) at the same
        power; points that deliver nothing at that inflow are dropped (the thruster would rather be off).
        Branch 0 is forward, 1 reverse; short branches are padded with full throttle's power.
        """
        if not self.has_power:
            raise ValueError("power tables need a curve for every thruster")
        va_f = np.asarray(va_f, dtype=float)
        va_r = np.asarray(va_r, dtype=float)
        # A layout's tables at one inflow, kept by content: the report asks the tables at rest once per
        # current, and the keys of their branches cost more to build than the lookup of the whole.
        key = (self.content_key, va_f.tobytes(), va_r.tobytes())
        return _LAYOUT_TABLES_MEMO.get(key, functools.partial(self._power_tables, va_f, va_r))

    def _power_tables(self, va_f: FloatArray, va_r: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``power_tables`` from the branches (each kept by content)."""
        keys: list[tuple] = []
        branches: list[tuple[FloatArray, FloatArray]] = []
        for (c, sign, share, t_max, n_max, diameter, j0, head, tail), va in zip(
            self._branch_specs, np.stack([va_f, va_r], axis=1).reshape(-1)
        ):
            # Every input of the branch is in its key (the curve by its numbers): during a drag only the
            # moved thruster's branches (and those whose jets it blocks) are built again.
            key = (*head, float(va), *tail)
            keys.append(key)
            branches.append(
                _BRANCH_MEMO.get(
                    key, functools.partial(_power_branch, c, sign, share, va, t_max, n_max, diameter, j0)
                )
            )
        return _TABLES_MEMO.get(tuple(keys), functools.partial(_assemble_tables, branches))

    @functools.cached_property
    def _branch_specs(self) -> tuple[tuple, ...]:
        # Per thruster, forward then reverse: (curve, sign, jet share, full thrust, full speed, diameter,
        # J₀, and the parts of the branch's key before and after the inflow), once per layout.
        nf, nr, tf, tr = self.full_speeds()
        specs = []
        for j, c in enumerate(self.curves):
            assert c is not None
            for sign, share, t_max, n_max in (
                (1.0, self.jet_forward[j], tf[j], nf[j]),
                (-1.0, self.jet_reverse[j], tr[j], nr[j]),
            ):
                d, j0 = self.diameters[j], self.j0[j]
                head = (c.content_key, sign, float(share))
                tail = (float(t_max), float(n_max), float(d), float(j0))
                specs.append((c, sign, share, t_max, n_max, d, j0, head, tail))
        return tuple(specs)

    def price(self, f: FloatArray, va_f: FloatArray, va_r: FloatArray) -> FloatArray:
        """Return each thruster's power (W) at thrusts f (N) and advance speeds V_a: undo the jet share, then
        the inflow (``bollard_equivalent``), and read the curve. Every curve must be there."""
        return self.pricer(va_f, va_r).powers(f)[0]

    def pricer(self, va_f: FloatArray, va_r: FloatArray) -> _Pricer:
        """Return ``price`` at these advance speeds as a function of the thrusts alone (``_Pricer``), kept per
        layout and inflow: what depends on them only is taken once, not once per price (a case prices some
        20 candidates)."""
        va_f = np.asarray(va_f, dtype=float)
        va_r = np.asarray(va_r, dtype=float)
        return self._pricers.get((va_f.tobytes(), va_r.tobytes()), lambda: _Pricer(self, va_f, va_r))

    @functools.cached_property
    def _pricers(self) -> ContentMemo[_Pricer]:
        # The pricers of this layout per inflow (a report asks four inflows; the top speeds none).
        return ContentMemo(maxsize=16)

    @functools.cached_property
    def _price_layout(self) -> tuple[np.ndarray, ...]:
        # Per thruster and direction (forward, reverse): the jet share floored at 1e-12, the bollard full
        # thrust, n_max·D·J₀ (``bollard_equivalent``'s product, in its order), and the curve's bollard
        # thrusts and powers padded to one length, with the number of each's points: once per layout.
        if not self.has_power:
            raise ValueError("a price needs a curve for every thruster")
        nf, nr, tf, tr = self.full_speeds()
        n = len(self.curves)
        tables = [
            (np.asarray(t_n, dtype=float), np.asarray(t_w, dtype=float))
            for c in self.curves
            if c is not None
            for t_n, t_w in ((c.forward_thrust_n, c.forward_power_w), (c.reverse_thrust_n, c.reverse_power_w))
        ]
        k = max(t.size for t, _ in tables)
        curve_n, curve_w = np.zeros((n, 2, k)), np.zeros((n, 2, k))
        curve_m = np.zeros((n, 2), dtype=np.int64)
        for i, (t_n, t_w) in enumerate(tables):
            j, b = divmod(i, 2)
            curve_n[j, b, : t_n.size], curve_w[j, b, : t_w.size], curve_m[j, b] = t_n, t_w, t_n.size
        out = (
            np.stack([np.maximum(self.jet_forward, 1e-12), np.maximum(self.jet_reverse, 1e-12)], axis=1),
            np.stack([np.asarray(tf, dtype=float), np.asarray(tr, dtype=float)], axis=1),
            np.asarray(nf, dtype=float) * self.diameters * self.j0,
            np.asarray(nr, dtype=float) * self.diameters * self.j0,
            curve_n,
            curve_w,
            curve_m,
        )
        for arr in out:
            arr.setflags(write=False)
        return out

    def _off_starts(
        self, tau: FloatArray, f_min: FloatArray, f_max: FloatArray, held: bool
    ) -> list[FloatArray]:
        """The least-norm splits with each thruster off in turn that make τ (all of them when τ is not held):
        ``bounded_allocation`` with that thruster's limits zero, bit for bit, its linear term −BᵀWτ and
        clipped box made once (they are the same for every thruster off) and the hold test asked only
        where it is read."""
        btw, H, eps = self.qp
        B = np.ascontiguousarray(self.B, dtype=float)
        n = B.shape[1]
        tau = np.asarray(tau, dtype=float)
        c0 = -btw @ tau
        lo0 = np.ascontiguousarray(np.minimum(f_min, 0.0), dtype=float)
        hi0 = np.ascontiguousarray(np.maximum(f_max, 0.0), dtype=float)
        L = self.reference_length_m
        out = []
        for j in range(n):
            # (``bounded_allocation`` clips the zeroed limit to min(0, 0) = max(0, 0) = 0.0.)
            lo, hi = lo0.copy(), hi0.copy()
            lo[j] = hi[j] = 0.0
            f = _bounded_solve(H, c0, eps, lo, hi)
            if not held or _holds(B, f, tau, L):
                out.append(f)
        return out

    def _least_power(
        self,
        tau: FloatArray,
        f_min: FloatArray,
        f_max: FloatArray,
        f_ln: FloatArray,
        held: bool,
        tables: tuple[FloatArray, FloatArray, FloatArray],
        va_f: FloatArray,
        va_r: FloatArray,
    ) -> FloatArray:
        """The least-power thrusts, best of several starts (the report can afford what a control step cannot).

        Against an inflow a thruster costs a step of power to start (``power_tables``), the problem has a
        local minimum per set of idle thrusters, and reweighting finds the one its start leads to; at rest
        the measured curves' stair steps at low thrust make local minima too. The starts: cold, the
        least-norm split, a floor under the weights, the least-norm split with each thruster off in turn,
        and (against an inflow) the answer on the curves at rest; from each, the traces of thrust
        reweighting leaves are switched off one by one while that saves power; the cheapest on the curves
        (``price``) wins, the least-norm split itself included.
        """
        L = self.reference_length_m
        # Every solve below but the one at rest asks this problem (τ, these tables), from other starts and
        # under other bounds; their reweightings that start where one already did are answered from here.
        memo = new_reweight_memo(f_ln.size)
        starts: list[FloatArray | None] = [None, f_ln]
        if np.any(va_f > 0.0) or np.any(va_r > 0.0):
            # The simulator weighs by the curves at rest (``studio.sim.closed_loop``): its answer is a start.
            zero = np.zeros_like(va_f)
            starts.append(
                least_power(self.B, f_min, f_max, tau, *self.power_tables(zero, zero), reference_length_m=L)
            )
        # Reweighting can lock out a thruster that would pay its way; with a floor under the weights none
        # is (``allocate_least_power``), and the traces it leaves are switched off below. At rest too: the
        # measured curves are stair-stepped at low thrust, so the power has local minima without an inflow
        # (cold and least-norm starts alone hovered up to 18 % above these starts' best on random layouts).
        starts.append(
            least_power(self.B, f_min, f_max, tau, *tables, reference_length_m=L, floor_share=0.1, memo=memo)
        )
        starts += self._off_starts(tau, f_min, f_max, held)

        def ok(c: FloatArray) -> bool:
            return not held or _holds(self.B, c, tau, L)

        pricer = self.pricer(va_f, va_r)

        # The starts and the switching-off below ask the same question (bounds and start, bit for bit) again
        # and again: about 60 % of the solves of a preset's report are repeats. The kernel is deterministic,
        # so each distinct one is solved and priced once.
        solved: dict[tuple, tuple[FloatArray, float]] = {}

        def solve(lo: FloatArray, hi: FloatArray, start: FloatArray | None) -> tuple[FloatArray, float]:
            key = array_key(lo, hi, _NO_START if start is None else np.asarray(start, dtype=float))
            got = solved.get(key)
            if got is None:
                c = least_power(
                    self.B, lo, hi, tau, *tables, reference_length_m=L, warm_start=start, memo=memo
                )
                got = solved[key] = c, (pricer.total(c) if ok(c) else math.inf)
            return got

        best, best_w = f_ln, pricer.total(f_ln)
        # Half of the starts lead to thrusts another start led to, bit for bit, and the switching-off below
        # is a deterministic function of them (each of its solves is one of ``solved``): its answer was
        # weighed when it was first walked, so it is walked once per distinct first answer.
        walked: set[bytes] = set()
        for g in starts:
            f, watts = solve(f_min, f_max, g)
            first = f.tobytes()
            if first in walked:
                continue
            walked.add(first)
            # Reweighting leaves an idle thruster a trace of thrust, and against an inflow even a trace
            # costs the step to start: the traces are switched off one by one (smallest first) while that
            # holds the wrench for less, the rest solved again each time.
            off = np.zeros(f.size, dtype=bool)
            changed = True
            while changed:
                changed = False
                size = np.abs(f)
                cut = _IDLE_SHARE * float(size.max(initial=0.0))
                # (The tests on Python's floats of the same numbers: a numpy scalar per test cost more.)
                values, sizes, offs = f.tolist(), size.tolist(), off.tolist()
                for j in np.argsort(size).tolist():
                    if offs[j] or values[j] == 0.0 or sizes[j] >= cut:
                        continue
                    trial = off.copy()
                    trial[j] = True
                    c, w = solve(
                        np.where(trial, 0.0, f_min), np.where(trial, 0.0, f_max), np.where(trial, 0.0, f)
                    )
                    if w < watts:
                        f, watts, off, changed = c, w, trial, True
                        break
            if watts < best_w:
                best, best_w = f, watts
        return best

    @functools.cached_property
    def content_key(self) -> tuple:
        """Every number of the layout (arrays by their bytes, curves by theirs), for memos kept by content."""
        arrays = (
            self.B,
            self.positions,
            self.directions,
            self.f_max,
            self.f_min,
            self.jet_forward,
            self.jet_reverse,
            self.diameters,
            self.j0,
        )
        curves = tuple(None if c is None else c.content_key for c in self.curves)
        return (
            array_key(*(np.asarray(a, dtype=float) for a in arrays)),
            curves,
            float(self.reference_length_m),
        )

    def hold(self, tau: FloatArray, nu_r: FloatArray, allocation: Allocation = "least-power") -> Held:
        """Allocate the wrench ``tau`` at relative velocity ``nu_r`` and price it (the module docstring).

        Kept by content (the layout's numbers, τ, ν_r and the allocation): the verdict's hover case and the
        report's are one computation, and a layout analysed again (a release, an undo, a new tab) holds its
        cases from the memo. The result's arrays are read-only, as they are shared.
        """
        tau = np.asarray(tau, dtype=float)
        nu_r = np.asarray(nu_r, dtype=float)
        key = (self.content_key, array_key(tau, nu_r), allocation)
        return _HELD_MEMO.get(key, functools.partial(self._hold, tau, nu_r, allocation))

    def _hold(self, tau: FloatArray, nu_r: FloatArray, allocation: Allocation) -> Held:
        """``hold`` computed afresh."""
        f_min, f_max, va_f, va_r = self.limits_at(nu_r)
        f_ln, held = bounded_allocation(self.B, f_min, f_max, tau, self.reference_length_m, _qp=self.qp)
        f = f_ln
        used: Allocation = "least-norm"
        tables = None
        if allocation == "least-power" and self.has_power:
            tables = self.power_tables(va_f, va_r)
            f = self._least_power(tau, f_min, f_max, f_ln, held, tables, va_f, va_r)
            used = "least-power"
            held = _holds(self.B, f, tau, self.reference_length_m)
        elif allocation not in ("least-power", "least-norm"):
            raise ValueError(f"allocation must be 'least-power' or 'least-norm', got {allocation!r}")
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
        power = total = ln_power = None
        if self.has_power:
            # A thruster at zero thrust is off and draws nothing, inflow or not.
            pricer = self.pricer(va_f, va_r)
            power, total = pricer.powers(f)
            ln_power = pricer.powers(f_ln)[0]
        for arr in (f, f_min, f_max, bollard, f_ln, power, ln_power):
            if arr is not None:
                arr.setflags(write=False)
        return Held(f, held, shortfall, f_min, f_max, bollard, power, total, used, f_ln, ln_power)


class _Pricer:
    """``PowerLayout.price`` at one inflow as a function of the thrusts alone, bit for bit.

    The loadings a = V_a⁺/(n_max·D·J₀) and a² per thruster and direction are taken once per inflow; each
    price is then one compiled loop (``report_kernels.price_thrusts``: ``bollard_equivalent``'s operations
    and numpy's ``interp``, element by element), which also sums the powers in numpy's order.
    """

    __slots__ = ("_args",)

    def __init__(self, lay: PowerLayout, va_f: FloatArray, va_r: FloatArray) -> None:
        jet, full_thrust, den_f, den_r, curve_n, curve_w, curve_m = lay._price_layout
        loading = np.stack([np.maximum(va_f, 0.0) / den_f, np.maximum(va_r, 0.0) / den_r], axis=1)
        loading_sq = loading * loading
        for arr in (loading, loading_sq):
            arr.setflags(write=False)
        self._args = (jet, loading, loading_sq, full_thrust, curve_n, curve_w, curve_m)

    def powers(self, f: FloatArray) -> tuple[FloatArray, float]:
        """Each thruster's power (W) at thrusts f (N), and their sum as numpy's ``sum`` makes it."""
        out = np.empty(np.shape(f)[0])
        total = price_thrusts(np.ascontiguousarray(f, dtype=float), *self._args, out)
        return out, total

    def total(self, f: FloatArray) -> float:
        """``float(powers(f)[0].sum())``."""
        return self.powers(f)[1]


def _load(names: tuple[str, ...], h: Held, lay: PowerLayout) -> str:
    """Say which thrusters carry the load and why the others idle (least-power) — in words, 2 digits."""
    f = np.asarray(h.thrust_n)
    top = float(np.max(np.abs(f), initial=0.0))
    if top <= 0.0:
        return "no thrust is needed"
    busy = np.abs(f) > 0.05 * top
    carried = ", ".join(
        f"{names[j]} {abs(f[j]):.3g} N {'forward' if f[j] > 0 else 'reverse'}"
        + ("" if h.power_w is None else f" ({h.power_w[j]:.3g} W)")
        for j in np.flatnonzero(busy)
    )
    text = f"carried by {carried}"
    if h.allocation != "least-power" or h.least_norm_thrust_n is None or h.least_norm_power_w is None:
        return text + " (least-norm split)"
    reasons = []
    for j in np.flatnonzero(~busy):
        g = float(h.least_norm_thrust_n[j])
        if abs(g) <= 0.05 * top:
            continue
        share = float(lay.jet_forward[j] if g > 0 else lay.jet_reverse[j])
        why = (
            f"its {'forward' if g > 0 else 'reverse'} jet keeps {share:.0%} of its thrust"
            if share < 0.995
            else "others make the same wrench for less"
        )
        reasons.append(
            f"{names[j]} idles: the least-norm split would give it {abs(g):.3g} N for "
            f"{h.least_norm_power_w[j]:.3g} W — {why}"
        )
    return "; ".join([text, *reasons])


def power_case(
    analysis: Analysis,
    name: str,
    kind: CaseKind,
    speed_m_s: float,
    *,
    allocation: Allocation = "least-power",
    _layout: PowerLayout | None = None,
    _memo: dict[float, Held] | None = None,
) -> PowerCase:
    """Return one steady case of ``analysis`` with the water flowing past at ``speed_m_s`` from ahead."""
    lay = _layout or PowerLayout.of(analysis)
    nu_r = np.array([speed_m_s, 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = steady_wrench(analysis, nu_r)
    # Station keeping in a current of U and transit at U are the same flow (module docstring): held once.
    h = None if _memo is None else _memo.get(float(speed_m_s))
    if h is None:
        h = lay.hold(tau, nu_r, allocation)
        if _memo is not None:
            _memo[float(speed_m_s)] = h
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
    limit = level_limit(analysis) if speed_m_s > 0.0 else None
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
        allocation=h.allocation,
        load=_load(tuple(t.name for t in analysis.design.thrusters), h, lay),
        level=limit.text(speed_m_s) if limit is not None and limit.exceeded_by(speed_m_s) else "",
    )


def _steady_key(analysis: Analysis) -> tuple:
    """Every number ``steady_wrench`` reads from ``analysis``, for memos kept by content."""
    table = analysis.lift_drag
    hs = analysis.hydrostatics
    return (
        array_key(
            np.asarray(analysis.added_mass, dtype=float),
            np.asarray(analysis.linear_damping, dtype=float),
            np.asarray(analysis.quadratic_damping, dtype=float),
            np.asarray(analysis.hull.drag_centres_m, dtype=float),
            np.asarray(analysis.mass.centre_of_gravity_m, dtype=float),
            np.asarray(analysis.centre_of_buoyancy_m, dtype=float),
        ),
        bool(analysis.lift_drag_given),
        tuple(map(float, table.alpha_deg)),
        tuple(map(float, table.lift_coefficient)),
        None if table.reference_area_m2 is None else float(table.reference_area_m2),
        float(analysis.hull.reference_area_m2),
        float(analysis.design.water.density_kg_m3),
        float(hs.weight_n),
        float(hs.buoyancy_n),
    )


#: Top speeds per layout, steady-wrench inputs and axis (a layout analysed again: a release, an undo, a tab).
_TOP_SPEED_MEMO: ContentMemo[float] = ContentMemo(maxsize=96)


def _top_speed(analysis: Analysis, lay: PowerLayout, axis: int) -> float:
    """The largest steady speed along +e_axis at which the wrench to hold it level is still made (m/s), kept
    by content (the layout's numbers, every input of ``steady_wrench`` and the axis)."""
    key = (lay.content_key, _steady_key(analysis), axis)
    return _TOP_SPEED_MEMO.get(key, functools.partial(_search_top_speed, analysis, lay, axis))


def _search_top_speed(analysis: Analysis, lay: PowerLayout, axis: int) -> float:
    """``_top_speed`` computed afresh: ``edge_top_speed`` on whether (and by how much) the steady wrench is
    missed."""

    def test(u: float) -> tuple[bool, float]:
        nu = np.zeros(6)
        nu[axis] = u
        f_min, f_max = lay.axis_limits(axis, u)
        tau = steady_wrench(analysis, nu)
        return _wrench_miss(B, f_min, f_max, tau, L, qp, abs_b)

    B, L, qp = np.ascontiguousarray(lay.B, dtype=float), lay.reference_length_m, lay.qp
    abs_b = np.abs(B)

    return edge_top_speed(test)


def bisect_top_speed(holds: Callable[[float], bool]) -> float:
    """The largest speed ``u`` (m/s) at which ``holds(u)``: doubled from 0.5 m/s until it fails (inf past
    64 m/s), then ``TOP_SPEED_STEPS`` bisection steps; 0 where it fails at rest. ``edge_top_speed`` finds
    the same speed in fewer tests."""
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


def edge_top_speed(test: Callable[[float], tuple[bool, float]]) -> float:
    """Return ``bisect_top_speed``'s speed for ``holds(u) = test(u)[0]``, placing the steps on the miss
    ``test(u)[1]`` (positive past the edge, growing with the distance; ``_wrench_miss``).

    The bisection's points are the grid k·δ, δ = hi·2⁻⁴⁰ (hi, the first power of two times 0.5 that fails,
    so every k·δ is exact), and it returns the held grid point just below a failing one. Any search that
    keeps a held grid point below a failing one and stops when they are neighbours ends on the same pair
    wherever the held speeds are an interval on the grid (the wrench grows and the thrust falls with the
    speed), so on the same bits: the steps here are secants through the two failing points nearest the
    edge (the miss grows about linearly past it, so they close in from above in a handful of steps, and a
    step that would not move tries the grid point just below), bisection when there is no secant or it
    falls outside. About 10 tests per axis where the bisection takes 45.
    """
    if not test(0.0)[0]:
        return 0.0
    # The bisection's bracket, the first of 0.5, 1, 2, … 64 m/s that fails, looked for from 2 m/s (most
    # vehicles' top speeds lie between 1 and 4 m/s): on an interval of held speeds the same one. Every
    # failing speed tested is kept for the secants; the last held one (or rest) is the grid's lower end.
    hi = 2.0
    held, miss = test(hi)
    fails: list[tuple[float, float]] = []  # failing speeds tested and their misses, nearest the edge first
    lo = 0.0
    if held:
        while held:
            lo, hi = hi, 2.0 * hi
            if hi > 64.0:
                return math.inf
            held, miss = test(hi)
        fails.append((hi, miss))
    else:
        fails.append((hi, miss))
        while hi > 0.5:
            below, below_miss = test(0.5 * hi)
            if below:
                lo = 0.5 * hi
                break
            hi = 0.5 * hi
            fails.insert(0, (hi, below_miss))
    n = 1 << TOP_SPEED_STEPS
    delta = hi / n  # a power of two: k·δ is exact for every k ≤ n
    k_lo, k_hi = round(lo / delta), n
    secants = 0
    while k_hi - k_lo > 1:
        k = (k_lo + k_hi) // 2
        if len(fails) >= 2 and secants < _SECANT_STEPS:
            (u1, m1), (u2, m2) = fails[0], fails[1]
            if m2 > m1 > 0.0:
                z = (u1 - m1 * (u2 - u1) / (m2 - m1)) / delta
                if math.isfinite(z) and math.ceil(z) > k_lo:
                    k = min(math.ceil(z), k_hi - 1)
                    secants += 1
        held, miss = test(k * delta)
        if held:
            k_lo = k
        else:
            k_hi = k
            fails.insert(0, (k * delta, miss))
    return k_lo * delta


def _surge_capacity(B: FloatArray, f_min: FloatArray, f_max: FloatArray, reference_length_m: float) -> float:
    """The largest pure surge force within the limits (N): the wrench envelope's (``wrench_envelope``)."""
    env = wrench_envelope(B, f_min, f_max, reference_length_m=reference_length_m)
    return float(env.max_wrench[0, 1])


#: The surge capacity per B, limits at a speed and reference length (the report's thrust left).
_SURGE_CAPACITY_MEMO: ContentMemo[float] = ContentMemo(maxsize=64)


def performance(analysis: Analysis, allocation: Allocation = "least-power") -> Performance:
    """Return the power report of ``analysis`` (the module docstring says what each figure is)."""
    lay = PowerLayout.of(analysis)
    settings = analysis.design.analysis
    a = allocation
    memo: dict[float, Held] = {}
    hover = power_case(analysis, "hover", "hover", 0.0, allocation=a, _layout=lay, _memo=memo)
    station = tuple(
        power_case(
            analysis,
            f"station keeping {u:g} m/s",
            "station-keeping",
            u,
            allocation=a,
            _layout=lay,
            _memo=memo,
        )
        for u in settings.currents_m_s
    )
    transit = tuple(
        power_case(analysis, f"transit {u:g} m/s", "transit", u, allocation=a, _layout=lay, _memo=memo)
        for u in settings.speeds_m_s
    )
    left = []
    bollard_env = analysis.envelope
    for u in settings.speeds_m_s:
        nu = np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0])
        f_min, f_max, _, _ = lay.limits_at(nu)
        surge_capacity = _SURGE_CAPACITY_MEMO.get(
            (array_key(np.asarray(lay.B, dtype=float), f_min, f_max), float(lay.reference_length_m)),
            functools.partial(_surge_capacity, lay.B, f_min, f_max, lay.reference_length_m),
        )
        left.append(
            ThrustLeft(
                float(u),
                np.divide(f_max, lay.f_max, out=np.ones_like(f_max), where=lay.f_max != 0.0),
                np.divide(f_min, lay.f_min, out=np.ones_like(f_min), where=lay.f_min != 0.0),
                surge_capacity,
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
    limit = level_limit(analysis)
    if limit is not None:
        beyond = sorted({c.speed_m_s for c in (*station, *transit) if c.level})
        top = tops[0]
        said = [f"the cases at {', '.join(f'{u:g}' for u in beyond)} m/s"] if beyond else []
        if limit.exceeded_by(top):
            said.append(f"the surge top speed {top:.3g} m/s")
        findings.append(
            Finding(
                "cannot-stay-level",
                "warning",
                f"above {limit.stable_up_to_m_s:.3g} m/s ahead the vehicle cannot stay level: {limit.plane} is "
                f"open-loop unstable there and the thrusters make no pure {limit.plane} moment"
                + (f"; {' and '.join(said)} assume a level attitude it does not keep" if said else ""),
                {"stable_up_to_m_s": limit.stable_up_to_m_s},
                subject=limit.plane,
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
        level_limit=limit,
    )
