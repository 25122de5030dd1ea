"""Unit quaternions for attitude (Fossen 2021, §2.2.2), written for numba so the integrator can use them.

Convention: q = [w, x, y, z] (scalar first) rotates body vectors into the NED frame,
v_n = R(q)·v_b; Euler angles (roll φ, pitch θ, yaw ψ) follow the zyx convention, for output only.
Hovering vehicles pass through θ = ±90°, where Euler rates are singular; the quaternion is not.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "quat_derivative",
    "quat_from_euler",
    "quat_multiply",
    "quat_normalize",
    "quat_to_euler",
    "rotation_matrix",
    "rotation_matrix_into",
]


@njit(cache=True)
def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the Hamilton product a ⊗ b."""
    out = np.empty(4)
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


@njit(cache=True)
def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Return q / |q| (the integrator renormalises after every step)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return q / n


@njit(cache=True)
def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Return R(q), body → NED (Fossen 2021, Eq. 2.72)."""
    r = np.empty((3, 3))
    rotation_matrix_into(q, r)
    return r


@njit(cache=True, inline="always")
def rotation_matrix_into(q: np.ndarray, r: np.ndarray) -> None:
    """Write R(q) into the (3, 3) array ``r`` (no allocation, for the integrator's inner loop)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    r[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[0, 1] = 2.0 * (x * y - z * w)
    r[0, 2] = 2.0 * (x * z + y * w)
    r[1, 0] = 2.0 * (x * y + z * w)
    r[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[1, 2] = 2.0 * (y * z - x * w)
    r[2, 0] = 2.0 * (x * z - y * w)
    r[2, 1] = 2.0 * (y * z + x * w)
    r[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def quat_derivative(q: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Return q̇ = ½·q ⊗ [0, ω] for body rates ω = [p, q, r] (Fossen 2021, Eq. 2.86)."""
    out = np.empty(4)
    p, qq, r = omega[0], omega[1], omega[2]
    out[0] = 0.5 * (-q[1] * p - q[2] * qq - q[3] * r)
    out[1] = 0.5 * (q[0] * p + q[2] * r - q[3] * qq)
    out[2] = 0.5 * (q[0] * qq + q[3] * p - q[1] * r)
    out[3] = 0.5 * (q[0] * r + q[1] * qq - q[2] * p)
    return out


@njit(cache=True)
def quat_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Return the unit quaternion of zyx Euler angles (rad)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    q = np.empty(4)
    q[0] = cr * cp * cy + sr * sp * sy
    q[1] = sr * cp * cy - cr * sp * sy
    q[2] = cr * sp * cy + sr * cp * sy
    q[3] = cr * cp * sy - sr * sp * cy
    return q


@njit(cache=True)
def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """Return zyx Euler angles [roll, pitch, yaw] (rad) of a unit quaternion, for output."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out = np.empty(3)
    out[0] = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    out[1] = math.asin(min(1.0, max(-1.0, s)))
    out[2] = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return out
