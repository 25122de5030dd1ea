"""Thrust against advance speed: the bilinear thruster model, as plain functions of arrays and floats.

A propeller turning at n rev/s in water that flows into it at the advance speed V_a makes

    T = T_|n|n·|n|·n − T_|n|Va·|n|·V_a

the bilinear model of Blanke (1981, *Ship propulsion losses related to automated steering and prime mover
control*, PhD thesis, Technical University of Denmark), given by Fossen (1994, *Guidance and Control of Ocean
Vehicles*, p. 246) and Fossen (2021, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
ch. 9). It is the open-water thrust coefficient taken linear in the advance ratio, K_T(J) = K_T0·(1 − J/J₀)
with J = V_a/(n·D): T_|n|n = ρD⁴K_T0 and T_|n|Va = ρD³K_T0/J₀. Written against the bollard thrust T_max
at full-throttle shaft speed n_max (the measured table), with n̂ = n/n_max:

    T = T_max·(n̂² − n̂·a),    a = V_a / (n_max·D·J₀)

so at full throttle the thrust left is 1 − a, and the bollard thrust T_b = T_max·n̂² of the command that
makes a thrust T at that inflow is n̂ = (a + √(a² + 4T/T_max))/2 squared.

V_a is the water's speed into the propeller along the thrust direction: the velocity of the thruster
relative to the water, (ν_r + ω × r)·e with e = d for forward thrust and −d for reverse. V_a ≤ 0 (water
pushed in from behind) is given no credit: the bilinear model is fitted to the first quadrant, and the
station-keeping and capacity figures built on it should not count on thrust that inflow might add.

J₀, the advance ratio of zero thrust, is not on the T200's data sheet (Blue Robotics publishes bollard data
only); the catalog states the value it assumes. Power at inflow is taken as the measured bollard power of
the command (shaft speed) that makes the thrust: propeller torque falls more slowly with J than thrust does,
so this is an upper bound on the electrical power, not an estimate of it.

``delivered_thrust`` is the other way round: the thrust a command of bollard thrust T_b makes at V_a,
T_max·(n̂² − n̂·a) with n̂ = √(T_b/T_max), never below zero — what a simulator whose thruster state is the
commanded (bollard) thrust applies at each step.

Two forms: numpy functions for the analysis (``thrust_left``, ``bollard_equivalent``, ``delivered_thrust``)
and scalar ``@njit`` kernels (``*_kernel``) with the same arithmetic, for the simulator's per-step loop; a
test checks that they agree.

The simulator's thruster state is the command written as the thrust it makes at rest, jets included:
c = s·T_b with s the jet share (``studio.vehicle.jets``), so at rest nothing differs from a plain lagged
thrust. In those units the same model reads

    T = c − g·√c·V_a⁺,    g = √(s·T_max) / (n_max·D·J₀)

(multiply ``delivered_thrust`` by s and write T_b = c/s), and its inverse, the command for a thrust T, is
c = ((g·V_a⁺ + √(g²·V_a⁺² + 4T))/2)². ``inflow_gain`` gives g; ``command_thrust_kernel`` and
``command_for_thrust_kernel`` are the two directions, exact (c itself) at V_a ≤ 0, and a test checks them
against ``delivered_thrust`` and ``bollard_equivalent``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "advance_speeds",
    "bollard_equivalent",
    "bollard_equivalent_kernel",
    "command_for_thrust",
    "command_for_thrust_kernel",
    "command_thrust",
    "command_thrust_kernel",
    "delivered_thrust",
    "delivered_thrust_kernel",
    "inflow_gain",
    "thrust_left",
    "thrust_left_kernel",
]

FloatArray = NDArray[np.float64]


def _loading(advance_speed_m_s, full_speed_rps, diameter_m, j0):
    """a = V_a/(n_max·D·J₀), with no credit for V_a ≤ 0."""
    return np.maximum(np.asarray(advance_speed_m_s, dtype=float), 0.0) / (
        np.asarray(full_speed_rps, dtype=float) * diameter_m * j0
    )


def thrust_left(
    advance_speed_m_s: ArrayLike, full_speed_rps: ArrayLike, diameter_m: ArrayLike, j0: ArrayLike
) -> FloatArray:
    """Return the share of its bollard thrust a thruster at full throttle keeps at advance speed V_a.

    1 − V_a/(n_max·D·J₀), clipped to [0, 1] (see the module docstring). Broadcasts over arrays.
    """
    return np.asarray(
        np.clip(1.0 - _loading(advance_speed_m_s, full_speed_rps, diameter_m, j0), 0.0, 1.0), dtype=float
    )


def bollard_equivalent(
    thrust_n: ArrayLike,
    advance_speed_m_s: ArrayLike,
    max_thrust_n: ArrayLike,
    full_speed_rps: ArrayLike,
    diameter_m: ArrayLike,
    j0: ArrayLike,
) -> FloatArray:
    """Return the bollard thrust (N, ≥ 0) of the command that makes |thrust_n| at advance speed V_a.

    T_max·n̂² with n̂ = (a + √(a² + 4|T|/T_max))/2; above T_max·(1 − a) it exceeds T_max (the command
    would be beyond full throttle). Broadcasts over arrays.
    """
    a = _loading(advance_speed_m_s, full_speed_rps, diameter_m, j0)
    t_max = np.asarray(max_thrust_n, dtype=float)
    n_hat = 0.5 * (a + np.sqrt(a * a + 4.0 * np.abs(np.asarray(thrust_n, dtype=float)) / t_max))
    return np.asarray(t_max * n_hat * n_hat, dtype=float)


def delivered_thrust(
    bollard_thrust_n: ArrayLike,
    advance_speed_m_s: ArrayLike,
    max_thrust_n: ArrayLike,
    full_speed_rps: ArrayLike,
    diameter_m: ArrayLike,
    j0: ArrayLike,
) -> FloatArray:
    """Return the thrust magnitude (N, ≥ 0) a command of bollard thrust |T_b| makes at advance speed V_a.

    T_max·(n̂² − n̂·a) with n̂ = √(|T_b|/T_max), clipped at 0: the inverse of ``bollard_equivalent``.
    """
    a = _loading(advance_speed_m_s, full_speed_rps, diameter_m, j0)
    t_max = np.asarray(max_thrust_n, dtype=float)
    n_hat = np.sqrt(np.abs(np.asarray(bollard_thrust_n, dtype=float)) / t_max)
    return np.asarray(np.maximum(t_max * (n_hat * n_hat - n_hat * a), 0.0), dtype=float)


def inflow_gain(
    max_thrust_n: ArrayLike,
    full_speed_rps: ArrayLike,
    diameter_m: ArrayLike,
    j0: ArrayLike,
    jet_share: ArrayLike,
) -> FloatArray:
    """Return g = √(s·T_max)/(n_max·D·J₀) (√N·s/m): the thrust a command c loses per √c and per m/s of
    advance speed, in the simulator's units (the module docstring). Broadcasts over arrays."""
    t_max = np.asarray(max_thrust_n, dtype=float)
    share = np.asarray(jet_share, dtype=float)
    return np.asarray(
        np.sqrt(share * t_max)
        / (
            np.asarray(full_speed_rps, dtype=float)
            * np.asarray(diameter_m, dtype=float)
            * np.asarray(j0, dtype=float)
        ),
        dtype=float,
    )


def command_thrust(command_n: ArrayLike, advance_speed_m_s: ArrayLike, gain: ArrayLike) -> FloatArray:
    """Return the thrust magnitude (N, ≥ 0) of a command |c| (N at rest) at advance speed V_a: c − g·√c·V_a⁺."""
    c = np.abs(np.asarray(command_n, dtype=float))
    va = np.maximum(np.asarray(advance_speed_m_s, dtype=float), 0.0)
    return np.asarray(np.maximum(c - np.asarray(gain, dtype=float) * np.sqrt(c) * va, 0.0), dtype=float)


def command_for_thrust(thrust_n: ArrayLike, advance_speed_m_s: ArrayLike, gain: ArrayLike) -> FloatArray:
    """Return the command (N at rest, ≥ 0) that makes |thrust_n| at advance speed V_a: the inverse of
    ``command_thrust``."""
    t = np.abs(np.asarray(thrust_n, dtype=float))
    gv = np.asarray(gain, dtype=float) * np.maximum(np.asarray(advance_speed_m_s, dtype=float), 0.0)
    root = 0.5 * (gv + np.sqrt(gv * gv + 4.0 * t))
    return np.asarray(np.where(gv > 0.0, root * root, t), dtype=float)


def advance_speeds(
    relative_velocity_body: ArrayLike, positions_m: ArrayLike, directions: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Return the advance speeds (N,) of forward and of reverse thrust for a body moving through the water.

    ``relative_velocity_body`` is ν_r = [u v w p q r] of the vehicle relative to the water (m/s, rad/s); a
    thruster at r with direction d moves at v_r + ω × r, so its forward-thrust advance speed is that
    velocity along d and its reverse-thrust one the opposite.
    """
    nu = np.asarray(relative_velocity_body, dtype=float)
    r = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    # ω × r written out (np.cross costs ~25 µs a call: the report asks at every step of its top-speed
    # searches); the same products and differences as np.cross, so the same bits.
    p, q, s = float(nu[3]), float(nu[4]), float(nu[5])
    rx, ry, rz = r[:, 0], r[:, 1], r[:, 2]
    v = np.empty_like(r)
    v[:, 0] = q * rz - s * ry
    v[:, 1] = s * rx - p * rz
    v[:, 2] = p * ry - q * rx
    v += nu[:3][None, :]
    along = np.einsum("ij,ij->i", v, d)
    return along, -along


@njit(cache=True, inline="always")
def thrust_left_kernel(
    advance_speed_m_s: float, full_speed_rps: float, diameter_m: float, j0: float
) -> float:
    """Scalar ``thrust_left`` for compiled loops (same arithmetic)."""
    a = max(advance_speed_m_s, 0.0) / (full_speed_rps * diameter_m * j0)
    return min(max(1.0 - a, 0.0), 1.0)


@njit(cache=True, inline="always")
def bollard_equivalent_kernel(
    thrust_n: float,
    advance_speed_m_s: float,
    max_thrust_n: float,
    full_speed_rps: float,
    diameter_m: float,
    j0: float,
) -> float:
    """Scalar ``bollard_equivalent`` for compiled loops (same arithmetic)."""
    a = max(advance_speed_m_s, 0.0) / (full_speed_rps * diameter_m * j0)
    n_hat = 0.5 * (a + math.sqrt(a * a + 4.0 * abs(thrust_n) / max_thrust_n))
    return max_thrust_n * n_hat * n_hat


@njit(cache=True, inline="always")
def delivered_thrust_kernel(
    bollard_thrust_n: float,
    advance_speed_m_s: float,
    max_thrust_n: float,
    full_speed_rps: float,
    diameter_m: float,
    j0: float,
) -> float:
    """Scalar ``delivered_thrust`` for compiled loops (same arithmetic)."""
    a = max(advance_speed_m_s, 0.0) / (full_speed_rps * diameter_m * j0)
    n_hat = math.sqrt(abs(bollard_thrust_n) / max_thrust_n)
    return max(max_thrust_n * (n_hat * n_hat - n_hat * a), 0.0)


@njit(cache=True, inline="always")
def command_thrust_kernel(command_n: float, advance_speed_m_s: float, gain: float) -> float:
    """Scalar ``command_thrust`` for compiled loops: c − g·√c·V_a⁺ for c = |command_n|, exactly c at V_a ≤ 0."""
    c = abs(command_n)
    if advance_speed_m_s <= 0.0 or gain == 0.0:
        return c
    return max(c - gain * math.sqrt(c) * advance_speed_m_s, 0.0)


@njit(cache=True, inline="always")
def command_for_thrust_kernel(thrust_n: float, advance_speed_m_s: float, gain: float) -> float:
    """Scalar ``command_for_thrust`` for compiled loops: exactly |thrust_n| at V_a ≤ 0."""
    t = abs(thrust_n)
    if advance_speed_m_s <= 0.0 or gain == 0.0:
        return t
    gv = gain * advance_speed_m_s
    root = 0.5 * (gv + math.sqrt(gv * gv + 4.0 * t))
    return root * root
