"""Compiled loops for the pure-axis capacities of a wrench zonotope, with all thrusters and without each.

``studio.physics.envelope`` reads the largest t with t·e_k attainable off the facets {n·τ ≤ h(n)} as
min over facets with n_k > 0 of h(n)/n_k (Ziegler 1995, *Lectures on Polytopes*, §7.3), and
``studio.physics.redundancy`` does the same for every layout with one thruster removed, from the reduced
support values h(n) − (thruster i's term). In numpy each of those is a dozen array passes over (6, K) or
(N, K) temporaries (K facets: 112 at 8 thrusters, 1 584 at 12), a few microseconds of call overhead each,
and most of the N−1 check's time during a drag. These kernels do the same arithmetic element by element —
the same divisions, products and minima, in IEEE double — so they return the very bits the array code
returned (``tests/test_incremental_analysis.py`` and ``tests/test_envelope.py`` hold them to it). They are
compiled with numpy's error model: 1/0 is inf, as in the array code, not a ZeroDivisionError.

Conventions as ``studio.physics.envelope``: normals are unit columns of a (6, K) array in unscaled wrench
coordinates [X Y Z K M N]; capacities (…, 6, 2) hold the most negative (column 0) and the most positive
(column 1) pure wrench per axis, N and N·m.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["axis_capacities_kernel", "capacities_without_each_kernel", "capacity_ratios_kernel"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@njit(cache=True, error_model="numpy")
def _finish(caps: FloatArray, axis_in_span: BoolArray, zero_below: float) -> None:
    """Clean (M, 6, 2) capacities in place as ``envelope.finish_capacities`` does: 0 off the span (row m's
    ``axis_in_span[m]``) or when unbounded, the side's sign enforced, rounding noise around zero reported
    as exactly 0."""
    for m in range(caps.shape[0]):
        for a in range(6):
            for s in range(2):
                value = caps[m, a, s]
                if not (math.isfinite(value) and axis_in_span[m, a]):
                    value = 0.0
                value = min(value, 0.0) if s == 0 else max(value, 0.0)
                caps[m, a, s] = 0.0 if abs(value) <= zero_below else value


@njit(cache=True, error_model="numpy")
def axis_capacities_kernel(
    normals_t: FloatArray,
    offsets: FloatArray,
    axis_in_span: BoolArray,
    zero_below: float,
    component_tol: float,
) -> FloatArray:
    """Return the (6, 2) pure-axis capacities of {τ : normals_tᵀ τ ≤ offsets}: per axis k, −min of
    h/|n_k| over facets with n_k < −tol and min of h/|n_k| over facets with n_k > tol, then cleaned."""
    n_facets = normals_t.shape[1]
    caps = np.zeros((1, 6, 2))
    if n_facets == 0:
        return caps[0]
    for a in range(6):
        lowest_neg = math.inf
        lowest_pos = math.inf
        for k in range(n_facets):
            n = normals_t[a, k]
            if n < -component_tol:
                ratio = offsets[k] / abs(n)
                lowest_neg = min(lowest_neg, ratio)
            elif n > component_tol:
                ratio = offsets[k] / abs(n)
                lowest_pos = min(lowest_pos, ratio)
        caps[0, a, 0] = -lowest_neg
        caps[0, a, 1] = lowest_pos
    _finish(caps, axis_in_span.reshape(1, 6), zero_below)
    return caps[0]


@njit(cache=True, error_model="numpy")
def capacities_without_each_kernel(
    normals_t: FloatArray,
    offsets: FloatArray,
    terms_t: FloatArray,
    mask_t: BoolArray,
    drops: BoolArray,
    full: FloatArray,
    axis_in_span_full: BoolArray,
    axis_in_span: BoolArray,
    zero_below: float,
    component_tol: float,
) -> FloatArray:
    """Return the (N, 6, 2) capacities without each thruster (``redundancy.capacities_without_each``).

    Without thruster i facet k counts when ``mask_t[i, k] != drops[i]``, with support
    ``offsets[k] − terms_t[i, k]``. Facets that cannot bind for any i are skipped first, as the array code
    skips them: the reduced capacity never exceeds the full one (``full``, (6, 2)), and the least reduced
    support over all i bounds every reduced ratio from below.
    """
    n_thrusters, n_facets = terms_t.shape
    out = np.zeros((n_thrusters, 6, 2))
    if n_facets == 0:
        return out
    reduced = np.empty((n_thrusters, n_facets))
    lower = np.full(n_facets, math.inf)
    for i in range(n_thrusters):
        for k in range(n_facets):
            value = math.inf if mask_t[i, k] != drops[i] else offsets[k] - terms_t[i, k]
            reduced[i, k] = value
            lower[k] = min(lower[k], value)
    best = np.full((n_thrusters, 6, 2), math.inf)
    for a in range(6):
        if not axis_in_span_full[a]:
            continue
        bound_neg = (1e-9 * abs(full[a, 0]) + zero_below) - full[a, 0]
        bound_pos = (1e-9 * abs(full[a, 1]) + zero_below) + full[a, 1]
        for k in range(n_facets):
            n = normals_t[a, k]
            inv = 1.0 / abs(n)
            if n < -component_tol:
                side = 0
                if not lower[k] * inv <= bound_neg:
                    continue
            elif n > component_tol:
                side = 1
                if not lower[k] * inv <= bound_pos:
                    continue
            else:
                continue
            for i in range(n_thrusters):
                best[i, a, side] = min(best[i, a, side], reduced[i, k] * inv)
    for i in range(n_thrusters):
        for a in range(6):
            out[i, a, 0] = -best[i, a, 0]
            out[i, a, 1] = best[i, a, 1]
    _finish(out, axis_in_span, zero_below)
    return out


@njit(cache=True, error_model="numpy")
def capacity_ratios_kernel(reduced: FloatArray, full: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return (ratios (N, 6, 2), worst (N,)): |reduced| / |full| where the full layout has capacity (nan
    elsewhere), and per thruster the least finite ratio (nan when none is finite)."""
    n_thrusters = reduced.shape[0]
    ratios = np.full((n_thrusters, 6, 2), np.nan)
    worst = np.full(n_thrusters, np.nan)
    for i in range(n_thrusters):
        least = math.inf
        any_finite = False
        for a in range(6):
            for s in range(2):
                whole = abs(full[a, s])
                if whole > 0.0:
                    ratio = abs(reduced[i, a, s]) / whole
                    ratios[i, a, s] = ratio
                    if math.isfinite(ratio):
                        any_finite = True
                        least = min(least, ratio)
        if any_finite:
            worst[i] = least
    return ratios, worst
