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
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from studio.findings import Finding
from studio.physics.open_loop import LinearPlanes

__all__ = [
    "DEPARTURE_THRESHOLD_RAD",
    "DIAGNOSIS_WINDOW_S",
    "ROTATION_PLANES",
    "Departure",
    "DepartureWatch",
    "attitude_error",
    "commanded_rotation",
    "continuous_rpy",
    "geodesic_angle",
    "rotation_vector",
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
    _recent: deque = field(default_factory=deque)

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
        rotvec, angle = attitude_error(states[:, 3:7], target_q) if error is None else error
        steps = f_cmd.shape[0]
        start = 0 if math.isinf(self.smallest_error_rad) else 1  # row 0 repeats the last chunk's end
        prior = np.minimum.accumulate(np.concatenate([[self.smallest_error_rad], angle[start:]]))[:-1]
        beyond = angle[start:] > prior + DEPARTURE_THRESHOLD_RAD + self.allowance_rad
        hit = int(np.argmax(beyond)) + start if beyond.any() else -1
        upto = steps if hit < 0 else hit
        # Keep the last DIAGNOSIS_WINDOW_S of per-step saturation and shortfall for the diagnosis.
        keep = min(upto, self._window_steps)
        if keep:
            f, res, tau = f_cmd[upto - keep : upto], residual[upto - keep : upto], tau_cmd[upto - keep : upto]
            at_bound = (np.abs(f - self.f_max_n) < 1e-9 * (1 + np.abs(self.f_max_n))) | (
                np.abs(f - self.f_min_n) < 1e-9 * (1 + np.abs(self.f_min_n))
            )
            sat = at_bound & (np.abs(f) > 0)
            short = np.any(np.abs(res) > 1e-6 * np.maximum(1.0, np.abs(tau)), axis=1).tolist()
            self._recent.extend(zip(list(sat), short, list(res)))
            while len(self._recent) > self._window_steps:
                self._recent.popleft()
        self.smallest_error_rad = float(
            min(
                self.smallest_error_rad,
                angle[start : (hit if hit >= 0 else len(angle))].min(initial=math.inf),
            )
        )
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
        if self._recent:
            sat = np.array([r[0] for r in self._recent])
            short = np.array([r[1] for r in self._recent])
            res = np.array([r[2] for r in self._recent])
            short_any = bool(short.any())
            sat_names = tuple(n for j, n in enumerate(self.thruster_names) if sat[:, j].any())
            short_moment = float(np.abs(res[:, 3 + axis]).max())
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
