"""The power report's arithmetic per candidate thrust, compiled: its price on the curves and its hold test.

The report's least-power search (``studio.vehicle.performance.PowerLayout._least_power``) prices and tests
some twenty candidate thrusts per case, and its top-speed searches test a dozen speeds per axis; in numpy
each is a dozen small array operations (about 20 µs), in a loop here about 1 µs. Both give numpy's answer:

- ``price_thrusts`` makes each thruster's power from the same operations as ``PowerLayout.price`` (the
  bilinear model's bollard equivalent, ``studio.physics.propeller``, and numpy's ``interp`` on the
  thruster's curve, its branches and formula), element by element, so the same bits (IEEE arithmetic and
  sqrt are exactly rounded; numba contracts nothing into fused multiply-adds without ``fastmath``), and
  returns their sum in numpy's order (its pairwise sum: a plain loop below eight terms, eight
  accumulators from eight on).
- ``hold_verdict`` answers ``performance._holds`` (whether B f makes τ within ``HOLD_REL_TOL`` of the
  weighted wrench scale) where a rounding bound settles it: numpy's B f is BLAS's dot product, whose order
  and fused multiply-adds a loop cannot match, so the loop's residual is trusted only farther than
  ``_ROUNDING`` of the row's terms from the tolerance; closer, it says so (−1) and the caller asks numpy.
"""

from __future__ import annotations

import math

from numba import njit, types

from studio.physics.box_qp import BORROWING, F1, F1_IN, F2_IN, F3_IN

__all__ = ["HOLD_REL_TOL", "I2_IN", "hold_verdict", "price_thrusts"]

#: A wrench counts as held when the weighted residual is below this share of the weighted wrench scale
#: (``studio.vehicle.performance.HOLD_REL_TOL`` is this number).
HOLD_REL_TOL = 1e-6
#: Relative rounding allowed between a loop's dot product (and scale) and numpy's, of the terms' sizes:
#: BLAS's error is at most about N·2⁻⁵³ of them (N ≤ 64 here: 7e-15), so this is ten times that.
_ROUNDING = 1e-13
I2_IN = types.Array(types.int64, 2, "C", readonly=True)


@njit(
    types.float64(F1_IN, F2_IN, F2_IN, F2_IN, F2_IN, F3_IN, F3_IN, I2_IN, F1),
    cache=True,
    **BORROWING,
)
def price_thrusts(f, jet, loading, loading_sq, full_thrust, curve_n, curve_w, curve_m, out):
    """Write each thruster's power (W) at thrusts f (N) into ``out`` and return their sum, numpy's bits.

    Per thruster j and direction b (0 forward: f ≥ 0; 1 reverse): ``jet`` the jet share floored at 1e-12,
    ``loading`` a = V_a⁺/(n_max·D·J₀) and ``loading_sq`` a·a, ``full_thrust`` the bollard full thrust, and
    the curve's bollard thrusts and powers ``curve_n``, ``curve_w`` (its first ``curve_m`` points). A thruster
    at zero thrust is off and draws nothing. (One kernel, numpy's ``interp`` and ``sum`` written into it:
    each kernel of its own is a compile of its own on a cold cache.)
    """
    n = f.shape[0]
    for j in range(n):
        fj = f[j]
        if fj == 0.0:
            out[j] = 0.0
            continue
        b = 0 if fj >= 0.0 else 1
        prop = abs(fj) / jet[j, b]
        t_max = full_thrust[j, b]
        n_hat = 0.5 * (loading[j, b] + math.sqrt(loading_sq[j, b] + 4.0 * abs(prop) / t_max))
        x = t_max * n_hat * n_hat
        # numpy's interp(x, curve_n[j, b, :m], curve_w[j, b, :m]): its branches and its formula.
        m = curve_m[j, b]
        xs, ys = curve_n[j, b], curve_w[j, b]
        if m == 1:
            res = ys[0]
        elif x != x:
            res = x
        elif x < xs[0]:
            res = ys[0]
        elif x > xs[m - 1]:
            res = ys[m - 1]
        else:
            lo, hi = 0, m
            while hi - lo > 1:  # the last point at or below x
                mid = (lo + hi) // 2
                if xs[mid] <= x:
                    lo = mid
                else:
                    hi = mid
            if lo == m - 1 or xs[lo] == x:
                res = ys[lo]
            else:
                slope = (ys[lo + 1] - ys[lo]) / (xs[lo + 1] - xs[lo])
                res = slope * (x - xs[lo]) + ys[lo]
                if res != res:
                    res = slope * (x - xs[lo + 1]) + ys[lo + 1]
                    if res != res and ys[lo] == ys[lo + 1]:
                        res = ys[lo]
        out[j] = res
    # numpy's sum (``pairwise_sum``): a plain loop below eight terms; else eight accumulators, then the rest.
    if n == 0:
        return 0.0
    if n < 8:
        total = out[0]
        for i in range(1, n):
            total += out[i]
        return total
    r0, r1, r2, r3, r4, r5, r6, r7 = out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7]
    i = 8
    top = n - n % 8
    while i < top:
        r0 += out[i]
        r1 += out[i + 1]
        r2 += out[i + 2]
        r3 += out[i + 3]
        r4 += out[i + 4]
        r5 += out[i + 5]
        r6 += out[i + 6]
        r7 += out[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += out[i]
        i += 1
    return total


@njit(types.int64(F2_IN, F1_IN, F1_IN, F1_IN), cache=True, **BORROWING)
def hold_verdict(B, f, tau, sw):
    """Whether B f makes τ within HOLD_REL_TOL of the weighted wrench scale (``performance._holds``): 1 yes,
    0 no, −1 too close to the tolerance for a loop's rounding to tell (ask numpy).

    The scale is max(max_k |τ_k|·√W_k, max_k Σ_j |B_kj f_j|·√W_k); the tolerance HOLD_REL_TOL of it (at
    least 1e-12). A row's residual |τ_k − (Bf)_k|·√W_k differs from numpy's by at most ``_ROUNDING`` of
    (|τ_k| + Σ_j |B_kj f_j|)·√W_k, and the tolerance from numpy's by ``_ROUNDING`` of itself.
    """
    n = f.shape[0]
    scale = 0.0
    for k in range(6):
        v = abs(tau[k]) * sw[k]
        if k == 0 or v > scale:
            scale = v
        if v != v:
            return -1
    for k in range(6):
        s = 0.0
        for j in range(n):
            s += abs(B[k, j] * f[j])
        v = s * sw[k]
        if v > scale:
            scale = v
        if v != v:
            return -1
    tol = HOLD_REL_TOL * max(scale, 1e-12)
    slack = _ROUNDING * tol
    sure = True
    for k in range(6):
        s = 0.0
        size = abs(tau[k])
        for j in range(n):
            p = B[k, j] * f[j]
            s += p
            size += abs(p)
        r = abs(tau[k] - s) * sw[k]
        margin = _ROUNDING * size * sw[k] + slack
        if r != r or margin != margin:
            return -1
        if r - margin > tol:
            return 0
        if r + margin > tol:
            sure = False
    return 1 if sure else -1
