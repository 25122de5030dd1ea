"""Tests for studio.physics.envelope: the attainable wrench zonotope and the 3-D force/torque hulls.

The oracle for capacities is a linear program: max t s.t. B f = t e_k, f_min <= f <= f_max.
"""

from __future__ import annotations

import ast
import math
import pathlib
import sys

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from studio.physics import allocation, envelope
from studio.physics.allocation import allocation_matrix, moment_scaling
from studio.physics.envelope import wrench_envelope
from studio.physics.zonotope3 import force_torque_hulls

from .layouts import (
    C45,
    FOUR_B,
    HEAVY_B,
    HEAVY_DIRECTIONS,
    HEAVY_POSITIONS_M,
    L_REF_M,
    SIX_B,
    layouts,
    random_layout,
)

F_MAX_N = 40.0
F_REV_N = 0.78 * F_MAX_N


def lp_capacity(B: np.ndarray, lo: np.ndarray, hi: np.ndarray, axis: int, sign: float) -> float:
    """Return the signed extreme t with t e_axis = B f, lo <= f <= hi, by linear programming."""
    n = B.shape[1]
    cost = np.zeros(n + 1)
    cost[-1] = -sign
    a_eq = np.hstack([B, -np.eye(6)[:, [axis]]])
    res = linprog(cost, A_eq=a_eq, b_eq=np.zeros(6), bounds=[*zip(lo, hi), (None, None)], method="highs")
    assert res.status == 0, res.message
    return float(res.x[-1])


def lp_attainable(G: np.ndarray, lo: np.ndarray, hi: np.ndarray, target: np.ndarray) -> bool:
    """Whether target = G f for some lo <= f <= hi (feasibility LP with a small slack)."""
    m, n = G.shape
    # Minimise the L1 residual; attainable iff it is (numerically) zero.
    cost = np.concatenate([np.zeros(n), np.ones(2 * m)])
    a_eq = np.hstack([G, np.eye(m), -np.eye(m)])
    res = linprog(cost, A_eq=a_eq, b_eq=target, bounds=[*zip(lo, hi)] + [(0, None)] * (2 * m), method="highs")
    assert res.status == 0, res.message
    return res.fun <= 1e-7 * (1.0 + np.abs(target).sum())


def support(G: np.ndarray, lo: np.ndarray, hi: np.ndarray, direction: np.ndarray) -> float:
    """h(u) = sum_i max(lo_i u.g_i, hi_i u.g_i), the exact support function of the zonotope."""
    p = direction @ G
    return float(np.maximum(lo * p, hi * p).sum())


# ----------------------------------------------------------------------------------------------------
# Known answers


def test_heavy_layout_capacities_by_hand():
    lo, hi = np.full(8, -F_REV_N), np.full(8, F_MAX_N)
    env = wrench_envelope(HEAVY_B, lo, hi, reference_length_m=L_REF_M)
    weak = min(F_MAX_N, F_REV_N)
    # Surge and heave: all four relevant thrusters at one bound, their side effects cancel.
    # Sway, yaw, roll, pitch need two thrusters forward and two reversed, so the weaker bound rules.
    expected = np.array(
        [
            [-4 * C45 * F_REV_N, 4 * C45 * F_MAX_N],
            [-4 * C45 * weak, 4 * C45 * weak],
            [-4 * F_REV_N, 4 * F_MAX_N],
            [-0.8 * weak, 0.8 * weak],
            [-0.4 * weak, 0.4 * weak],
            [-1.2 * C45 * weak, 1.2 * C45 * weak],
        ]
    )
    np.testing.assert_allclose(env.max_wrench, expected, rtol=1e-12)
    assert env.rank == 6
    assert env.axis_in_span.all()


def test_four_thruster_layout_capacities_by_hand():
    lo, hi = np.full(4, -F_REV_N), np.full(4, F_MAX_N)
    env = wrench_envelope(FOUR_B, lo, hi, reference_length_m=L_REF_M)
    weak = min(F_MAX_N, F_REV_N)
    expected = np.array(
        [
            [-2 * F_REV_N, 2 * F_MAX_N],
            [0.0, 0.0],
            [-2 * F_REV_N, 2 * F_MAX_N],
            [0.0, 0.0],
            [-0.4 * weak, 0.4 * weak],
            [-0.3 * weak, 0.3 * weak],
        ]
    )
    np.testing.assert_allclose(env.max_wrench, expected, rtol=1e-12, atol=1e-12)
    assert env.rank == 4
    np.testing.assert_array_equal(env.axis_in_span, [True, False, True, False, True, True])


def test_six_thruster_layout_has_no_pitch_capacity():
    lo, hi = np.full(6, -F_REV_N), np.full(6, F_MAX_N)
    env = wrench_envelope(SIX_B, lo, hi, reference_length_m=L_REF_M)
    assert env.rank == 5
    np.testing.assert_array_equal(env.max_wrench[4], [0.0, 0.0])
    np.testing.assert_allclose(env.max_wrench[2], [-2 * F_REV_N, 2 * F_MAX_N], rtol=1e-12)


def test_single_thruster_and_empty_layouts():
    # Through the origin along x: rank 1, only surge, with the asymmetric bounds.
    env = wrench_envelope(allocation_matrix([[0, 0, 0]], [[1, 0, 0]]), [-3.0], [5.0])
    assert env.rank == 1
    np.testing.assert_allclose(env.max_wrench[0], [-3.0, 5.0])
    np.testing.assert_array_equal(env.max_wrench[1:], 0.0)
    # Off-axis, its surge always comes with yaw: no pure axis is attainable.
    env = wrench_envelope(allocation_matrix([[0, 0.1, 0]], [[1, 0, 0]]), [-3.0], [5.0])
    assert env.rank == 1
    np.testing.assert_array_equal(env.max_wrench, 0.0)
    # All thrusters disabled, or none at all: rank 0 and no facets.
    env = wrench_envelope(HEAVY_B, np.zeros(8), np.zeros(8))
    assert env.rank == 0 and env.normals.shape == (0, 6)
    np.testing.assert_array_equal(env.max_wrench, 0.0)
    env = wrench_envelope(np.zeros((6, 0)), np.zeros(0), np.zeros(0))
    assert env.rank == 0
    np.testing.assert_array_equal(env.max_wrench, 0.0)


def test_unidirectional_thrusters_give_one_sided_capacity():
    # Four heave thrusters that can only push down: heave up is impossible, not merely weak.
    B = HEAVY_B[:, 4:]
    env = wrench_envelope(B, np.zeros(4), np.full(4, F_MAX_N), reference_length_m=L_REF_M)
    np.testing.assert_allclose(env.max_wrench[2], [0.0, 4 * F_MAX_N], rtol=1e-12)
    np.testing.assert_array_equal(env.max_wrench[3:5], 0.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"f_min": np.full(8, 1.0)}, r"f_min\[0\]"),
        ({"f_max": np.r_[np.ones(7), -1.0]}, r"f_max\[7\]"),
        ({"f_min": np.full(7, -1.0)}, "f_min"),
        ({"f_max": np.full(8, np.nan)}, "f_max"),
        ({"B": np.zeros((3, 8))}, "B"),
        ({"B": np.full((6, 8), np.nan)}, "B"),
        ({"reference_length_m": -1.0}, "reference_length_m"),
        ({"rel_tol": 2.0}, "rel_tol"),
    ],
)
def test_envelope_validates_inputs(kwargs, field):
    args = {"B": HEAVY_B, "f_min": np.full(8, -1.0), "f_max": np.full(8, 1.0)} | kwargs
    B, lo, hi = args.pop("B"), args.pop("f_min"), args.pop("f_max")
    with pytest.raises(ValueError, match=f"^{field}:"):
        wrench_envelope(B, lo, hi, **args)
    if "reference_length_m" not in kwargs and "rel_tol" not in kwargs:
        with pytest.raises(ValueError, match=f"^{field}:"):
            force_torque_hulls(B, lo, hi)


# ----------------------------------------------------------------------------------------------------
# Against the LP oracle


@pytest.mark.parametrize("seed", range(24))
def test_capacities_equal_linear_programming(seed):
    rng = np.random.default_rng(1000 + seed)
    n = 1 + seed % 12
    B, lo, hi = random_layout(rng, n, seed % 4)
    env = wrench_envelope(B, lo, hi, reference_length_m=L_REF_M)
    scale = np.abs(B).max() * np.maximum(-lo, hi).sum()
    for axis in range(6):
        for column, sign in ((0, -1.0), (1, 1.0)):
            expected = lp_capacity(B, lo, hi, axis, sign)
            assert env.max_wrench[axis, column] == pytest.approx(expected, rel=1e-6, abs=1e-9 * scale)


@settings(max_examples=25, deadline=None)
@given(layout=layouts(max_n=12), data=st.data())
def test_capacities_equal_linear_programming_hypothesis(layout, data):
    positions, directions = layout
    B = allocation_matrix(positions, directions)
    n = B.shape[1]
    # Disabled (0) or a real thruster; sub-newton-microgram bounds would only test HiGHS's 1e-7
    # feasibility tolerance.
    bound = st.one_of(st.just(0.0), st.floats(0.1, 10.0))
    hi = np.array(data.draw(st.lists(bound, min_size=n, max_size=n)))
    lo = -np.array(data.draw(st.lists(bound, min_size=n, max_size=n)))
    # The LP's answer jumps where an axis is within rounding of the column space (a thruster 1e-7 m
    # off the centre line makes pure heave "impossible"); the envelope, like analyze_allocation,
    # treats axes within AXIS_TOL as in the span. Compare only where the answer is unambiguous.
    active = hi - lo > 0
    assume(active.any())
    Bs = moment_scaling(L_REF_M)[:, None] * B[:, active]
    u, sv, _ = np.linalg.svd(Bs)
    assume(not np.any((sv / sv[0] > 1e-13) & (sv / sv[0] < 1e-5)))
    distance = np.linalg.norm(u[:, np.count_nonzero(sv > 1e-9 * sv[0]) :], axis=1)
    assume(not np.any((distance > 1e-12) & (distance < 1e-4)))
    env = wrench_envelope(B, lo, hi, reference_length_m=L_REF_M)
    scale = max(1.0, np.abs(B).max() * np.maximum(-lo, hi).sum())
    for axis in range(6):
        for column, sign in ((0, -1.0), (1, 1.0)):
            expected = lp_capacity(B, lo, hi, axis, sign)
            assert env.max_wrench[axis, column] == pytest.approx(expected, rel=1e-6, abs=1e-9 * scale)


# ----------------------------------------------------------------------------------------------------
# Facet structure


@pytest.mark.parametrize("seed", range(8))
def test_facets_are_exact_and_complete(seed):
    rng = np.random.default_rng(2000 + seed)
    n = 3 + seed
    B, lo, hi = random_layout(rng, n, seed % 4)
    env = wrench_envelope(B, lo, hi, reference_length_m=L_REF_M)
    k = env.normals.shape[0]
    np.testing.assert_allclose(np.linalg.norm(env.normals, axis=1), 1.0)
    np.testing.assert_allclose(env.normals[k // 2 :], -env.normals[: k // 2])
    np.testing.assert_allclose(env.offsets, env.support_terms.sum(axis=1))
    # Each normal is orthogonal to the r - 1 generators that define it.
    assert (env.generator_mask.sum(axis=1) == env.rank - 1).all()
    for normal, used in zip(env.normals, env.generator_mask):
        np.testing.assert_allclose(normal @ B[:, used], 0.0, atol=1e-9)
    # Offsets are the support function: attained by some f in the box and never exceeded.
    for normal, h in zip(env.normals[:10], env.offsets[:10]):
        assert h == pytest.approx(support(B, lo, hi, normal), abs=1e-12)
    f = rng.uniform(lo, hi, size=(200, n))
    assert (env.normals @ (B @ f.T) <= env.offsets[:, None] + 1e-9).all()
    # Completeness: a point just beyond the zonotope in any direction of its span violates a facet.
    basis = np.linalg.svd(B, full_matrices=False)[0][:, : env.rank]
    for _ in range(20):
        u = basis @ rng.normal(size=env.rank)
        u /= np.linalg.norm(u)
        extreme = B @ np.where(u @ B > 0, hi, lo)
        outside = extreme + 1e-6 * u
        assert (env.normals @ outside - env.offsets).max() > 0.0


# ----------------------------------------------------------------------------------------------------
# Properties


@settings(max_examples=60, deadline=None)
@given(layout=layouts(max_n=12), factor=st.floats(0.01, 100.0))
def test_scaling_the_bounds_scales_the_capacities(layout, factor):
    B = allocation_matrix(*layout)
    n = B.shape[1]
    hi = np.linspace(1.0, 3.0, n)
    lo = -0.78 * hi
    base = wrench_envelope(B, lo, hi, reference_length_m=L_REF_M)
    scaled = wrench_envelope(B, factor * lo, factor * hi, reference_length_m=L_REF_M)
    scale = np.abs(B).max() * hi.sum()
    np.testing.assert_allclose(
        scaled.max_wrench, factor * base.max_wrench, rtol=1e-9, atol=1e-9 * factor * scale
    )


@settings(max_examples=60, deadline=None)
@given(layout=layouts(max_n=12))
def test_capacities_do_not_depend_on_reference_length(layout):
    B = allocation_matrix(*layout)
    n = B.shape[1]
    hi = np.linspace(1.0, 3.0, n)
    lo = -np.linspace(0.5, 2.5, n)
    a = wrench_envelope(B, lo, hi, reference_length_m=0.1)
    b = wrench_envelope(B, lo, hi, reference_length_m=1.0)
    if a.rank == b.rank:
        scale = np.abs(B).max() * hi.sum()
        np.testing.assert_allclose(a.max_wrench, b.max_wrench, rtol=1e-7, atol=1e-9 * scale)


# Mirroring y -> -y maps positions (x, y, z) -> (x, -y, z) and directions likewise. Forces transform
# as diag(1, -1, 1) and moments, being r x d with one reflected factor pair, as -diag(1, -1, 1)
# = diag(-1, 1, -1). So the mirrored layout's wrench is diag(1, -1, 1, -1, 1, -1) tau: surge, heave
# and pitch capacities are unchanged, while sway, roll and yaw swap their negative and positive ends.
MIRROR = np.array([1.0, -1.0, 1.0])
WRENCH_MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


@settings(max_examples=60, deadline=None)
@given(layout=layouts(max_n=10), data=st.data())
def test_mirror_image_layout_swaps_sway_roll_yaw(layout, data):
    positions, directions = layout
    n = positions.shape[0]
    hi = np.array(data.draw(st.lists(st.floats(0.5, 5.0), min_size=n, max_size=n)))
    lo = -np.array(data.draw(st.lists(st.floats(0.0, 5.0), min_size=n, max_size=n)))
    env = wrench_envelope(allocation_matrix(positions, directions), lo, hi, reference_length_m=L_REF_M)
    mirrored = wrench_envelope(
        allocation_matrix(positions * MIRROR, directions * MIRROR), lo, hi, reference_length_m=L_REF_M
    )
    expected = env.max_wrench.copy()
    flip = WRENCH_MIRROR < 0
    expected[flip] = -env.max_wrench[flip][:, ::-1]
    scale = hi.sum() + 1.0
    np.testing.assert_allclose(mirrored.max_wrench, expected, rtol=1e-9, atol=1e-9 * scale)


@settings(max_examples=60, deadline=None)
@given(layout=layouts(max_n=6), data=st.data())
def test_port_starboard_symmetric_layout_has_symmetric_sway(layout, data):
    # A layout that equals its own mirror image (each thruster has a mirrored twin with the same
    # bounds): sway, roll and yaw capacities are then equal in both directions, even though each
    # thruster's own bounds are asymmetric.
    positions, directions = layout
    n = positions.shape[0]
    hi = np.array(data.draw(st.lists(st.floats(0.5, 5.0), min_size=n, max_size=n)))
    lo = -0.78 * hi
    B = allocation_matrix(
        np.vstack([positions, positions * MIRROR]), np.vstack([directions, directions * MIRROR])
    )
    env = wrench_envelope(B, np.r_[lo, lo], np.r_[hi, hi], reference_length_m=L_REF_M)
    caps = env.max_wrench
    np.testing.assert_allclose(caps[[1, 3, 5], 0], -caps[[1, 3, 5], 1], rtol=1e-9, atol=1e-9 * hi.sum())


# ----------------------------------------------------------------------------------------------------
# 3-D force and torque hulls


def check_solid_hull(poly, G, lo, hi, rng):
    vertices, faces = poly.vertices, poly.faces
    assert poly.dimension == 3
    assert faces.shape[1] == 3 and faces.min() >= 0 and faces.max() < vertices.shape[0]
    # Every vertex is attainable.
    for vertex in vertices:
        assert lp_attainable(G, lo, hi, vertex)
    # Outward winding: the right-hand normal points away from the centroid, and every vertex lies on
    # the inner side of every face plane (convexity).
    centroid = vertices.mean(axis=0)
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    normals = np.cross(b - a, c - a)
    areas = np.linalg.norm(normals, axis=1)
    assert (areas > 0).all()
    normals /= areas[:, None]
    assert (np.einsum("fc,fc->f", normals, a - centroid) > 0).all()
    size = np.abs(vertices).max()
    assert ((vertices @ normals.T) - np.einsum("fc,fc->f", normals, a) <= 1e-9 * size).all()
    # The hull's support equals the zonotope's exact support function along the axes (the box sum)
    # and along random directions, so no vertex is missing.
    directions = np.vstack([np.eye(3), -np.eye(3), rng.normal(size=(30, 3))])
    for u in directions:
        assert (vertices @ u).max() == pytest.approx(support(G, lo, hi, u), rel=1e-9, abs=1e-9 * size)
    # Closed surface: every edge is shared by exactly two faces, in opposite directions.
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    forward = {tuple(e) for e in edges}
    assert len(forward) == len(edges)
    assert all((e[1], e[0]) in forward for e in forward)


def test_heavy_layout_force_and_torque_hulls():
    rng = np.random.default_rng(5)
    lo, hi = np.full(8, -F_REV_N), np.full(8, F_MAX_N)
    B = allocation_matrix(HEAVY_POSITIONS_M, HEAVY_DIRECTIONS)
    forces, torques = force_torque_hulls(B, lo, hi)
    check_solid_hull(forces, B[:3], lo, hi, rng)
    check_solid_hull(torques, B[3:], lo, hi, rng)
    # Box sum by hand: four horizontals give 4 c F forward, four verticals 4 F down.
    assert forces.vertices[:, 0].max() == pytest.approx(4 * C45 * F_MAX_N)
    assert forces.vertices[:, 2].min() == pytest.approx(-4 * F_REV_N)


@pytest.mark.parametrize("seed", range(6))
def test_random_force_and_torque_hulls(seed):
    rng = np.random.default_rng(3000 + seed)
    n = 3 + 2 * seed
    B, lo, hi = random_layout(rng, n, 3 if seed % 2 else 0)
    forces, torques = force_torque_hulls(B, lo, hi)
    check_solid_hull(forces, B[:3], lo, hi, rng)
    check_solid_hull(torques, B[3:], lo, hi, rng)


def test_flat_hulls_do_not_raise():
    lo, hi = np.full(4, -F_REV_N), np.full(4, F_MAX_N)
    # Four-thruster layout: forces only along x and z, torques only about y and z.
    forces, torques = force_torque_hulls(FOUR_B, lo, hi)
    assert forces.dimension == torques.dimension == 2
    np.testing.assert_allclose(forces.vertices[:, 1], 0.0)
    np.testing.assert_allclose(torques.vertices[:, 0], 0.0, atol=1e-15)
    assert forces.faces.shape == (forces.vertices.shape[0] - 2, 3)
    np.testing.assert_allclose(np.sort(forces.vertices[:, 0])[[0, -1]], [-2 * F_REV_N, 2 * F_MAX_N])
    for vertex in forces.vertices:
        assert lp_attainable(FOUR_B[:3], lo, hi, vertex)
    # Planar horizontal layout: its torque hull is a segment along yaw.
    B = allocation_matrix([[0.2, 0.1, 0], [-0.2, -0.1, 0]], [[1, 0, 0], [0, 1, 0]])
    _, torques = force_torque_hulls(B, [-1.0, -1.0], [2.0, 2.0])
    assert torques.dimension == 2 or torques.dimension == 1
    # One thruster: segment; disabled thrusters: a point.
    forces, torques = force_torque_hulls(allocation_matrix([[0, 0.1, 0]], [[1, 0, 0]]), [-3.0], [5.0])
    assert forces.dimension == 1 and forces.faces.shape == (0, 3)
    np.testing.assert_allclose(np.sort(forces.vertices[:, 0]), [-3.0, 5.0])
    np.testing.assert_allclose(np.sort(torques.vertices[:, 2]), [-0.5, 0.3])
    forces, torques = force_torque_hulls(HEAVY_B, np.zeros(8), np.zeros(8))
    assert forces.dimension == 0
    np.testing.assert_array_equal(forces.vertices, [[0.0, 0.0, 0.0]])
    forces, _ = force_torque_hulls(np.zeros((6, 0)), np.zeros(0), np.zeros(0))
    assert forces.dimension == 0


def test_results_are_read_only():
    env = wrench_envelope(HEAVY_B, np.full(8, -1.0), np.full(8, 1.0))
    with pytest.raises(ValueError, match="read-only"):
        env.max_wrench[0, 0] = 1.0
    forces, _ = force_torque_hulls(HEAVY_B, np.full(8, -1.0), np.full(8, 1.0))
    with pytest.raises(ValueError, match="read-only"):
        forces.vertices[0, 0] = 1.0
    assert math.isfinite(float(env.offsets.sum()))


@settings(max_examples=60, deadline=None)
@given(layout=layouts(max_n=10), data=st.data())
def test_hulls_never_raise_and_match_the_support_function(layout, data):
    # Planar, single-thruster and parallel layouts give flat hulls; whatever the dimension, the
    # drawn polytope must be the whole zonotope: its support equals h(u) in every direction.
    B = allocation_matrix(*layout)
    n = B.shape[1]
    hi = np.array(data.draw(st.lists(st.sampled_from([0.0, 1.0, 2.5]), min_size=n, max_size=n)))
    lo = -0.78 * hi
    rng = np.random.default_rng(n)
    for poly, G in zip(force_torque_hulls(B, lo, hi), (B[:3], B[3:])):
        assert poly.vertices.ndim == 2 and poly.vertices.shape[1] == 3
        assert 0 <= poly.dimension <= 3
        if poly.dimension < 2:
            assert poly.faces.shape == (0, 3)
        size = max(1.0, np.abs(poly.vertices).max())
        for u in np.vstack([np.eye(3), -np.eye(3), rng.normal(size=(10, 3))]):
            assert (poly.vertices @ u).max() == pytest.approx(
                support(G, lo, hi, u), rel=1e-9, abs=1e-9 * size
            )


def test_core_imports_only_numpy_and_scipy():
    # The physics core must not pull in the UI, mesh or YAML stacks (house style, rule 1).
    allowed = {"numpy", "scipy", "studio", "__future__"} | set(sys.stdlib_module_names)
    for module in (allocation, envelope):
        assert module.__file__ is not None
        tree = ast.parse(pathlib.Path(module.__file__).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            for name in names:
                assert name.split(".")[0] in allowed, f"{module.__name__} imports {name}"
                if name.startswith("studio."):
                    assert name in ("studio.errors", "studio.findings") or name.startswith(
                        "studio.physics."
                    ), name


def _array_axis_capacities(normals_t, offsets, axis_in_span, zero_below):
    """The pure-axis capacities as whole-array numpy (the code the compiled kernel replaced): the reference
    the kernel must match bit for bit."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ratio = offsets / np.abs(normals_t)
    tol = envelope.NORMAL_COMPONENT_TOL
    caps = np.zeros((6, 2))
    caps[:, 0] = -np.where(normals_t < -tol, ratio, np.inf).min(axis=1)
    caps[:, 1] = np.where(normals_t > tol, ratio, np.inf).min(axis=1)
    return envelope.finish_capacities(caps, axis_in_span, zero_below)


@pytest.mark.parametrize("seed", range(6))
def test_compiled_axis_capacities_are_the_array_formula(seed):
    """The kernel's capacities are min h/|n_k| over the facets with n_k of each sign, bit for bit, with
    facets through the origin (h = 0), normals with exactly zero components, axes off the span and no
    facet at all on one side; no capacity comes out as -0.0."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 13))
    B = rng.normal(size=(6, n))
    if seed % 2:
        B[4] = 0.0  # no pitch: an axis off the span, normals with zero components
    lo, hi = -rng.uniform(0.0, 30.0, n), rng.uniform(0.0, 40.0, n)
    lo[0] = 0.0  # a one-directional thruster: facets through the origin
    env = wrench_envelope(B, lo, hi, reference_length_m=0.3)
    normals_t = np.ascontiguousarray(env.normals.T)
    zero_below = envelope.capacity_zero_scale(B, lo, hi)
    for normals, span in ((normals_t, env.axis_in_span), (np.abs(normals_t), np.ones(6, dtype=bool))):
        got = envelope.axis_capacities(normals, env.offsets, span, zero_below)
        expected = _array_axis_capacities(normals, env.offsets, span, zero_below)
        assert got.tobytes() == expected.tobytes()
        assert not np.signbit(got[got == 0.0]).any()
    np.testing.assert_array_equal(
        env.max_wrench, _array_axis_capacities(normals_t, env.offsets, env.axis_in_span, zero_below)
    )
