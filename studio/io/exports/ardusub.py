"""``ardusub`` and ``ardusub-json``: ArduSub ``AP_Motors6DOF::add_motor_raw_6dof`` factors per motor.

ArduPilot's body frame is FRD like ours; roll, pitch and yaw are K, M, N; forward is X, lateral is +Y
(right) and throttle is **up**, −Z. Each axis is divided by its largest magnitude over the motors, so the
strongest motor on each axis has factor ±1, as in ArduSub's own frame tables. ArduSub mixes motor
command = Σ factor × demand and treats every motor as symmetric (command ±1 = full thrust either way),
so weaker reverse thrust makes a demand on one axis leak into others; ``ArduSubFactors.leakage`` says
how much.

Sources (``ArduPilot/ardupilot``): ``libraries/AP_Motors/AP_Motors6DOF.cpp`` (the signature, the mixer,
the ``SUB_FRAME_VECTORED`` table), ``AP_MotorsMatrix.cpp`` (factors stored as given) and
``AP_MotorsVectored6DOF.cpp`` (the axis signs); see docs/exports.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from studio.errors import DesignError
from studio.io.exports.frames import clean
from studio.io.exports.limits import ExportLimits, export_limits
from studio.vehicle.analysis import Analysis

__all__ = [
    "ARDUSUB_AXES",
    "ARDUSUB_MAX_MOTORS",
    "SUB_FRAME_VECTORED",
    "ArduSubFactors",
    "ardusub_factors",
    "ardusub_json",
    "ardusub_snippet",
]

FloatArray = NDArray[np.float64]

#: ArduSub's six factor axes in ``add_motor_raw_6dof`` argument order.
ARDUSUB_AXES: tuple[str, ...] = ("roll", "pitch", "yaw", "throttle", "forward", "lateral")
#: Row of B (FRD wrench index) and sign for each ArduSub axis: throttle is up, so −Z.
_ARDUSUB_ROWS: tuple[tuple[int, float], ...] = ((3, 1.0), (4, 1.0), (5, 1.0), (2, -1.0), (0, 1.0), (1, 1.0))
#: AP_Motors6DOF defines AP_MOTORS_MOT_1 … _12 and MOT_1_DIRECTION … MOT_12_DIRECTION.
ARDUSUB_MAX_MOTORS = 12
#: ArduSub's own BlueROV2 table, ``case SUB_FRAME_VECTORED:`` in ``AP_Motors6DOF::setup_motors()``:
#: motors 1–6, columns roll, pitch, yaw, throttle, forward, lateral.
SUB_FRAME_VECTORED: tuple[tuple[float, ...], ...] = (
    (0.0, 0.0, 1.0, 0.0, -1.0, 1.0),
    (0.0, 0.0, -1.0, 0.0, -1.0, -1.0),
    (0.0, 0.0, -1.0, 0.0, 1.0, 1.0),
    (0.0, 0.0, 1.0, 0.0, 1.0, -1.0),
    (1.0, 0.0, 0.0, -1.0, 0.0, 0.0),
    (-1.0, 0.0, 0.0, -1.0, 0.0, 0.0),
)

# Relative size below which an entry of B is rounding, not a coupling (B's entries are O(0.01–1)).
_ZERO_TOL = 1e-12
# A leak smaller than this (N or N·m per unit demand) is rounding.
_LEAK_TOL = 1e-9


@dataclass(frozen=True)
class ArduSubFactors:
    """Per-motor ArduSub factors and how they were scaled.

    ``factors`` is (N, 6) in ``ARDUSUB_AXES`` order (roll, pitch, yaw, throttle, forward, lateral):
    the raw contribution of each motor's unit thrust to that axis (N·m per N for the moments, N per N
    for the forces), divided by ``divisors``. ``divisors`` (6,) is each axis's largest raw magnitude
    (m for roll, pitch, yaw; 1 for the forces), or 1.0 for an axis no motor acts on.
    ``wrench_per_demand`` (6, 6) is the raw wrench, in the same axes, that a unit demand on each axis
    (column) produces when the factors are used as ArduSub's mixer; off its diagonal lie couplings.
    ``wrench_at_full_demand`` (6, 6) is what the vehicle really gets (N and N·m, same axes) from a full
    demand (1) on each axis alone (column): each motor commanded factor × 1, which gives thrust
    command × max_forward_n when positive and command × max_reverse_n when negative. Off its diagonal
    lies the leakage: weaker reverse thrust turns a decoupled mixer's demand into other axes too.
    """

    names: tuple[str, ...]
    factors: FloatArray
    divisors: FloatArray
    wrench_per_demand: FloatArray
    wrench_at_full_demand: FloatArray

    @property
    def axes_without_authority(self) -> tuple[str, ...]:
        """Axes no motor acts on (all factors zero): ArduSub cannot command them on this frame."""
        return tuple(a for a, col in zip(ARDUSUB_AXES, self.factors.T) if not np.any(col))

    @property
    def couplings(self) -> tuple[tuple[str, str], ...]:
        """Pairs (demanded axis, also produced axis) where the mixer is not decoupled."""
        w = self.wrench_per_demand
        tol = _ZERO_TOL * max(1.0, float(np.abs(w).max()))
        return tuple(
            (ARDUSUB_AXES[j], ARDUSUB_AXES[i])
            for j in range(6)
            for i in range(6)
            if i != j and abs(w[i, j]) > tol
        )

    @property
    def leakage(self) -> tuple[tuple[str, str, float], ...]:
        """(demanded axis, other axis, amount in N or N·m) for every off-axis output of a full demand."""
        w = self.wrench_at_full_demand
        return tuple(
            (ARDUSUB_AXES[j], ARDUSUB_AXES[i], float(w[i, j]))
            for j in range(6)
            for i in range(6)
            if i != j and abs(w[i, j]) > _LEAK_TOL
        )


def ardusub_factors(analysis: Analysis, *, limits: ExportLimits | None = None) -> ArduSubFactors:
    """Return ArduSub's per-motor factors from the columns of B, each axis normalised to max |1|.

    Raw factors: roll = K, pitch = M, yaw = N (ArduPilot's FRD body axes, as ours), throttle = −Z
    (ArduSub's throttle is positive up), forward = X, lateral = Y (right), per newton of thrust.
    ArduSub's firmware stores the factors as given (``AP_MotorsMatrix::add_motor_raw``) and does not
    rescale them; its built-in frames use ±1 for the strongest motor on each axis, which this matches.
    The leakage (``wrench_at_full_demand``) takes each motor's full thrust from ``limits`` (default: the
    analysis's, ``export_limits``). Raises DesignError for more motors than AP_Motors6DOF supports.
    """
    design = analysis.design
    n = len(design.thrusters)
    if n > ARDUSUB_MAX_MOTORS:
        raise DesignError(
            "thrusters",
            f"has {n} thrusters; ArduSub's AP_Motors6DOF drives at most "
            f"{ARDUSUB_MAX_MOTORS} motors (AP_MOTORS_MOT_1 … _{ARDUSUB_MAX_MOTORS})",
        )
    b = np.asarray(analysis.allocation_matrix, dtype=float)
    raw = np.stack([sign * b[row] for row, sign in _ARDUSUB_ROWS])  # (6, N), ArduSub axes
    peak = np.abs(raw).max(axis=1)
    tol = _ZERO_TOL * max(1.0, float(np.abs(raw).max()))
    divisors = np.where(peak > tol, peak, 1.0)
    factors = raw / divisors[:, None]
    factors[np.abs(factors) <= tol] = 0.0
    factors = factors.T + 0.0  # (N, 6), −0.0 → 0.0
    # ArduSub's output is constrain(MOT_n_DIRECTION·(rpy_out + linear_out), −1, 1); one axis at full
    # demand gives each motor its factor as command, and the thruster turns it into thrust.
    command = np.clip(factors, -1.0, 1.0)
    lim = limits if limits is not None else export_limits(analysis)
    f_max = np.asarray(lim.forward_n)[:, None]
    f_rev = np.asarray(lim.reverse_n)[:, None]
    thrust = np.where(command >= 0.0, command * f_max, command * f_rev)  # (N, 6): motor × demanded axis
    return ArduSubFactors(
        names=design.thruster_names,
        factors=factors,
        divisors=divisors,
        wrench_per_demand=raw @ factors,
        wrench_at_full_demand=raw @ thrust + 0.0,
    )


def _cxx_float(v: float) -> str:
    return f"{clean(round(v, 4)):.4f}f"


def ardusub_snippet(analysis: Analysis, *, limits: ExportLimits | None = None) -> bytes:
    """Return a commented C++ ``case SUB_FRAME_CUSTOM:`` block of ``add_motor_raw_6dof`` lines.

    Motor k (``AP_MOTORS_MOT_k``, testing order k) is the design's thruster k−1. Factors are rounded
    to 4 decimals; ``ardusub_json`` has them in full.
    """
    lim = limits if limits is not None else export_limits(analysis)
    f = ardusub_factors(analysis, limits=lim)
    design = analysis.design
    div = dict(zip(ARDUSUB_AXES, f.divisors))
    lines = [
        f"// ArduSub custom frame for {design.name!r}, written by AUV Studio from its allocation matrix B.",
        "// Paste into AP_Motors6DOF::setup_motors() (libraries/AP_Motors/AP_Motors6DOF.cpp) in place of",
        "// the empty `case SUB_FRAME_CUSTOM:` that falls through to SimpleROV, and select the custom frame.",
        "// Axes (ArduPilot FRD body frame): roll right, pitch nose up, yaw nose right, throttle UP (= -Z),",
        "// forward (+X), lateral right (+Y). Factor = the motor's contribution per newton of its forward",
        "// thrust, divided per axis by the largest magnitude over the motors:",
        f"//   roll {div['roll']:.6g} m, pitch {div['pitch']:.6g} m, yaw {div['yaw']:.6g} m, "
        f"throttle {div['throttle']:.6g}, forward {div['forward']:.6g}, lateral {div['lateral']:.6g}.",
        f"// Moments are about the body origin ({design.body_origin}). A positive motor command must give",
        "// thrust along the thruster's design direction; set MOT_n_DIRECTION = -1 where it does not.",
        "// ArduSub treats all motors alike (command +/-1 = full thrust); the design's limits are not in here.",
    ]
    if f.axes_without_authority:
        lines.append(f"// No authority on: {', '.join(f.axes_without_authority)} (all factors zero).")
    if f.couplings:
        pairs = ", ".join(f"{a}->{b}" for a, b in f.couplings)
        lines.append(f"// WARNING: this mixer is coupled (demand->also produced): {pairs}.")
    lines.append(f"// Mixer decoupled for symmetric thrust: {'yes' if not f.couplings else 'no'}.")
    if f.leakage:
        lines.append(
            "// Leakage from forward/reverse asymmetry, per full (1.0) demand on one axis "
            "(N for throttle/forward/lateral, N*m for roll/pitch/yaw; scales with the demand;"
        )
        lines.append(f"// {lim.note()}):")
        for demand, axis, amount in f.leakage:
            lines.append(f"//   {demand} -> {amount:+.4g} {axis}")
    lines += [
        "        //                 Motor #           Roll        Pitch       Yaw         Throttle    "
        "Forward     Lateral     Testing Order",
        "    case SUB_FRAME_CUSTOM:",
    ]
    for k, (name, row) in enumerate(zip(f.names, f.factors), start=1):
        args = ", ".join(f"{_cxx_float(v):>10}" for v in row)
        motor = f"AP_MOTORS_MOT_{k},"
        lines.append(f"        add_motor_raw_6dof({motor:<18}{args}, {k:>2});  // {name}")
    lines.append("        break;")
    return ("\n".join(lines) + "\n").encode("utf-8")


def ardusub_json(analysis: Analysis, *, limits: ExportLimits | None = None) -> bytes:
    """Return the ArduSub factors as JSON: axes, divisors, one record per motor, and the checks; the
    leakage from ``limits`` (default: the analysis's), which it lists as ``thrust_limits_n``."""
    lim = limits if limits is not None else export_limits(analysis)
    f = ardusub_factors(analysis, limits=lim)
    design = analysis.design
    doc = {
        "generator": "AUV Studio",
        "design": design.name,
        "target": "ArduSub AP_Motors6DOF::add_motor_raw_6dof(motor, roll, pitch, yaw, throttle, forward, "
        "lateral, testing_order)",
        "frame": "ArduPilot body FRD; roll right, pitch up, yaw right, throttle up (-Z), forward +X, "
        "lateral right +Y; moments about the body origin",
        "body_origin": design.body_origin,
        "axes": list(ARDUSUB_AXES),
        "divisors": {a: float(d) for a, d in zip(ARDUSUB_AXES, f.divisors)},
        "divisor_units": {
            "roll": "m",
            "pitch": "m",
            "yaw": "m",
            "throttle": "1",
            "forward": "1",
            "lateral": "1",
        },
        "motors": [
            {
                "motor": k,
                "thruster": name,
                **{a: float(v) for a, v in zip(ARDUSUB_AXES, row)},
                "testing_order": k,
            }
            for k, (name, row) in enumerate(zip(f.names, f.factors), start=1)
        ],
        "axes_without_authority": list(f.axes_without_authority),
        "decoupled": not f.couplings,
        "couplings": [list(p) for p in f.couplings],
        "leakage_note": "off-axis output of a full (1.0) demand on one axis, from the thrusters' weaker "
        "reverse thrust (ArduSub commands every motor as symmetric); N for throttle, forward, lateral, "
        "N*m for roll, pitch, yaw; proportional to the demand",
        "thrust_limits_n": {
            "source": lim.source,
            "note": lim.note(),
            "forward": [clean(float(v)) for v in lim.forward_n],
            "reverse": [clean(float(v)) for v in lim.reverse_n],
        },
        "leakage": [{"demand": d, "axis": a, "amount": clean(v)} for d, a, v in f.leakage],
        "wrench_at_full_demand": {
            d: {a: clean(f.wrench_at_full_demand[i, j]) for i, a in enumerate(ARDUSUB_AXES)}
            for j, d in enumerate(ARDUSUB_AXES)
        },
    }
    return (json.dumps(doc, indent=2, ensure_ascii=False) + "\n").encode("utf-8")
