"""Attitude by quaternion, and departures from the commanded attitude: when, at what speed, and why.

Attitude errors are taken on the unit quaternions, never on Euler angles (which jump by 180° at 90°
pitch): the error of q against the commanded q_d is q_e = q_d* ⊗ q, its geodesic angle
θ = 2·atan2(‖q_e,xyz‖, |q_e,w|) (the rotation that separates the two attitudes, 0…π) and its rotation
vector θ·axis in the commanded body frame (the shorter way round), whose components say which plane
the error is in.

A departure is the attitude leaving the commanded one by more than ``DEPARTURE_THRESHOLD_RAD`` beyond
the smallest error it had reached (so a pose step in transit is not one); in pose tracking a step may
also overshoot, by up to ``OVERSHOOT_ALLOWANCE`` of the commanded rotation, before it counts. The run
is diagnosed at the sample where it happens, from the same model the run used:

- ``authority``: the allocator could not make the commanded wrench at some step in the last
  ``DIAGNOSIS_WINDOW_S`` (thrusters saturated): the named thrusters were at their limits;
- ``static``: the plane's restoring stiffness W·z_G − B·z_B is negative (CG above CB) and larger than
  the Munk stiffness at that speed: gravity turned the vehicle over;
- ``hydrodynamic``: otherwise — the Munk moment (and the lift of the hull and fins, per the linearised
  planes) at that speed, in N·m/rad, beat the restoring stiffness and whatever control there was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from studio.findings import Finding
from studio.physics.open_loop import LinearPlanes

__all__ = [
    "DEPARTURE_THRESHOLD_RAD",
    "DIAGNOSIS_WINDOW_S",
    "ROTATION_PLANES",
    "CommandFlags",
    "Departure",
    "DepartureWatch",
    "Track",
    "attitude_error",
    "command_flags",
    "commanded_rotation",
    "continuous_rpy",
    "geodesic_angle",
    "rotation_vector",
    "track",
]

#: The stated threshold: an attitude more than this (rad, 3°) from the commanded one has departed.
DEPARTURE_THRESHOLD_RAD = math.radians(3.0)
#: In pose tracking a step may overshoot by this fraction of the commanded rotation first.
OVERSHOOT_ALLOWANCE = 0.2
#: Saturation within this long before a departure makes it an authority departure (s).
DIAGNOSIS_WINDOW_S = 1.0
ROTATION_PLANES = ("roll", "pitch", "yaw")


def _conj_mul(qd: np.ndarray, q: np.ndarray) -> np.ndarray:
    """q_d* ⊗ q for (…, 4) arrays (scalar first)."""
    w0, x0, y0, z0 = qd[..., 0], -qd[..., 1], -qd[..., 2], -qd[..., 3]
    w1, x1, y1, z1 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
            w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
            w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
            w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
        ],
        axis=-1,
    )


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """Return the rotation vector θ·axis (…, 3) of unit quaternions (…, 4), the shorter way round."""
    q = np.asarray(q, dtype=float)
    sign = np.where(q[..., :1] < 0.0, -1.0, 1.0)
    q = q * sign
    s = np.linalg.norm(q[..., 1:], axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    # θ/sin(θ/2) → 2 as θ → 0.
    scale = np.where(s > 1e-12, angle / np.maximum(s, 1e-300), 2.0)
    return q[..., 1:] * scale[..., None]


def geodesic_angle(q: np.ndarray, q_target: np.ndarray) -> np.ndarray:
    """Return the geodesic angle (rad, 0…π) between unit quaternions, broadcasting over leading axes."""
    e = _conj_mul(np.asarray(q_target, dtype=float), np.asarray(q, dtype=float))
    return 2.0 * np.arctan2(np.linalg.norm(e[..., 1:], axis=-1), np.abs(e[..., 0]))


def commanded_rotation(q_start: np.ndarray, q_target: np.ndarray) -> np.ndarray:
    """Return the rotation vector (3,) of q_start* ⊗ q_target: the rotation a command asks for, in the
    starting body frame (for a one-axis step, the step itself)."""
    return rotation_vector(_conj_mul(np.asarray(q_start, dtype=float), np.asarray(q_target, dtype=float)))


def attitude_error(q: np.ndarray, q_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (rotation vector (…, 3) in the commanded body frame, geodesic angle (…,)) of q against q_d."""
    e = _conj_mul(np.asarray(q_target, dtype=float), np.asarray(q, dtype=float))
    return rotation_vector(e), 2.0 * np.arctan2(np.linalg.norm(e[..., 1:], axis=-1), np.abs(e[..., 0]))


@njit(cache=True)
def continuous_rpy(quat: np.ndarray) -> np.ndarray:
    """Return zyx Euler angles (K, 3) of a quaternion track, continuous in time, for plots only.

    Each attitude has two zyx triplets, (φ, θ, ψ) and (φ + π, π − θ, ψ + π); the one nearest the previous
    sample is taken and each angle unwrapped by 2π, so a pitch through 90° reads 100°, 120° … instead of
    roll and yaw flipping by 180°. At the gimbal lock itself (cos θ = 0) roll and yaw are not defined
    apart and keep their previous values.
    """
    k_count = quat.shape[0]
    out = np.empty((k_count, 3))
    for k in range(k_count):
        w, x, y, z = quat[k, 0], quat[k, 1], quat[k, 2], quat[k, 3]
        s = 2.0 * (w * y - z * x)
        s = min(1.0, max(-1.0, s))
        theta = math.asin(s)
        locked = abs(s) > 1.0 - 1e-12
        phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        if k == 0:
            out[k, 0], out[k, 1], out[k, 2] = (0.0 if locked else phi), theta, (0.0 if locked else psi)
            continue
        p0, t0, y0 = out[k - 1, 0], out[k - 1, 1], out[k - 1, 2]
        if locked:
            # Only the pitch is defined; its two readings (θ, π − θ) are one angle here.
            best_t = theta + 2.0 * math.pi * round((t0 - theta) / (2.0 * math.pi))
            out[k, 0], out[k, 1], out[k, 2] = p0, best_t, y0
            continue
        best = 1e300
        bp, bt, by = phi, theta, psi
        for flip in range(2):
            cp = phi + (math.pi if flip else 0.0)
            ct = (math.pi - theta) if flip else theta
            cy = psi + (math.pi if flip else 0.0)
            cp += 2.0 * math.pi * round((p0 - cp) / (2.0 * math.pi))
            ct += 2.0 * math.pi * round((t0 - ct) / (2.0 * math.pi))
            cy += 2.0 * math.pi * round((y0 - cy) / (2.0 * math.pi))
            d = abs(cp - p0) + abs(ct - t0) + abs(cy - y0)
            if d < best:
                best, bp, bt, by = d, cp, ct, cy
        out[k, 0], out[k, 1], out[k, 2] = bp, bt, by
    return out


class Track(NamedTuple):
    """What a run's samples say, sample by sample (``track``): (K, …) rows like the states'."""

    error_vector_rad: np.ndarray
    """(K, 3) ``attitude_error``'s rotation vector from the commanded attitude."""
    error_rad: np.ndarray
    """(K,) ``attitude_error``'s geodesic angle."""
    angle_of_attack_rad: np.ndarray
    """(K,) α = atan2(w_r, |u_r|) through the water (``simulate.angle_of_attack``)."""
    speed_xz_m_s: np.ndarray
    """(K,) the speed through the water in the body's x–z plane, hypot(u_r, w_r)."""
    peak_speed_m_s: float
    """The largest speed through the water, ‖v_r‖ (``relative_velocity``)."""
    max_thrust_fraction: float
    """The largest |thrust| of any thruster as a fraction of its limit that way (0 if none)."""
    rpy_rad: np.ndarray
    """(K, 3) ``continuous_rpy`` of the attitudes, or (0, 3) when not asked for."""


@njit(cache=True)
def _track_kernel(states, target_q, current_ned, f_min, f_max, with_rpy):
    """One pass over states (K, 13 + N): q_e = q_d* ⊗ q with its scalar made non-negative (``vec``: its
    vector part; ``cols``: ‖vector‖, the scalar, |u_r| and w_r), whether any scalar was −0.0, the peak
    ‖v_r‖, the largest thrust fraction and, if asked, the continuous zyx angles. Each value is the same
    arithmetic, in the same order, as the numpy helpers' (``_conj_mul``, ``rotation_vector``,
    ``_body_current``, and ``np.linalg.norm``'s sum of squares, which numpy adds from the first
    component on); what goes through ``arctan2`` and ``hypot`` is left to numpy (``track``): its SIMD
    arctan2 differs from libm's in the last bit."""
    k_count = states.shape[0]
    n = states.shape[1] - 13
    w0, x0, y0, z0 = target_q[0], -target_q[1], -target_q[2], -target_q[3]
    c0, c1, c2 = current_ned[0], current_ned[1], current_ned[2]
    vec = np.empty((k_count, 3))
    cols = np.empty((4, k_count))
    negative_zero = False
    peak = -math.inf
    frac = 0.0
    for k in range(k_count):
        w1, x1, y1, z1 = states[k, 3], states[k, 4], states[k, 5], states[k, 6]
        ew = w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1
        ex = w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1
        ey = w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1
        ez = w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1
        sign = -1.0 if ew < 0.0 else 1.0
        qx, qy, qz = ex * sign, ey * sign, ez * sign
        vec[k, 0], vec[k, 1], vec[k, 2] = qx, qy, qz
        cols[0, k] = math.sqrt(qx * qx + qy * qy + qz * qz)
        cols[1, k] = ew * sign  # |ew| but for −0.0, which stays −0.0 here and is +0.0 in |ew|
        if ew == 0.0 and math.copysign(1.0, ew) < 0.0:
            negative_zero = True
        # v_r = v − Rᵀ(q)·v_c, as ``_body_current`` writes it.
        w, x, y, z = w1, x1, y1, z1
        bx = (1 - 2 * (y * y + z * z)) * c0 + 2 * (x * y + z * w) * c1 + 2 * (x * z - y * w) * c2
        by = 2 * (x * y - z * w) * c0 + (1 - 2 * (x * x + z * z)) * c1 + 2 * (y * z + x * w) * c2
        bz = 2 * (x * z + y * w) * c0 + 2 * (y * z - x * w) * c1 + (1 - 2 * (x * x + y * y)) * c2
        ur, vr, wr = states[k, 7] - bx, states[k, 8] - by, states[k, 9] - bz
        cols[2, k] = abs(ur)
        cols[3, k] = wr
        speed = math.sqrt(ur * ur + vr * vr + wr * wr)
        if speed > peak or speed != speed:  # numpy's max: a NaN wins
            peak = speed
        for j in range(n):
            t = states[k, 13 + j]
            limit = f_max[j] if t >= 0.0 else -f_min[j]
            if not (limit >= 1e-12 or limit != limit):  # np.maximum(limit, 1e-12)
                limit = 1e-12
            share = abs(t) / limit
            if share > frac or share != share:
                frac = share
    rpy = continuous_rpy(states[:, 3:7]) if with_rpy else np.empty((0, 3))
    return vec, cols, negative_zero, peak, frac, rpy


@njit(cache=True)
def _scale_rotation_vectors(vec, s, angle):
    """Make q_e's vector parts ``vec`` (K, 3) rotation vectors in place, as ``rotation_vector`` scales
    them: by θ/‖vector‖, or by 2 (the limit θ → 0) where ‖vector‖ ≤ 1e-12."""
    for k in range(vec.shape[0]):
        norm = s[k]
        # ``rotation_vector`` divides by max(‖vector‖, 1e-300), which is ‖vector‖ wherever it divides.
        scale = angle[k] / norm if norm > 1e-12 else 2.0
        vec[k, 0] *= scale
        vec[k, 1] *= scale
        vec[k, 2] *= scale


def track(
    states: np.ndarray,
    target_q: np.ndarray,
    current_ned: np.ndarray,
    f_min_n: np.ndarray,
    f_max_n: np.ndarray,
    *,
    with_rpy: bool,
) -> Track:
    """Return what the states (K, 13 + N) say sample by sample against the commanded attitude
    ``target_q`` (4,) in the water current ``current_ned`` (3,), with the thrust limits (N,) ``f_min_n``
    and ``f_max_n``: the same numbers as ``attitude_error``, ``relative_velocity`` and ``continuous_rpy``
    give, bit for bit, from two compiled passes and four numpy calls instead of some fifty.

    The geodesic angle is the rotation vector's angle: both are 2·atan2(‖vector‖, |scalar|) but for a
    scalar of −0.0, which the rotation vector keeps signed (its angle is then atan2(s, −0.0), the same
    as atan2(s, +0.0) for s > 0, but not for s = 0, which no unit quaternion has); so the second arctan2
    is taken only for a track with such a sample."""
    vec, cols, negative_zero, peak, frac, rpy = _track_kernel(
        _writable(states),
        _writable(target_q),
        _writable(current_ned),
        _writable(f_min_n),
        _writable(f_max_n),
        bool(with_rpy),
    )
    s = cols[0]
    angle = 2.0 * np.arctan2(s, cols[1])
    geodesic = 2.0 * np.arctan2(s, np.abs(cols[1])) if negative_zero else angle
    _scale_rotation_vectors(vec, s, angle)
    return Track(
        vec,
        geodesic,
        np.arctan2(cols[3], cols[2]),
        np.hypot(cols[2], cols[3]),
        float(peak),
        float(frac),
        rpy,
    )


class CommandFlags(NamedTuple):
    """Which steps' thrust commands stood at a limit and which steps' wrench fell short (``command_flags``)."""

    saturated: np.ndarray
    """(K, N) bool: the command was at its upper or lower limit, and not zero."""
    short: np.ndarray
    """(K,) bool: some component of the residual exceeded 1e-6 of the commanded one (at least 1e-6)."""
    saturated_by_thruster: np.ndarray
    """(N,) bool: the thruster was saturated at some step."""
    short_by_dof: np.ndarray
    """(6,) bool: that component fell short at some step."""
    saturated_steps: int
    short_steps: int
    worst_residual: float
    """The largest |residual| of any step and component (−inf for no steps)."""


@njit(cache=True)
def _command_flags_kernel(f_cmd, lo, lo_tol, hi, hi_tol, residual, tau_cmd):
    """``command_flags`` in one pass, as ``|f − hi| < hi_tol or |f − lo| < lo_tol, and |f| > 0`` and
    ``|r| > 1e-6·max(1, |τ|)`` element by element (numpy's comparisons: a NaN is at no limit and short
    of nothing; it wins the worst residual, as numpy's max)."""
    k_count, n = f_cmd.shape
    saturated = np.zeros((k_count, n), dtype=np.bool_)
    short = np.zeros(k_count, dtype=np.bool_)
    by_thruster = np.zeros(n, dtype=np.bool_)
    by_dof = np.zeros(6, dtype=np.bool_)
    saturated_steps = 0
    short_steps = 0
    worst = -math.inf
    for k in range(k_count):
        any_saturated = False
        for j in range(n):
            f = f_cmd[k, j]
            if (abs(f - hi[j]) < hi_tol[j] or abs(f - lo[j]) < lo_tol[j]) and abs(f) > 0.0:
                saturated[k, j] = True
                by_thruster[j] = True
                any_saturated = True
        if any_saturated:
            saturated_steps += 1
        for i in range(6):
            r = abs(residual[k, i])
            scale = abs(tau_cmd[k, i])
            if not (scale > 1.0 or scale != scale):  # np.maximum(1.0, scale)
                scale = 1.0
            if r > 1e-6 * scale:
                short[k] = True
                by_dof[i] = True
            if r > worst or r != r:
                worst = r
        if short[k]:
            short_steps += 1
    return saturated, short, by_thruster, by_dof, saturated_steps, short_steps, worst


def command_flags(
    f_cmd: np.ndarray,
    lower_n: np.ndarray,
    lower_tol_n: np.ndarray,
    upper_n: np.ndarray,
    upper_tol_n: np.ndarray,
    residual: np.ndarray,
    tau_cmd: np.ndarray,
) -> CommandFlags:
    """Return which of K steps' thrust commands ``f_cmd`` (K, N) stood within ``upper_tol_n`` of
    ``upper_n`` or ``lower_tol_n`` of ``lower_n`` (N,) (and were not zero), and which steps' ``residual``
    (K, 6) was short of ``tau_cmd`` (K, 6): one compiled pass for the run's findings and the departure
    watch's diagnosis (each passes its own tolerances)."""
    saturated, short, by_thruster, by_dof, saturated_steps, short_steps, worst = _command_flags_kernel(
        _writable(f_cmd),
        _writable(lower_n),
        _writable(lower_tol_n),
        _writable(upper_n),
        _writable(upper_tol_n),
        _writable(residual),
        _writable(tau_cmd),
    )
    return CommandFlags(
        saturated, short, by_thruster, by_dof, int(saturated_steps), int(short_steps), float(worst)
    )


def _writable(a: np.ndarray) -> np.ndarray:
    """``a`` as a writable C-contiguous float array (a copy only if it is not one), so that every caller
    of ``_track_kernel`` meets the one compiled type variant (a read-only array is another type)."""
    a = np.ascontiguousarray(a, dtype=float)
    return a if a.flags.writeable else a.copy()


def _body_current(q: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """Rᵀ(q)·v_c for (K, 4) quaternions."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    c0, c1, c2 = current_ned
    return np.stack(
        [
            (1 - 2 * (y * y + z * z)) * c0 + 2 * (x * y + z * w) * c1 + 2 * (x * z - y * w) * c2,
            2 * (x * y - z * w) * c0 + (1 - 2 * (x * x + z * z)) * c1 + 2 * (y * z + x * w) * c2,
            2 * (x * z + y * w) * c0 + 2 * (y * z - x * w) * c1 + (1 - 2 * (x * x + y * y)) * c2,
        ],
        axis=1,
    )


def relative_velocity(states: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """Return the body velocity through the water v_r = v − Rᵀv_c (K, 3) of states (K, 13 + N)."""
    return states[:, 7:10] - _body_current(states[:, 3:7], np.asarray(current_ned, dtype=float))


def munk_stiffness(planes: LinearPlanes, v_r: np.ndarray, axis: int) -> float:
    """Return the destabilising stiffness (N·m/rad) the flow v_r (3,) gives rotational DoF ``axis``
    (0 roll, 1 pitch, 2 yaw): the moment per radian of turning the body against that flow.

    Pitch: M_w(u_r)·u_r of the linearised planes (w = u_r·sin θ: the Munk moment, the hull's lift at its
    centre of pressure and the fins), less the Munk moment's stabilising part from flow along z,
    (A₃₃ − A₁₁)·w_r²; yaw likewise with −N_v(u_r)·u_r and v_r; roll (A₃₃ − A₂₂)(v_r² − w_r²), the Munk
    moment of a sideways flow. Negative: the flow steadies that DoF.
    """
    u, v, w = (float(c) for c in v_r)
    added = planes.added_mass_diag
    if axis == 0:
        return float((added[2] - added[1]) * (v * v - w * w))
    jac = planes.force_jacobian(np.array([u]))[0]
    if axis == 1:
        return float(jac[4, 2] * u - (added[2] - added[0] + planes.munk_delta_kg[0]) * w * w)
    return float(-jac[5, 1] * u - (added[1] - added[0] - planes.munk_delta_kg[1]) * v * v)


@dataclass(frozen=True)
class Departure:
    """A departure from the commanded attitude and its diagnosis (see the module doc)."""

    t_s: float
    speed_m_s: float
    """Speed through the water at that moment."""
    error_rad: float
    """Geodesic angle from the commanded attitude."""
    plane: str
    """``roll``, ``pitch`` or ``yaw``: the largest component of the error's rotation vector."""
    cause: str
    """``hydrodynamic``, ``static`` or ``authority``."""
    munk_stiffness_nm_per_rad: float
    restoring_stiffness_nm_per_rad: float
    """W·z_G − B·z_B-type stiffness of the plane; negative when gravity turns the vehicle over."""
    authority_nm: float
    """The layout's pure moment capacity in that plane (the smaller of the two directions)."""
    saturated_thrusters: tuple[str, ...] = ()
    moment_short_nm: float = 0.0
    """Largest moment the allocator could not make in that plane within the diagnosis window."""
    closed_loop: bool = True
    """The controller was acting on the attitude (hold or pose), not an open-loop run."""

    @property
    def code(self) -> str:
        """The finding code, ``departure-<cause>``."""
        return f"departure-{self.cause}"

    def finding(self) -> Finding:
        """Return the departure as a Finding (warning; its code names the cause)."""
        head = (
            f"attitude departed {math.degrees(DEPARTURE_THRESHOLD_RAD):.0f}° from the commanded one at "
            f"t = {self.t_s:.2f} s, {self.speed_m_s:.2f} m/s through the water ({self.plane})"
        )
        k, g, cap = self.munk_stiffness_nm_per_rad, self.restoring_stiffness_nm_per_rad, self.authority_nm
        if self.cause == "authority":
            why = (
                f"thrust authority — {', '.join(self.saturated_thrusters) or 'the thrusters'} at their limits "
                f"could not make {self.moment_short_nm:.3g} N·m more of {self.plane} moment (capacity "
                f"{cap:.3g} N·m; the Munk stiffness there is {k:.3g} N·m/rad)"
            )
        elif self.cause == "static":
            why = (
                f"static instability — CG above CB in {self.plane} (restoring stiffness {g:.3g} N·m/rad): "
                f"gravity turns the vehicle over, more than the Munk moment's {k:.3g} N·m/rad"
            )
        elif self.closed_loop:
            why = (
                f"hydrodynamic — the Munk moment, {k:.3g} N·m/rad at that speed, beat the restoring "
                f"{g:.3g} N·m/rad and the control ({cap:.3g} N·m of {self.plane} authority)"
            )
        else:
            why = (
                f"hydrodynamic — the Munk moment, {k:.3g} N·m/rad at that speed, beat the restoring "
                f"{g:.3g} N·m/rad, and nothing else holds the attitude open loop"
            )
        return Finding(
            self.code,  # type: ignore[arg-type]
            "warning",
            f"{head}: {why}",
            {
                "t_s": self.t_s,
                "speed_m_s": self.speed_m_s,
                "error_rad": self.error_rad,
                "munk_stiffness_nm_per_rad": k,
                "restoring_stiffness_nm_per_rad": g,
                "authority_nm": cap,
                "moment_short_nm": self.moment_short_nm,
            },
            subject=self.plane,
        )


@njit(cache=True)
def _first_departure(angle, start, smallest, threshold, allowance):
    """Return (the first sample k ≥ ``start`` whose ``angle`` exceeds the smallest before it — ``smallest``
    and ``angle[start:k]`` — plus ``threshold`` plus ``allowance``, or −1; the smallest angle up to it, or
    to the end, and ``smallest``). numpy's order and NaN rules: the running smallest is
    ``np.minimum.accumulate``'s (a NaN stays), the bound (smallest + threshold) + allowance, and the new
    smallest Python's ``min(smallest, angle[start:k].min(initial=inf))`` (a NaN there loses)."""
    running = smallest
    seen = math.inf
    hit = -1
    for k in range(start, angle.shape[0]):
        a = angle[k]
        if a > (running + threshold) + allowance:
            hit = k
            break
        if a < running or a != a:
            running = a
        if a < seen or a != a:
            seen = a
    return hit, (seen if seen < smallest else smallest)


@dataclass
class DepartureWatch:
    """Watch a run for the first departure, chunk by chunk (``simulate`` gives it the whole run).

    ``closed_loop``: the controller acts on the attitude (hold or pose), in the planes ``held`` says;
    ``allowance_rad``: the extra
    error a pose step may overshoot by. ``restoring_nm_per_rad`` (3,) and ``authority_nm`` (3,) per
    rotational DoF, ``planes`` the model's linearisation (for the Munk stiffness), ``current_ned`` the
    water's velocity.
    """

    closed_loop: bool
    planes: LinearPlanes
    restoring_nm_per_rad: np.ndarray
    authority_nm: np.ndarray
    current_ned: np.ndarray
    f_min_n: np.ndarray
    f_max_n: np.ndarray
    thruster_names: tuple[str, ...]
    dt_s: float
    allowance_rad: float = 0.0
    held: tuple[bool, bool, bool] = (True, True, True)
    """Per roll, pitch, yaw: the controller acts on that plane (a plane no thruster turns runs open loop)."""
    smallest_error_rad: float = math.inf
    fired: Departure | None = None
    # The last DIAGNOSIS_WINDOW_S of steps: per step and thruster whether it was at a limit, per step
    # whether the wrench fell short, and its residual (6,).
    _recent_saturated: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))
    _recent_short: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    _recent_residual: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))

    @property
    def _window_steps(self) -> int:
        return max(1, int(round(DIAGNOSIS_WINDOW_S / self.dt_s)))

    def observe(
        self,
        t0_s: float,
        states: np.ndarray,
        target_q: np.ndarray,
        f_cmd: np.ndarray,
        residual: np.ndarray,
        tau_cmd: np.ndarray,
        error: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> Departure | None:
        """Look at a chunk: ``states`` (K + 1, ·) from t0_s, the K steps' thrust commands, residuals and
        commanded wrenches (``error``: their ``attitude_error`` against ``target_q``, if already at hand).
        Return the departure if it happened in this chunk (only the first one)."""
        if self.fired is not None or states.shape[0] == 0:
            return None
        if error is None:
            seen = track(states, target_q, self.current_ned, self.f_min_n, self.f_max_n, with_rpy=False)
            rotvec, angle = seen.error_vector_rad, seen.error_rad
        else:
            rotvec, angle = error
        steps = f_cmd.shape[0]
        start = 0 if math.isinf(self.smallest_error_rad) else 1  # row 0 repeats the last chunk's end
        hit, smallest = _first_departure(
            _writable(angle),
            start,
            float(self.smallest_error_rad),
            DEPARTURE_THRESHOLD_RAD,
            float(self.allowance_rad),
        )
        hit = int(hit)
        upto = steps if hit < 0 else hit
        # Keep the last DIAGNOSIS_WINDOW_S of per-step saturation and shortfall for the diagnosis.
        keep = min(upto, self._window_steps)
        if keep:
            res = residual[upto - keep : upto]
            flags = command_flags(
                f_cmd[upto - keep : upto],
                self.f_min_n,
                1e-9 * (1 + np.abs(self.f_min_n)),
                self.f_max_n,
                1e-9 * (1 + np.abs(self.f_max_n)),
                res,
                tau_cmd[upto - keep : upto],
            )
            sat, short = flags.saturated, flags.short
            window = self._window_steps
            if self._recent_short.size:
                sat = np.concatenate([self._recent_saturated, sat])[-window:]
                short = np.concatenate([self._recent_short, short])[-window:]
                res = np.concatenate([self._recent_residual, res])[-window:]
            self._recent_saturated, self._recent_short, self._recent_residual = sat, short, res
        self.smallest_error_rad = float(smallest)
        if hit < 0:
            return None
        self.fired = self._diagnose(t0_s + hit * self.dt_s, states[hit], rotvec[hit], float(angle[hit]))
        return self.fired

    def _diagnose(self, t_s: float, x: np.ndarray, rotvec: np.ndarray, angle: float) -> Departure:
        axis = int(np.argmax(np.abs(rotvec)))
        v_r = relative_velocity(x[None], self.current_ned)[0]
        speed = float(np.linalg.norm(v_r))
        k = munk_stiffness(self.planes, v_r, axis)
        g = float(self.restoring_nm_per_rad[axis])
        cap = float(self.authority_nm[axis])
        sat_names: tuple[str, ...] = ()
        short_moment = 0.0
        short_any = False
        if self._recent_short.size:
            short_any = bool(self._recent_short.any())
            by_thruster = np.asarray(self._recent_saturated.any(axis=0))
            sat_names = tuple(n for j, n in enumerate(self.thruster_names) if by_thruster[j])
            short_moment = float(np.abs(self._recent_residual[:, 3 + axis]).max())
        closed = self.closed_loop and self.held[axis]
        if closed and short_any:
            cause = "authority"
        elif g < 0.0 and -g >= k:
            cause = "static"
        else:
            cause = "hydrodynamic"
        return Departure(
            t_s=t_s,
            speed_m_s=speed,
            error_rad=angle,
            plane=ROTATION_PLANES[axis],
            cause=cause,
            munk_stiffness_nm_per_rad=k,
            restoring_stiffness_nm_per_rad=g,
            authority_nm=cap,
            saturated_thrusters=sat_names if cause == "authority" else (),
            moment_short_nm=short_moment if cause == "authority" else 0.0,
            closed_loop=closed,
        )
