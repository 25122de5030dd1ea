"""The analysis's shortcuts give the very bits of what they stand for, not merely close numbers.

A drag's analysis works out the thrust block (allocation report, envelope, N−1 check, alignment) in one pass
that checks its inputs once and shares the moment-scaled B's SVD, rank, span and the capacities' zero scale,
and lets a bound on B's condition number stand in for ``eigvalsh``; several small computations take fewer
numpy calls (the mass matrix with one S(r_g), B's moment rows as one product of slices, the vector norms
without np.linalg.norm's dispatch, the first wedge level without its gather, findings kept by their values).
Each keeps the arithmetic it replaces, so every number a designer sees is the same bits. Here each is held,
bit for bit (signed zeros and NaNs included), to what it replaced: the public functions called one by one
with their own checks and SVDs and the alignment asking ``eigvalsh``, as the analysis called them, and the
replaced formulas written out as they were.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from studio.findings import Finding
from studio.io.presets import load_preset, preset_names
from studio.physics import alignment as alignment_module
from studio.physics import envelope as envelope_module
from studio.physics.alignment import thrust_drag_alignment
from studio.physics.allocation import allocation_matrix, analyze_allocation, n_minus_one
from studio.physics.envelope import moment_weights, wrench_envelope
from studio.physics.rigid_body import inertia_about_origin, rigid_body_mass_matrix, skew
from studio.vehicle import analysis as analysis_module
from studio.vehicle import components
from studio.vehicle.analysis import Analysis, analyze, clear_caches
from studio.vehicle.design import Design, LiftDragTable

DRAGS_PER_PRESET = 4


def _bits(x: object) -> object:
    """A value's exact bits, recursively: arrays by dtype, shape and bytes; floats by their IEEE bytes."""
    if isinstance(x, np.ndarray):
        return (x.dtype.str, x.shape, np.ascontiguousarray(x).tobytes())
    if isinstance(x, (float, np.floating)):
        return ("f", np.float64(x).tobytes())
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return (type(x).__name__, tuple(_bits(getattr(x, f.name)) for f in dataclasses.fields(x)))
    if isinstance(x, (tuple, list)):
        return tuple(_bits(v) for v in x)
    if isinstance(x, dict):
        return tuple((k, _bits(v)) for k, v in x.items())
    return x


def _layouts(name: str) -> list[Design]:
    """The preset and DRAGS_PER_PRESET seeded random moves of one thruster each (position and direction)."""
    rng = np.random.default_rng(sum(map(ord, name)) + 32)
    design = load_preset(name)
    out = [design]
    for _ in range(DRAGS_PER_PRESET):
        k = int(rng.integers(len(design.thrusters)))
        t = design.thrusters[k]
        direction = np.asarray(t.direction) + rng.normal(0.0, 0.3, 3)
        moved = dataclasses.replace(
            t,
            position_m=tuple(float(x) for x in np.asarray(t.position_m) + rng.normal(0.0, 0.02, 3)),
            direction=tuple(float(x) for x in direction / np.linalg.norm(direction)),
        )
        design = dataclasses.replace(
            design, thrusters=(*design.thrusters[:k], moved, *design.thrusters[k + 1 :])
        )
        out.append(design)
    return out


def _separately(a: Analysis) -> tuple:
    """The thrust block as the analysis computed it before: each public function on its own."""
    b, lo, hi, length = a.allocation_matrix, a.thrust_min_n, a.thrust_max_n, a.reference_length_m
    clear_caches()  # the SVD too is computed afresh
    alloc = analyze_allocation(b, reference_length_m=length)
    env = wrench_envelope(b, lo, hi, reference_length_m=length)
    losses = n_minus_one(b, lo, hi, reference_length_m=length, envelope=env)
    alignment = thrust_drag_alignment(b, np.asarray(a.hull.drag_centres_m, dtype=float))
    return alloc, env, losses, alignment


@pytest.mark.parametrize("name", preset_names())
def test_the_one_pass_thrust_block_is_the_separate_calls_bit_for_bit(name: str) -> None:
    """Allocation report, envelope, N−1 rows and alignment of every preset and seeded moves of it are the
    bits of analyze_allocation, wrench_envelope, n_minus_one and thrust_drag_alignment called one by one."""
    for design in _layouts(name):
        clear_caches()
        a = analyze(design)
        alloc, env, losses, alignment = _separately(a)
        assert _bits(a.allocation) == _bits(alloc)
        assert _bits(a.envelope) == _bits(env)
        assert _bits(a.alignment) == _bits(alignment)
        assert len(a.n_minus_one) == len(losses)
        for named, loss in zip(a.n_minus_one, losses):
            assert named.name == design.thrusters[loss.thruster_index].name
            fields = ("rank", "lost_dofs", "sigma_min", "capacity_ratio", "worst_capacity_ratio")
            assert _bits([getattr(named, f) for f in fields]) == _bits([getattr(loss, f) for f in fields])


def test_a_rank_deficient_layout_and_a_disabled_thruster_too() -> None:
    """A layout of rank < 6 through the analysis, and the envelope given the shared SVD for a B with a
    thruster of no thrust either way (it then computes its own, of the active columns, as before)."""
    base = load_preset()
    clear_caches()
    a = analyze(dataclasses.replace(base, thrusters=base.thrusters[:3]))
    assert a.allocation.rank < 6
    alloc, env, losses, alignment = _separately(a)
    assert _bits((a.allocation, a.envelope, a.alignment)) == _bits((alloc, env, alignment))
    assert _bits([n.capacity_ratio for n in a.n_minus_one]) == _bits([x.capacity_ratio for x in losses])
    full = analyze(base)
    b, length = full.allocation_matrix, full.reference_length_m
    lo, hi = full.thrust_min_n.copy(), full.thrust_max_n.copy()
    lo[0] = hi[0] = 0.0
    shared = envelope_module.envelope_unchecked(
        b, lo, hi, 1e-9, length, scaled=envelope_module.scaled_b(b, length, 1e-9)
    )
    clear_caches()
    assert _bits(shared) == _bits(wrench_envelope(b, lo, hi, reference_length_m=length))
    assert _bits(n_minus_one(b, lo, hi, reference_length_m=length)) == _bits(
        n_minus_one(b, lo, hi, reference_length_m=length, envelope=shared)
    )


def test_the_condition_bound_holds_and_takes_the_eigenvalues_choice() -> None:
    """cond(B) <= cond(S B)·max(L, 1/L) on every preset (what lets the analysis skip eigvalsh), and a right
    inverse given a bound is the bits of the one that asked eigvalsh."""
    for name in preset_names():
        a = analyze(load_preset(name))
        b, length = a.allocation_matrix, a.reference_length_m
        scaled = np.linalg.cond(moment_weights(length)[:, None] * b)
        if np.isfinite(scaled):
            assert np.linalg.cond(b) <= scaled * max(length, 1.0 / length) * (1.0 + 1e-12)
    rng = np.random.default_rng(7)
    for n in (6, 8, 12):
        b = rng.normal(size=(6, n))
        bound = float(np.linalg.cond(b))
        assert bound < alignment_module.WELL_CONDITIONED
        fast = alignment_module._right_inverse(b, 1e-9, condition_bound=bound)
        asked = alignment_module._right_inverse(b, 1e-9)
        assert fast.tobytes() == asked.tobytes()


def test_the_closed_form_3x3_test_never_overrules_eigvalsh() -> None:
    """Where 4·det/tr³ says a force-row Gram matrix is well conditioned, eigvalsh says so too; and near the
    1e-12 threshold it leaves the choice to eigvalsh (ill-conditioned rows, ratios 1e-3 … 1e-14)."""
    rng = np.random.default_rng(11)
    checked = 0
    for spread in (1.0, 1e-2, 1e-4, 1e-5, 1e-6, 1e-7):
        for _ in range(50):
            m = rng.normal(size=(3, 8))
            m[2] = m[1] + spread * rng.normal(size=8)  # two nearly parallel rows
            gram = m @ m.T
            eig = np.linalg.eigvalsh(gram)
            if alignment_module._gram3_well_conditioned(gram):
                assert eig[-1] > 0.0 and eig[0] > 1e-12 * eig[-1]
                checked += 1
            else:
                assert eig[0] <= 1e-8 * eig[-1]  # it gives up only far below the well-conditioned
    assert checked > 100


def test_the_first_wedge_level_is_its_gather() -> None:
    """_generalised_cross_products skips the first level's gather of the 1 x 1 ones: the same bits as the
    loop that gathered it, dependent columns (exact zeros, their signs) included."""
    rng = np.random.default_rng(3)
    for n_cols, dim in ((4, 3), (6, 6), (8, 6), (12, 6), (5, 4)):
        C = rng.normal(size=(dim, n_cols))
        C[:, 1] = C[:, 0]  # a dependent pair
        C[0, 2] = -0.0
        plan = envelope_module._subset_plan(n_cols, dim)
        Ct = C.T
        W = np.ones((1, 1))
        for lv in plan.levels:
            L = W.T[lv.gather] * lv.signs
            W = np.take(Ct @ L.reshape(dim, -1), lv.take)
        signs = np.array([(-1.0) ** (j + dim - 1) for j in range(dim)])
        written_out = W[:, ::-1] * signs
        assert envelope_module._generalised_cross_products(C, plan).tobytes() == written_out.tobytes()


def test_the_mass_matrix_and_moment_rows_are_their_formulas() -> None:
    """M_RB with one S(r_g) is the blocks m·I, −m·S, m·S and inertia_about_origin; skew of Python floats is
    skew of numpy scalars; B's moment rows as one product of slices are r × d row by row."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        mass, cg, inertia = float(rng.uniform(1, 50)), rng.normal(0, 0.05, 3), np.diag(rng.uniform(0.1, 2, 3))
        cg[int(rng.integers(3))] = 0.0
        x, y, z = cg
        old_skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        assert skew(cg).tobytes() == old_skew.tobytes()
        m = np.empty((6, 6))
        m[:3, :3] = mass * np.eye(3)
        m[:3, 3:] = -mass * old_skew
        m[3:, :3] = mass * old_skew
        m[3:, 3:] = inertia_about_origin(mass, cg, inertia)
        assert rigid_body_mass_matrix(mass, cg, inertia).tobytes() == m.tobytes()
        r, d = rng.normal(0, 0.3, (8, 3)), rng.normal(size=(8, 3))
        d /= np.sqrt(np.einsum("nc,nc->n", d, d))[:, None]
        b = allocation_matrix(r, d)
        rows = np.array(
            [
                r[:, 1] * d[:, 2] - r[:, 2] * d[:, 1],
                r[:, 2] * d[:, 0] - r[:, 0] * d[:, 2],
                r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0],
            ]
        )
        assert b[3:].tobytes() == rows.tobytes() and b[:3].tobytes() == np.ascontiguousarray(d.T).tobytes()
        v = rng.normal(size=3)
        assert math.sqrt(float(v.dot(v))) == float(np.linalg.norm(v))


@pytest.mark.parametrize("name", preset_names())
def test_the_mass_block_is_its_formula(name: str) -> None:
    """The computed inertia (np.outer and np.eye written out) and the origin inertia read off M_RB are the
    old formulas' bits."""
    for design in _layouts(name):
        a = analyze(design)
        hull, spec = a.hull, design.mass
        if spec.inertia_kg_m2 is not None:
            continue
        points = components.mass_points(design)
        m_pts, r_pts, cg = points.mass_kg, points.position_m, a.mass.centre_of_gravity_m
        hull_mass = spec.mass_kg - float(m_pts.sum())
        d_hull = hull.centroid_m - cg
        inertia = hull_mass * hull.unit_inertia_m2 + hull_mass * (
            d_hull @ d_hull * np.eye(3) - np.outer(d_hull, d_hull)
        )
        d = r_pts - cg
        inertia = inertia + float(m_pts @ np.einsum("ki,ki->k", d, d)) * np.eye(3) - (d.T * m_pts) @ d
        inertia = inertia + points.own_inertia_kg_m2
        assert a.mass.inertia_cg_kg_m2.tobytes() == inertia.tobytes()
        origin = inertia_about_origin(spec.mass_kg, cg, inertia)
        assert a.mass.rigid_body_mass_matrix[3:, 3:].tobytes() == origin.tobytes()


def test_findings_kept_by_value_are_the_findings_made_afresh() -> None:
    """The analysis's findings, from builders kept by their values, equal those built anew (caches emptied),
    and a drag that repeats a finding's values gets the same finding back."""
    for name in preset_names():
        design = load_preset(name)
        clear_caches()
        first = analyze(design).warnings
        again = analyze(design).warnings
        assert first == again
        clear_caches()
        assert analyze(design).warnings == first
        assert all(isinstance(f, Finding) for f in first)
    built = analysis_module._not_neutral_finding(-3.25, -0.5, 0.001)
    assert built is analysis_module._not_neutral_finding(-3.25, -0.5, 0.001)
    assert built.text == "not neutrally buoyant: net buoyancy -3.25 N, the vehicle sinks; add 1 L of foam"
    assert dict(built.numbers) == {
        "net_buoyancy_n": -3.25,
        "ballast_for_neutral_kg": -0.5,
        "volume_change_for_neutral_m3": 0.001,
    }
    # typed: an int and a float of equal value are different keys (their texts could differ)
    assert analysis_module._single_point_finding("h0", ("yaw",)).subject == "h0"


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (math.inf, "must be finite"),
        (math.nan, "must be finite"),
        (True, "must be a number"),
        ("1", "must be a number"),
        (1e300, "must be at most"),
    ],
)
def test_a_lift_drag_table_refuses_what_it_refused(value: object, message: str) -> None:
    """The in-place check of plain floats lets every other value through to the full check."""
    with pytest.raises(ValueError, match=message):
        LiftDragTable((0.0, 5.0), (0.0, value), (0.1, 0.2))  # type: ignore[arg-type]


def test_a_lift_drag_table_takes_what_it_took() -> None:
    """Plain floats, ints and numpy floats within the limits are accepted, as before."""
    table = LiftDragTable((0.0, 5.0, 10.0), (0.0, 1, np.float64(0.4)), (0.1, 0.2, 999.0))
    assert table.lift_coefficient[1] == 1


def test_the_compiled_kernels_see_the_array_kinds_they_were_compiled_for() -> None:
    """The shared span table and the plan's facet mask reach the compiled capacity kernels as the writable,
    contiguous arrays the envelope made before (numba compiles a kernel anew for a read-only array: a second
    compilation on every cold start), whether the envelope kept every facet or dropped some."""
    from numba import typeof, types

    kinds = set()
    for name in preset_names():
        clear_caches()
        env = analyze(load_preset(name)).envelope
        plan = envelope_module._subset_plan(env.n_thrusters, env.rank) if env.rank else None
        kinds.add(plan is not None and env.normals.shape[0] == plan.members_both_t.shape[1])
        assert typeof(np.ascontiguousarray(env.generator_mask.T)) == types.Array(types.bool_, 2, "C")
    assert kinds == {True, False}  # both ways of building the mask were met


def test_a_finding_kept_by_value_tells_a_negative_zero_from_zero() -> None:
    """0.0 and -0.0 are equal and hash alike, but their texts differ ("BG = 0 mm" and "BG = -0 mm"): a
    finding kept by its values must be the one made afresh for each, whichever came first."""
    kept = analysis_module._cg_not_below_cb_finding
    fresh = kept.__wrapped__
    for first, second in ((0.0, -0.0), (-0.0, 0.0)):
        analysis_module.clear_caches()
        assert kept(first).text == fresh(first).text
        assert kept(second).text == fresh(second).text
        assert math.copysign(1.0, kept(second).numbers["bg_m"]) == math.copysign(1.0, second)
    assert fresh(-0.0).text != fresh(0.0).text
