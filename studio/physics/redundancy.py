"""Capacity with each thruster removed in turn (the N−1 check), read off the full layout's zonotope facets.

Conventions as ``studio.physics.envelope``: wrench [X Y Z K M N] in the body frame, N and N·m.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from studio.physics.capacity_kernels import capacities_without_each_kernel
from studio.physics.envelope import NORMAL_COMPONENT_TOL, WrenchEnvelope

__all__ = ["capacities_without_each"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def capacities_without_each(
    envelope: WrenchEnvelope, drops: BoolArray, axis_in_span: BoolArray, zero_below: float
) -> FloatArray:
    """Return the signed per-axis capacities with each thruster removed in turn, reusing the facets.

    If removing thruster i keeps the rank, the reduced zonotope's facets are the rows with
    ``generator_mask[:, i]`` False, with support ``offsets - support_terms[:, i]``. If the rank drops
    (b_i outside the span V' of the others), they are the rows with ``generator_mask[:, i]`` True
    projected onto V'; those normals are orthogonal to b_i, so the support is unchanged, and for an
    axis e_k in V' the projection does not change n.e_k, so the same ratio h / n_k applies.

    Facets that cannot be the binding one for any i are skipped first: the reduced capacity never
    exceeds the full one, and min_i of the reduced support bounds every reduced ratio from below. The
    loops are compiled (``studio.physics.capacity_kernels``).

    Parameters
    ----------
    envelope : WrenchEnvelope
        The full layout's envelope.
    drops : (N,) bool
        Whether removing thruster i lowers the zonotope's rank.
    axis_in_span : (N, 6) bool
        Whether e_k lies in the span of the thrusters other than i.
    zero_below : float
        Capacities below this are reported as exactly 0 (``capacity_zero_scale``).

    Returns
    -------
    (N, 6, 2) float
        Row i is ``max_wrench`` of the layout without thruster i.
    """
    # The fields are transposed views of contiguous "facets last" arrays (``envelope_unchecked``).
    return capacities_without_each_kernel(
        np.ascontiguousarray(envelope.normals.T),
        np.ascontiguousarray(envelope.offsets),
        np.ascontiguousarray(envelope.support_terms.T),
        np.ascontiguousarray(envelope.generator_mask.T),
        np.ascontiguousarray(drops, dtype=np.bool_),
        np.ascontiguousarray(envelope.max_wrench),
        np.ascontiguousarray(envelope.axis_in_span),
        np.ascontiguousarray(axis_in_span, dtype=np.bool_),
        float(zero_below),
        NORMAL_COMPONENT_TOL,
    )
