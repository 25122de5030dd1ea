"""How good a thruster layout is for a stated :class:`~studio.optimize.problem.Objective`.

All terms are in newtons so that a weighted mix adds like with like: forces as they are, moments divided
by the reference length L (the same L that scales the moment rows for rank decisions, Fossen 2021 §11.2 on
thrust allocation). Capacities come from the exact wrench zonotope (``studio.physics.envelope``), σ_min from
the SVD of the scaled allocation matrix, offsets from ``studio.physics.alignment`` and the N−1 loss from
``studio.physics.allocation.n_minus_one``. The simulated manoeuvre score runs the full 6-DoF model open loop
(``studio.sim.batch``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from studio.optimize.problem import Objective
from studio.physics.alignment import thrust_drag_alignment
from studio.physics.allocation import DOF_NAMES, n_minus_one
from studio.physics.envelope import envelope_unchecked, moment_weights

__all__ = ["Score", "required_capacity", "scaled_required_rows", "score_layout", "soft_capacity"]

FloatArray = NDArray[np.float64]
RANK_TOL = 1e-9
#: Fraction of an axis's capacity commanded in the simulated manoeuvre (headroom for the allocator).
MANOEUVRE_THRUST_FRACTION = 0.9
#: The power objective's penalty (W) for a layout that cannot hold station: above any layout's real power.
POWER_NOT_HELD_W = 1.0e5


@dataclass(frozen=True)
class Score:
    """One layout's objective value (higher is better) and the terms it is made of."""

    value: float
    capacity_n: float
    """Worst pure-axis capacity over the required DoF, both signs (moments over L), N; or the worst
    fraction of the targets when targets are given (dimensionless)."""
    sigma_min_n: float
    offset_penalty_n: float
    n_minus_one_loss_n: float
    manoeuvre_m_s: float | None
    max_wrench: tuple[tuple[float, float], ...]
    """(6, 2) signed capacities per axis, N and N·m."""
    power_w: float | None = None
    """Station-keeping power of the ``power`` objective (W), when it was computed."""

    def to_dict(self) -> dict:
        """Return the score as JSON-ready numbers."""
        return {
            "value": self.value,
            "capacity_n": self.capacity_n,
            "sigma_min_n": self.sigma_min_n,
            "offset_penalty_n": self.offset_penalty_n,
            "n_minus_one_loss_n": self.n_minus_one_loss_n,
            "manoeuvre_m_s": self.manoeuvre_m_s,
            "max_wrench": {name: list(pair) for name, pair in zip(DOF_NAMES, self.max_wrench)},
            "power_w": self.power_w,
        }


def required_capacity(max_wrench: FloatArray, objective: Objective, reference_length_m: float) -> float:
    """Return the worst capacity over the required DoF and both signs, in N (moments over L) or target fractions."""
    idx = list(objective.dof_indices)
    both = np.minimum(-max_wrench[idx, 0], max_wrench[idx, 1])
    if objective.targets is not None:
        return float((both / np.array(objective.targets)).min())
    scale = np.where(np.array(idx) >= 3, reference_length_m, 1.0)
    return float((both / scale).min())


def soft_capacity(envelope, objective: Objective, reference_length_m: float, beta: float) -> float:
    """Return a smooth stand-in for ``required_capacity``: the soft-min of every facet's bound on every axis.

    The capacity along ±e_k is min over facets with ±n_k > 0 of h(n)/|n_k| (``axis_capacities``), and the
    objective the min of those over the required axes: a min of mins, with kinks wherever the binding facet
    changes. The log-sum-exp soft-min −(c/β) log Σ exp(−β r/c) over all those ratios r (c the smallest, so β
    is relative) is smooth and within (c/β) log K below the true value — a quasi-Newton step can climb it.
    """
    if not np.asarray(envelope.axis_in_span)[list(objective.dof_indices)].all():
        return 0.0  # a required axis the layout cannot push along at all: capacity 0, as required_capacity
    normals = np.asarray(envelope.normals)
    offsets = np.asarray(envelope.offsets)
    ratios = []
    for j, k in enumerate(objective.dof_indices):
        scale = (
            objective.targets[j] if objective.targets is not None else (reference_length_m if k >= 3 else 1.0)
        )
        for sign in (1.0, -1.0):
            n_k = sign * normals[:, k]
            bounded = n_k > 1e-9
            if not bounded.any():
                return 0.0
            ratios.append(offsets[bounded] / n_k[bounded] / scale)
    r = np.concatenate(ratios)
    c = float(r.min())
    if c <= 0.0:
        return c
    return float(c - c / beta * math.log(np.exp(-beta * (r - c) / c).sum()))


def scaled_required_rows(
    B: FloatArray, f_min: FloatArray, f_max: FloatArray, objective: Objective, length_m: float
) -> FloatArray:
    """Return M: the required rows of diag(1, 1, 1, 1/L, 1/L, 1/L) B, each column times its mean bound, N."""
    rows = list(objective.dof_indices)
    return (moment_weights(length_m)[:, None] * B * (0.5 * (f_max - f_min))[None, :])[rows]


def _sigma_min(
    B: FloatArray, f_min: FloatArray, f_max: FloatArray, objective: Objective, length_m: float
) -> float:
    scaled = scaled_required_rows(B, f_min, f_max, objective, length_m)
    if scaled.shape[1] < scaled.shape[0]:
        return 0.0
    return float(np.linalg.svd(scaled, compute_uv=False)[scaled.shape[0] - 1])


def _offset_penalty(
    B: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    drag_centres_m: FloatArray,
    objective: Objective,
    length_m: float,
) -> float:
    """Return Σ over required translations of (thrust-line offset × full thrust along the axis) / L, N.

    Full thrust along e_k is the support of the force set, Σ_i max(f_min_i d_ik, f_max_i d_ik): what the
    thrusters can push along the axis with the moments left free, which is what an offset thrust line turns
    into a parasitic moment.
    """
    translations = [k for k in objective.dof_indices if k < 3]
    if not translations:
        return 0.0
    alignment = thrust_drag_alignment(B, drag_centres_m, rel_tol=RANK_TOL)
    total = 0.0
    for k in translations:
        a = alignment[k]
        if a.attainable and a.offset_distance_m is not None:
            full = float(np.maximum(f_min * B[k], f_max * B[k]).sum())
            total += a.offset_distance_m * full / length_m
    return total


def score_layout(
    B: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    objective: Objective,
    *,
    reference_length_m: float,
    drag_centres_m: FloatArray,
    manoeuvre: Callable[[], float] | None = None,
    power: Callable[[], tuple[float, bool, float]] | None = None,
    full: bool = True,
    soft_beta: float | None = None,
) -> Score:
    """Score the layout with allocation matrix ``B`` (6, N) and thrust bounds f_min ≤ 0 ≤ f_max (N,).

    ``manoeuvre`` is a callable ``() -> m/s`` that runs the simulated score; it is called only when the
    objective uses it; ``power`` likewise a callable ``() -> (W, held, shortfall)`` for the power objective,
    whose value is −W, or −(POWER_NOT_HELD_W + shortfall) when station cannot be held (so every layout that
    holds it ranks above every one that does not). ``full=False`` (the search's inner loop) skips the terms
    the objective does not use: the capacities of a σ_min or power objective come back NaN. ``soft_beta`` replaces the worst capacity by its
    smooth soft-min (``soft_capacity``), for the refinement's quasi-Newton step.
    """
    L = reference_length_m
    kind = objective.kind
    if full or kind not in ("sigma-min", "power"):
        env = envelope_unchecked(B, f_min, f_max, RANK_TOL, L)
        mw = np.array(env.max_wrench)
        capacity = (
            required_capacity(mw, objective, L)
            if soft_beta is None
            else soft_capacity(env, objective, L, soft_beta)
        )
    else:
        mw = np.full((6, 2), math.nan)
        capacity = math.nan
    needs_sigma = full or kind == "sigma-min" or (kind == "mix" and objective.sigma_min_weight > 0)
    sigma = _sigma_min(B, f_min, f_max, objective, L) if needs_sigma else math.nan
    offset = 0.0
    n1_loss = 0.0
    speed: float | None = None
    if kind == "mix":
        if objective.offset_weight > 0:
            offset = _offset_penalty(B, f_min, f_max, drag_centres_m, objective, L)
        if objective.n_minus_one_weight > 0:
            losses = n_minus_one(B, f_min, f_max, reference_length_m=L, envelope=env, rel_tol=RANK_TOL)
            worst = min(required_capacity(np.array(loss.max_wrench), objective, L) for loss in losses)
            n1_loss = max(capacity - worst, 0.0)
    if kind == "manoeuvre" or (kind == "mix" and objective.manoeuvre_weight > 0):
        if manoeuvre is None:
            raise ValueError("the manoeuvre score needs its manoeuvre callable")
        speed = float(manoeuvre()) if capacity > 0 else 0.0
    watts: float | None = None
    power_value = math.nan
    if kind == "power":
        if power is None:
            raise ValueError("the power objective needs its power callable")
        drawn, held, shortfall = power()
        watts = float(drawn)
        power_value = -watts if held else -(POWER_NOT_HELD_W + float(shortfall))
    if kind == "capacity":
        value = capacity
    elif kind == "sigma-min":
        value = sigma
    elif kind == "manoeuvre":
        value = math.nan if speed is None else speed  # set above for this kind
    elif kind == "power":
        value = power_value
    else:
        value = (
            objective.capacity_weight * capacity
            + (objective.sigma_min_weight * sigma if objective.sigma_min_weight > 0 else 0.0)
            - objective.offset_weight * offset
            - objective.n_minus_one_weight * n1_loss
            + (objective.manoeuvre_weight * speed if speed is not None else 0.0)
        )
    return Score(
        value=float(value),
        capacity_n=capacity,
        sigma_min_n=sigma,
        offset_penalty_n=offset,
        n_minus_one_loss_n=n1_loss,
        manoeuvre_m_s=speed,
        max_wrench=tuple((float(a), float(b)) for a, b in mw),
        power_w=watts,
    )
