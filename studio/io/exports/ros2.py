"""``ros2``: parameters for auv_controllers (ROS 2, ``Robotic-Decision-Making-Lab/auv_controllers``).

What it reads (its generate_parameter_library definitions, ``*_parameters.yaml``, at commit 9ac9ebaa):
``thruster_allocation_matrix_controller`` takes ``thrusters`` (joint names, "in the same order as the
thruster allocation matrix", not empty), ``reference_controllers`` (one per thruster, same order: the
allocator then writes ``<controller>/<joint>/effort``, the thrust-curve controller's reference interface —
the chained mode of its ``chained_controllers`` demo) and ``tam`` with one row per DoF, ``x``, ``y``, ``z``,
``rx``, ``ry``, ``rz`` (double arrays, one entry per thruster). Each
``thruster_controllers/PolynomialThrustCurveController`` takes ``thruster`` (not empty),
``thrust_curve_coefficients`` (not empty; PWM = Σ cᵢ·Fⁱ, lowest degree first, F in N after clamping to
[``min_thrust``, ``max_thrust``], rounded to an integer µs), and the ints ``min_deadband_pwm``,
``max_deadband_pwm`` (a PWM strictly between them becomes ``neutral_pwm``) and ``neutral_pwm`` (what it
writes with no reference; its default 0 would be a 0 µs pulse).

The matrix is in ROS's body frame FLU (REP 103), moments about ``base_link``'s origin = the design's body
origin. The limits are the export's (``limits``: the analysis's by default, jet shares included), and the
polynomial maps that thrust — the force the vehicle gets — to the ESC command: F / share is what the
thruster itself must make, read off the studio's curve at the voltage it runs at
(``studio.vehicle.performance.thruster_curves``), so full throttle lands on ``max_thrust`` whatever the jet
keeps. A thruster with no curve (no catalog model) is taken as a linear ESC — 1500 µs ± 400 µs at the full
thrust of its stronger direction, the same µs per N both ways — and the file says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import yaml
from numpy.polynomial import Polynomial

from studio.io.exports.frames import clean
from studio.io.exports.limits import ExportLimits, export_limits
from studio.io.exports.uuv import tam_flu
from studio.physics.thruster_curve import VoltageCurve
from studio.vehicle.analysis import Analysis
from studio.vehicle.performance import thruster_curves

__all__ = [
    "LINEAR_ESC_US",
    "MAX_THRUST_CURVE_DEGREE",
    "TAM_ROWS",
    "ThrustCurveFit",
    "auv_controllers_yaml",
    "thrust_curve_fit",
]

#: auv_controllers' TAM row names, in wrench order [X Y Z K M N].
TAM_ROWS = ("x", "y", "z", "rx", "ry", "rz")
#: Highest degree tried for the thrust-to-PWM polynomial: of the degrees 1 … this, the fit kept is the one
#: with the smallest thrust error among those whose command rises over the whole range (higher degrees
#: gain little on the T200 and T100 curves: their largest error, about 4–6 % of full thrust, sits at low
#: thrust by the dead band, where the curve turns sharply).
MAX_THRUST_CURVE_DEGREE = 8
#: (full reverse, neutral, full forward) command in µs assumed for a thruster without a curve, whose
#: full command is the full thrust of its stronger direction.
LINEAR_ESC_US = (1100.0, 1500.0, 1900.0)


@dataclass(frozen=True)
class ThrustCurveFit:
    """One thruster's thrust-to-PWM polynomial and how well it follows the curve it was fitted to.

    ``coefficients`` are lowest degree first, PWM in µs for thrust in N (the force on the vehicle).
    ``max_error_n`` is the largest difference, over the fitted points, between the thrust wanted and the
    thrust the curve gives at the fitted (rounded) command; ``max_error_us`` the largest command error.
    ``dead_band_us`` is (min_deadband_pwm, max_deadband_pwm), ``neutral_us`` the zero-thrust command.
    """

    coefficients: tuple[float, ...]
    max_error_n: float
    max_error_us: float
    points: int
    dead_band_us: tuple[int, int]
    neutral_us: int
    source: str


def _rises(poly: Polynomial, lo: float, hi: float) -> bool:
    """Whether ``poly`` rises strictly on [lo, hi]: positive slope at lo and no real root of its slope
    inside (so none between samples is missed)."""
    slope = poly.deriv()
    if slope(lo) <= 0.0:
        return False
    roots = slope.roots()
    real = roots[np.abs(roots.imag) <= 1e-9 * max(1.0, abs(hi - lo))].real
    return not np.any((real > lo) & (real < hi))


def _through_ends(
    thrust: np.ndarray, cmd: np.ndarray, neutral: float, table_cmd: np.ndarray, table_thrust: np.ndarray
) -> tuple[float, Polynomial]:
    """The polynomial through (full reverse, its command), (0, neutral), (full forward, its command), and
    its thrust error over the points: the fit of last resort."""
    ends = sorted(
        {
            (float(thrust.min()), float(cmd[np.argmin(thrust)])),
            (0.0, neutral),
            (float(thrust.max()), float(cmd[np.argmax(thrust)])),
        }
    )
    x = np.array([e[0] for e in ends])
    y = np.array([e[1] for e in ends])
    poly = Polynomial.fit(x, y, len(ends) - 1).convert()
    return float(np.abs(np.interp(np.round(poly(thrust)), table_cmd, table_thrust) - thrust).max()), poly


def thrust_curve_fit(
    curve: VoltageCurve | None, forward_n: float, reverse_n: float, forward_share: float, reverse_share: float
) -> ThrustCurveFit:
    """Fit a polynomial PWM(F) to one thruster's curve, F the thrust on the vehicle (N), PWM in µs.

    The points are the curve's rising branches (``VoltageCurve``: every tabulated thrust beyond the dead
    band) with thrust times the share its jet keeps; the fit is least squares weighted by the curve's
    slope dF/dPWM, so a residual counts as the thrust it costs; of the degrees up to
    ``MAX_THRUST_CURVE_DEGREE`` whose command rises over the whole range, the one with the smallest thrust
    error is kept. Without a curve, a linear ESC (``LINEAR_ESC_US``): 1500 µs ± 400 µs at the larger of
    ``forward_n`` and ``reverse_n``, exact as a line.
    """
    if curve is None:
        # No curve: a linear ESC, the same µs per N both ways, full command at the stronger direction's
        # limit — one line, which the polynomial is exactly.
        full = max(forward_n, reverse_n)
        _, mid, hi = LINEAR_ESC_US
        gain = (hi - mid) / full if full > 0.0 else 0.0
        source = (
            f"no curve in the design: a linear ESC assumed, {mid:g} us +/- {hi - mid:g} us at "
            f"{full:.4g} N ({gain:.4g} us per N both ways), no dead band"
        )
        return ThrustCurveFit(
            (clean(mid), clean(gain)), 0.0, 0.0, 2, (round(mid), round(mid)), round(mid), source
        )
    f_rev = -np.asarray(curve.reverse_thrust_n[1:])[::-1] * reverse_share
    c_rev = np.asarray(curve.reverse_command_us[1:])[::-1]
    f_fwd = np.asarray(curve.forward_thrust_n[1:]) * forward_share
    c_fwd = np.asarray(curve.forward_command_us[1:])
    keep_rev, keep_fwd = (reverse_share > 0.0), (forward_share > 0.0)
    thrust = np.concatenate([f_rev if keep_rev else [], f_fwd if keep_fwd else []])
    cmd = np.concatenate([c_rev if keep_rev else [], c_fwd if keep_fwd else []])
    table_cmd = np.asarray(curve.command_us)
    table_thrust = np.asarray(curve.thrust_n)
    table_thrust = np.where(table_thrust >= 0.0, table_thrust * forward_share, table_thrust * reverse_share)
    neutral = curve.neutral_us
    dead_band = (round(curve.dead_band_us[0]), round(curve.dead_band_us[1]))
    source = f"the studio's curve at {curve.voltage_v:.4g} V"
    if thrust.size == 0:
        return ThrustCurveFit((clean(neutral),), 0.0, 0.0, 0, dead_band, round(neutral), source)
    slope = np.abs(np.gradient(thrust, cmd)) if thrust.size > 1 else np.ones(1)
    weights = np.maximum(slope, 1e-9 * float(slope.max()) + 1e-300)
    best: tuple[float, Polynomial] | None = None
    # Zero thrust is anchored at neutral (weighted as the steepest point), so that no thrust asked is no
    # thrust made: the controller sends neutral for a PWM strictly inside the dead band.
    fit_f = np.append(thrust, 0.0)
    fit_c = np.append(cmd, neutral)
    fit_w = np.append(weights, float(weights.max()))
    for degree in range(1, min(MAX_THRUST_CURVE_DEGREE, thrust.size - 1) + 1):
        poly = Polynomial.fit(fit_f, fit_c, degree, w=fit_w).convert()
        # The command must rise with the thrust over the whole range, or a thrust near a limit would be
        # sent as a smaller one (a fit that bends back at full throttle); and zero must be neutral.
        rises = _rises(poly, float(thrust.min()), float(thrust.max()))
        if not rises or not dead_band[0] < round(float(poly(0.0))) < dead_band[1]:
            continue
        error = float(np.abs(np.interp(np.round(poly(thrust)), table_cmd, table_thrust) - thrust).max())
        if best is None or error < best[0]:
            best = (error, poly)
    if best is None:
        best = _through_ends(thrust, cmd, neutral, table_cmd, table_thrust)
    error, poly = best
    return ThrustCurveFit(
        coefficients=tuple(clean(float(c)) for c in poly.coef),
        max_error_n=error,
        max_error_us=float(np.abs(poly(thrust) - cmd).max()),
        points=int(thrust.size),
        dead_band_us=dead_band,
        neutral_us=round(neutral),
        source=source,
    )


def thrust_curve_fits(analysis: Analysis, limits: ExportLimits) -> tuple[ThrustCurveFit, ...]:
    """Return every thruster's fit, at the voltage it runs at and with the shares of ``limits``."""
    curves, _ = thruster_curves(analysis)
    return tuple(
        thrust_curve_fit(
            c,
            float(limits.forward_n[i]),
            float(limits.reverse_n[i]),
            float(limits.forward_share[i]),
            float(limits.reverse_share[i]),
        )
        for i, c in enumerate(curves)
    )


def auv_controllers_yaml(analysis: Analysis, *, limits: ExportLimits | None = None) -> bytes:
    """Return the ROS 2 parameter file: the allocation controller chained to one thrust-curve controller
    per thruster, with its limits and its fitted thrust-to-PWM polynomial."""
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    fits = thrust_curve_fits(analysis, lim)
    tam = tam_flu(analysis)
    n = len(design.thrusters)
    joints = [f"thruster_{i}_joint" for i in range(n)]
    controllers = [f"thruster_{i}_controller" for i in range(n)]
    manager: dict[str, object] = {
        "update_rate": 200,
        "thruster_allocation_matrix_controller": {
            "type": "thruster_allocation_matrix_controller/ThrusterAllocationMatrixController"
        },
    }
    doc: dict[str, object] = {"controller_manager": {"ros__parameters": manager}}
    doc["thruster_allocation_matrix_controller"] = {
        "ros__parameters": {
            "thrusters": joints,
            "reference_controllers": controllers,
            "tam": {row: [clean(v) for v in values] for row, values in zip(TAM_ROWS, tam)},
        }
    }
    for i, fit in enumerate(fits):
        manager[controllers[i]] = {"type": "thruster_controllers/PolynomialThrustCurveController"}
        doc[controllers[i]] = {
            "ros__parameters": {
                "thruster": joints[i],
                "min_thrust": clean(-float(lim.reverse_n[i])),
                "max_thrust": clean(float(lim.forward_n[i])),
                "thrust_curve_coefficients": list(fit.coefficients),
                "min_deadband_pwm": fit.dead_band_us[0],
                "max_deadband_pwm": fit.dead_band_us[1],
                "neutral_pwm": fit.neutral_us,
            }
        }
    lines = [
        f"# auv_controllers (ROS 2) parameters for {design.name!r}, written by AUV Studio.",
        "# tam: rows x, y, z (N per N) and rx, ry, rz (N*m per N) in the FLU body frame (REP 103) about",
        f"# base_link's origin ({design.body_origin}); column i is thruster_<i>_joint, and the allocator",
        "# writes it to thruster_<i>_controller (reference_controllers, chained mode):",
        *(f"#   thruster_{i}_joint: {t.name}" for i, t in enumerate(design.thrusters)),
        f"# min_thrust / max_thrust (N): {lim.note()}.",
        "# thrust_curve_coefficients: PWM (us) = sum c_k F^k, lowest degree first, F the thrust on the vehicle",
        "# (N), a least-squares fit (weighted by dF/dPWM) to each thruster's curve, of the degree (at most",
        f"# {MAX_THRUST_CURVE_DEGREE}) with the least thrust error among those whose PWM rises over the whole range;",
        "# a PWM inside (min_deadband_pwm, max_deadband_pwm) is sent as neutral_pwm. Fit error (the thrust the",
        "# curve gives at the fitted command, against the thrust asked for, over the curve's points):",
    ]
    for i, fit in enumerate(fits):
        full = max(float(lim.forward_n[i]), float(lim.reverse_n[i]))
        share = f" ({fit.max_error_n / full:.1%} of {full:.3g} N)" if full > 0.0 else ""
        lines.append(
            f"#   thruster_{i}: at most {fit.max_error_n:.2f} N{share}, {fit.max_error_us:.0f} us, "
            f"degree {len(fit.coefficients) - 1}, {fit.points} points; {fit.source}"
        )
    body = yaml.safe_dump(doc, default_flow_style=None, sort_keys=False)
    return ("\n".join(lines) + "\n" + body).encode("utf-8")
