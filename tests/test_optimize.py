"""The layout optimiser: the objectives against closed forms, the known optimum of a sphere with six
thrusters, constraints held in every result, determinism, and the ``auv-studio optimize`` command."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.cli import main
from studio.errors import DesignError
from studio.geometry.surface import HullSurface
from studio.io.design_yaml import load_design
from studio.io.presets import load_preset
from studio.optimize import (
    DirectionSet,
    KeepOut,
    LayoutProblem,
    Objective,
    SearchSettings,
    ThrusterGroup,
    optimize_layout,
    prepare,
    problem_from_dict,
)
from studio.optimize.objective import score_layout
from studio.optimize.placement import violation
from studio.optimize.search import LayoutCandidate, OptimizationResult
from studio.physics.allocation import allocation_matrix
from studio.vehicle.catalog import lookup

T200 = lookup("T200-16V")
T_MEAN = 0.5 * (T200.max_forward_n + T200.max_reverse_n)
EXAMPLE_SPEC = Path(__file__).resolve().parent.parent / "examples" / "optimize-oval.yaml"
QUICK = SearchSettings(seed=0, max_generations=60, population=10, local_max_evaluations=4000)


def _best(result: OptimizationResult) -> LayoutCandidate:
    """Return a search's best layout, which every search in these tests finds."""
    assert result.best is not None, "the search found no feasible layout"
    return result.best


@pytest.fixture(scope="module")
def sphere():
    return load_preset("paper-sphere-hover")


def _sphere_radius(design) -> float:
    return design.hull.diameter_m / 2


def _canonical_six(radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs at ±x pushing y, at ±y pushing z, at ±z pushing x: B Bᵀ ∝ I (forces and moments decoupled)."""
    pos = radius * np.array(
        [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float
    )
    dirs = np.array([[0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [1, 0, 0], [1, 0, 0]], dtype=float)
    return pos, dirs


def _bounds(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.full(n, -T200.max_reverse_n), np.full(n, T200.max_forward_n)


# -- objectives against closed forms --------------------------------------------------------------------


def test_sigma_min_of_the_decoupled_six_is_the_trace_bound():
    # σ_min² ≤ tr(M Mᵀ)/6 = T²(1 + R²/L²) for six unit columns with |r × d| ≤ R; the decoupled layout
    # makes M Mᵀ = 2 T² I at L = R, so σ_min = T√2 exactly: the known optimum.
    radius = 0.15
    pos, dirs = _canonical_six(radius)
    lo, hi = _bounds(6)
    s = score_layout(
        allocation_matrix(pos, dirs),
        lo,
        hi,
        Objective("sigma-min"),
        reference_length_m=radius,
        drag_centres_m=np.zeros((3, 3)),
    )
    assert s.value == pytest.approx(T_MEAN * math.sqrt(2), rel=1e-12)


def test_capacity_of_the_decoupled_six_by_hand():
    # Each force comes from one pair pushing together (both forward or both reverse); each pure moment from
    # the pair of the perpendicular force pushing against each other with no net force, f₁ = −f₂, so the
    # reverse limit caps it: 2 R f_rev.
    radius = 0.15
    pos, dirs = _canonical_six(radius)
    lo, hi = _bounds(6)
    B = allocation_matrix(pos, dirs)
    s = score_layout(
        B, lo, hi, Objective("capacity"), reference_length_m=radius, drag_centres_m=np.zeros((3, 3))
    )
    assert s.value == pytest.approx(2 * T200.max_reverse_n, rel=1e-9)
    for k in range(3):
        assert s.max_wrench[k] == pytest.approx((-2 * T200.max_reverse_n, 2 * T200.max_forward_n), rel=1e-9)
        assert s.max_wrench[k + 3] == pytest.approx(
            (-radius * 2 * T200.max_reverse_n, radius * 2 * T200.max_reverse_n), rel=1e-9
        )
    surge_only = score_layout(
        B,
        lo,
        hi,
        Objective("capacity", dofs=("surge",), targets=(50.0,)),
        reference_length_m=radius,
        drag_centres_m=np.zeros((3, 3)),
    )
    assert surge_only.value == pytest.approx(2 * T200.max_reverse_n / 50.0, rel=1e-9)


def test_mix_terms_of_the_decoupled_six():
    # Every thrust line of the symmetric layout passes through the centre (the drag centre): no offset
    # penalty. Removing any thruster loses a force or a moment entirely, so N−1 loses all the capacity.
    radius = 0.15
    pos, dirs = _canonical_six(radius)
    lo, hi = _bounds(6)
    obj = Objective("mix", capacity_weight=1.0, offset_weight=2.0, n_minus_one_weight=0.25)
    s = score_layout(
        allocation_matrix(pos, dirs), lo, hi, obj, reference_length_m=radius, drag_centres_m=np.zeros((3, 3))
    )
    assert s.offset_penalty_n == pytest.approx(0.0, abs=1e-9)
    assert s.n_minus_one_loss_n == pytest.approx(s.capacity_n, rel=1e-9)
    assert s.value == pytest.approx(0.75 * s.capacity_n, rel=1e-9)


def test_offset_penalty_is_the_parasitic_moment_over_L():
    # Two surge thrusters 0.1 m below the drag centre: the thrust line is 0.1 m off, and full thrust
    # (2 × forward) makes 0.2·f_fwd N·m of pitch, which over L is the penalty.
    pos = np.array([[0.0, -0.1, 0.1], [0.0, 0.1, 0.1]])
    dirs = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    lo, hi = _bounds(2)
    obj = Objective("mix", dofs=("surge",), n_minus_one_weight=0.0)
    s = score_layout(
        allocation_matrix(pos, dirs), lo, hi, obj, reference_length_m=0.5, drag_centres_m=np.zeros((3, 3))
    )
    assert s.offset_penalty_n == pytest.approx(0.1 * 2 * T200.max_forward_n / 0.5, rel=1e-9)
    assert s.value == pytest.approx(s.capacity_n - s.offset_penalty_n, rel=1e-12)


# -- the known optimum ----------------------------------------------------------------------------------


# Not at zero stand-off: there a thruster on the surface blows one way into the hull unless it pushes within
# about 13° of the tangent (studio.vehicle.jets), a feasible set the search does not find within this budget.
@pytest.mark.parametrize("offset_m", [0.02, 0.05])
def test_sphere_with_six_thrusters_reaches_the_known_optimum(sphere, offset_m):
    radius = _sphere_radius(sphere)
    rho = radius + offset_m
    length = 0.5 * sphere.hull.diameter_m  # the analysis' default reference length: half the largest extent
    # Known optimum: M Mᵀ's force block has trace 6 T² (unit directions) and its moment block at most
    # 6 T² ρ²/L² (|r × d| ≤ ρ); by Cauchy interlacing σ_min² is at most the smaller block's trace over 3,
    # and the decoupled layout at radius ρ attains it: σ* = T √2 min(1, ρ/L).
    optimum = T_MEAN * math.sqrt(2.0) * min(1.0, rho / length)
    problem = LayoutProblem(
        groups=(ThrusterGroup(6, model="T200-16V"),),
        objective=Objective("sigma-min"),
        offset_m=offset_m,
        min_spacing_m=0.1,
    )
    result = optimize_layout(sphere, problem, QUICK)
    best = result.best
    assert best is not None
    assert optimum * 0.99 <= best.score.value <= optimum * (1 + 1e-9)
    # On the (offset) sphere, exactly, with unit directions; and the constraints met.
    placed = list(best.design.thrusters)
    radii = [np.linalg.norm(t.position_m) for t in placed]
    np.testing.assert_allclose(radii, rho, rtol=0, atol=1e-12)
    assert best.constraints.violation_m == 0.0
    assert best.constraints.min_spacing_m is not None and best.constraints.min_spacing_m >= 0.1
    # The history is the record of a search that only ever improved.
    values = [h.best_value for h in result.history if h.best_value is not None]
    assert values == sorted(values)
    assert values[-1] == pytest.approx(best.score.value, rel=1e-12)
    assert result.history[-1].evaluations == result.evaluations


# -- constraints ----------------------------------------------------------------------------------------


def _constrained_problem() -> LayoutProblem:
    return LayoutProblem(
        groups=(
            ThrusterGroup(4, DirectionSet("cone", axis=(0, 0, 1), angle_deg=90.0), name="H", symmetric=True),
            ThrusterGroup(
                2,
                DirectionSet("axes", axes=((0, 0, 1), (0, 0, -1))),
                name="V",
                symmetric=True,
                within_m=((-0.3, -0.3, -0.3), (0.3, 0.3, 0.0)),
            ),
            ThrusterGroup(1, DirectionSet("free"), name="C", centreline=True),
        ),
        objective=Objective("mix", dofs=("surge", "sway", "heave", "roll", "yaw")),
        fixed=(),
        offset_m=0.02,
        min_spacing_m=0.12,
        keep_out=(
            KeepOut("camera", "sphere", centre_m=(0.3, 0.0, 0.0), radius_m=0.12),
            KeepOut("battery hatch", "box", min_m=(-0.1, -0.2, -0.2), max_m=(0.1, 0.2, -0.05)),
        ),
    )


def _assert_constraints_hold(design, problem: LayoutProblem, prepared) -> None:
    placed = {t.name: t for t in design.thrusters if t.name not in problem.fixed}
    pos = np.array([t.position_m for t in placed.values()])
    # Stand-off: exactly offset_m along the ellipsoid's normal.
    a = np.array(design.hull.semi_axes_m)
    for t in placed.values():
        p = np.array(t.position_m)
        # p = q + s n(q) with q on the ellipsoid; find q by the surface map's own inverse and check both.
        q, n = _foot_on_ellipsoid(p, a, problem.offset_m)
        assert np.sum((q / a) ** 2) == pytest.approx(1.0, abs=1e-9)
        np.testing.assert_allclose(q + problem.offset_m * n, p, atol=1e-9)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2) + np.eye(len(pos)) * 1e9
    assert d.min() >= problem.min_spacing_m
    for zone in problem.keep_out:
        if zone.shape == "sphere":
            assert (np.linalg.norm(pos - zone.centre_m, axis=1) >= zone.radius_m).all()
        else:
            inside = ((pos > zone.min_m) & (pos < zone.max_m)).all(axis=1)
            assert not inside.any()
    for g in problem.groups:
        members = [placed[n] for n in g.names]
        if g.symmetric:
            for s, p in zip(members[::2], members[1::2]):
                np.testing.assert_allclose(p.position_m, np.multiply(s.position_m, (1, -1, 1)), atol=1e-12)
                np.testing.assert_allclose(p.direction, np.multiply(s.direction, (1, -1, 1)), atol=1e-12)
        if g.centreline:
            for t in members:
                assert t.position_m[1] == pytest.approx(0.0, abs=1e-12)
                assert t.direction[1] == pytest.approx(0.0, abs=1e-12)
        if g.within_m is not None:
            for t in members:
                assert all(lo - 1e-12 <= v <= hi + 1e-12 for v, lo, hi in zip(t.position_m, *g.within_m))
        for t in members:
            dvec = np.array(t.direction)
            if g.directions.kind == "cone":
                angle = math.degrees(math.acos(np.clip(dvec @ np.array(g.directions.axis), -1, 1)))
                assert angle == pytest.approx(g.directions.angle_deg, abs=1e-9)
            if g.directions.kind == "axes":
                assert min(np.abs(dvec - np.array(ax)).max() for ax in g.directions.axes) < 1e-12
    assert (
        violation(prepared.placement(np.zeros(prepared.n_parameters)), problem, prepared.fixed_positions_m)
        >= 0
    )


def _foot_on_ellipsoid(p: np.ndarray, a: np.ndarray, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the ellipsoid point q whose outward normal line passes through p at distance ``offset``."""
    from scipy.optimize import fsolve

    def residual(q):
        n = q / a**2
        n = n / np.linalg.norm(n)
        return q + offset * n - p

    q0 = p / np.sqrt(np.sum((p / a) ** 2))
    q = np.asarray(fsolve(residual, q0, xtol=1e-12), dtype=float)  # the root alone (no full_output)
    n = q / a**2
    return q, n / np.linalg.norm(n)


def test_every_constraint_holds_in_the_result():
    design = load_preset("paper-oval-hover")
    problem = _constrained_problem()
    result = optimize_layout(
        design, problem, SearchSettings(seed=3, max_generations=25, population=6, local_max_evaluations=300)
    )
    assert result.best is not None
    assert result.best.constraints.violation_m == 0.0
    clearance = result.best.constraints.keep_out_clearance_m
    assert clearance is not None and clearance >= 0.0
    prepared = prepare(design, problem)
    for cand in (result.best, *result.others):
        _assert_constraints_hold(cand.design, problem, prepared)
    # Only the placed thrusters: the design's own were replaced.
    assert set(result.best.design.thruster_names) == {n for g in problem.groups for n in g.names}


def test_fixed_thrusters_stay_and_others_are_placed_around_them():
    design = load_preset("paper-oval-hover")
    keep = design.thrusters[:2]
    problem = LayoutProblem(
        groups=(ThrusterGroup(4, DirectionSet("tangent"), name="N"),),
        objective=Objective("capacity"),
        fixed=tuple(t.name for t in keep),
        min_spacing_m=0.1,
    )
    result = optimize_layout(
        design, problem, SearchSettings(seed=1, max_generations=10, population=5, local_max_evaluations=100)
    )
    assert result.best is not None
    out = result.best.design
    assert out.thrusters[:2] == keep
    fixed_pos = np.array([t.position_m for t in keep])
    for t in out.thrusters[2:]:
        assert np.linalg.norm(fixed_pos - t.position_m, axis=1).min() >= 0.1
        # Tangent: perpendicular to the ellipsoid's normal under it.
        a = np.array(design.hull.semi_axes_m)
        _, n = _foot_on_ellipsoid(np.array(t.position_m), a, problem.offset_m)
        assert abs(np.dot(n, t.direction)) < 1e-9


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=0, max_value=2**31 - 1))
def test_violation_is_zero_exactly_when_the_constraints_hold(seed):
    design = load_preset("paper-oval-hover")
    problem = _constrained_problem()
    prepared = _prepared_cache(design, problem)
    rng = np.random.default_rng(seed)
    lo, hi = np.array(prepared.bounds).T
    x = rng.uniform(lo, hi)
    x[prepared.integrality] = np.round(x[prepared.integrality])
    placement = prepared.placement(x)
    v = violation(placement, problem, prepared.fixed_positions_m)
    p = placement.positions_m
    d = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(len(p)) * 1e9
    holds = (
        d.min() >= problem.min_spacing_m
        and (np.linalg.norm(p - problem.keep_out[0].centre_m, axis=1) >= problem.keep_out[0].radius_m).all()
        and not ((p > problem.keep_out[1].min_m) & (p < problem.keep_out[1].max_m)).all(axis=1).any()
    )
    rows = [i for i, g in enumerate(placement.groups) if problem.groups[g].within_m is not None]
    box = problem.groups[1].within_m
    assert box is not None
    holds = holds and all(((p[i] >= box[0]) & (p[i] <= box[1])).all() for i in rows)
    assert (v == 0.0) == holds


_PREPARED: dict = {}


def _prepared_cache(design, problem):
    key = (design.name, id(problem.__class__))
    if key not in _PREPARED:
        _PREPARED[key] = prepare(design, problem)
    return _PREPARED[key]


def test_no_feasible_layout_reports_none():
    design = load_preset("paper-sphere-hover")
    problem = LayoutProblem(groups=(ThrusterGroup(6),), min_spacing_m=1.0)  # a 0.3 m sphere
    result = optimize_layout(
        design, problem, SearchSettings(seed=0, max_generations=3, population=4, local_max_evaluations=0)
    )
    assert result.best is None
    assert all(h.best_value is None for h in result.history)


@pytest.mark.parametrize("ends", ["rounded", "flat"])
def test_cylinder_placements_hold_the_stand_off_exactly(ends):
    design = load_preset("paper-cylinder-hover")
    design = dataclasses.replace(design, hull=dataclasses.replace(design.hull, ends=ends))
    problem = LayoutProblem(groups=(ThrusterGroup(8),), offset_m=0.025)
    prepared = prepare(design, problem)
    assert prepared.surface.exact
    length_m, diameter_m, _ = design.hull.cylinder
    radius, half = diameter_m / 2, length_m / 2
    rng = np.random.default_rng(0)
    lo, hi = np.array(prepared.bounds).T
    for x in rng.uniform(lo, hi, size=(50, len(lo))):
        for p in prepared.placement(x).positions_m - np.array(design.hull.centre_m):
            rho = math.hypot(p[1], p[2])
            if ends == "rounded":
                straight = half - radius
                axial = max(abs(p[0]) - straight, 0.0)
                distance = math.hypot(axial, rho) - radius
            else:
                distance = rho - radius if abs(p[0]) <= half else abs(p[0]) - half
                assert rho <= radius + 1e-12 or abs(p[0]) <= half + 1e-12
            assert distance == pytest.approx(0.025, abs=1e-12)


def test_mesh_hull_placements_are_within_a_fraction_of_a_millimetre_of_the_offset(tmp_path):
    from studio.io.presets import PRESETS_DIR

    design = load_preset("paper-oval-hover")
    hull = dataclasses.replace(
        design.hull,
        shape="mesh",
        length_m=None,
        width_m=None,
        height_m=None,
        file=str(PRESETS_DIR.parent / "meshes" / "paper-oval.stl"),
        scale_m_per_unit=1.0,
    )
    design = dataclasses.replace(design, hull=hull)
    problem = LayoutProblem(groups=(ThrusterGroup(8),), offset_m=0.025)
    prepared = prepare(design, problem)
    assert not prepared.surface.exact
    surface = HullSurface(_hull_mesh(design))
    rng = np.random.default_rng(0)
    lo, hi = np.array(prepared.bounds).T
    offsets = [
        surface.offset_of(p)
        for x in rng.uniform(lo, hi, size=(15, len(lo)))
        for p in prepared.placement(x).positions_m
    ]
    np.testing.assert_allclose(offsets, 0.025, atol=3e-4)
    # The shipped mesh is its own mirror image, so mirror pairs may be placed on it.
    prepare(design, LayoutProblem(groups=(ThrusterGroup(2, symmetric=True),)))


def _hull_mesh(design):
    from studio.vehicle.analysis import vehicle_hull

    return vehicle_hull(design).mesh


# -- determinism, stopping, problem errors --------------------------------------------------------------


def test_same_seed_same_result_and_seeds_differ(sphere):
    problem = LayoutProblem(groups=(ThrusterGroup(6),), objective=Objective("capacity"))
    quick = SearchSettings(seed=5, max_generations=8, population=5, local_max_evaluations=100)
    a = optimize_layout(sphere, problem, quick)
    b = optimize_layout(sphere, problem, quick)
    c = optimize_layout(sphere, problem, dataclasses.replace(quick, seed=6))
    assert _best(a).parameters == _best(b).parameters
    assert [h.best_value for h in a.history] == [h.best_value for h in b.history]
    assert _best(a).parameters != _best(c).parameters


def test_should_stop_ends_the_search_with_the_best_so_far(sphere):
    problem = LayoutProblem(groups=(ThrusterGroup(6),))
    seen = []

    def progress(entry, total):
        seen.append(entry)

    result = optimize_layout(
        sphere,
        problem,
        SearchSettings(max_generations=500),
        progress=progress,
        should_stop=lambda: len(seen) >= 3,
    )
    assert result.stopped
    assert result.generations == 3
    assert result.best is not None and result.best.constraints.violation_m == 0.0
    assert seen == list(result.history)


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        ({"groups": []}, "problem.groups", "at least one"),
        ({"groups": [{"count": 0}]}, "problem.groups[0].count", "≥ 1"),
        ({"groups": [{"count": 3, "symmetric": True}]}, "problem.groups[0].count", "even"),
        ({"groups": [{"count": 2, "colour": "red"}]}, "problem.groups[0].colour", "not a field"),
        (
            {"groups": [{"count": 2, "directions": {"kind": "spiral"}}]},
            "problem.groups[0].directions.kind",
            "one of",
        ),
        (
            {"groups": [{"count": 2, "directions": {"kind": "cone", "angle_deg": 200}}]},
            "problem.groups[0].directions.angle_deg",
            "[0, 180]",
        ),
        (
            {
                "groups": [
                    {"count": 2, "symmetric": True, "directions": {"kind": "axes", "axes": [[0, 1, 0]]}}
                ]
            },
            "problem.groups[0].directions.axes[0]",
            "mirror",
        ),
        (
            {"groups": [{"count": 1, "centreline": True, "directions": {"kind": "tangent"}}]},
            "problem.groups[0].directions.kind",
            "centreline",
        ),
        (
            {"groups": [{"count": 2}], "objective": {"dofs": ["surge", "heave", "surge"]}},
            "problem.objective.dofs",
            "twice",
        ),
        (
            {"groups": [{"count": 2}], "objective": {"kind": "manoeuvre", "dofs": ["yaw"]}},
            "problem.objective.dofs",
            "translation",
        ),
        (
            {
                "groups": [{"count": 2}],
                "keep_out": [{"name": "k", "shape": "box", "min_m": [0, 0, 0], "max_m": [0, 1, 1]}],
            },
            "problem.keep_out[0].max_m",
            "exceed",
        ),
        ({"groups": [{"count": 2}], "min_spacing_m": -1}, "problem.min_spacing_m", "≥ 0"),
        (
            {"groups": [{"count": 2, "name": "A"}, {"count": 2, "name": "A"}]},
            "problem.groups[1].name",
            "twice",
        ),
        (
            {
                "groups": [
                    {
                        "count": 2,
                        "symmetric": True,
                        "directions": {"kind": "cone", "axis": [0, 1, 0], "angle_deg": 45},
                    }
                ]
            },
            "problem.groups[0].directions.axis",
            "180° − θ",
        ),
        (
            {
                "groups": [{"count": 2}],
                "objective": {"kind": "mix", "dofs": ["roll"], "manoeuvre_weight": 1.0},
            },
            "problem.objective.dofs",
            "translation",
        ),
        (
            {"groups": [{"count": 2}], "objective": {"kind": "mix", "dofs": ["surge"], "targets": [10]}},
            "problem.objective.targets",
            "capacity objective only",
        ),
        ({"groups": [{"count": 2, "within_m": [[0, 0, 0]]}]}, "problem.groups[0].within_m", "two corners"),
        ({"groups": [{"count": 2}], "frame_m": [[0, 0, 0]]}, "problem.frame_m", "two corners"),
        ({"groups": [{"count": 2}], "fixed": "T1"}, "problem.fixed", "list of thruster names"),
    ],
)
def test_bad_problems_name_the_field(data, field, words):
    with pytest.raises(DesignError) as err:
        problem_from_dict(data)
    assert err.value.field == field
    assert words in err.value.problem


def test_problem_and_design_must_fit(sphere):
    with pytest.raises(DesignError, match=r"fixed\[0\].*no thruster"):
        prepare(sphere, LayoutProblem(groups=(ThrusterGroup(2),), fixed=("nope",)))
    light = dataclasses.replace(sphere, mass=dataclasses.replace(sphere.mass, mass_kg=9.0))
    with pytest.raises(DesignError, match=r"groups.*more than the vehicle"):
        prepare(light, LayoutProblem(groups=(ThrusterGroup(24, model="T200-16V"),)))


def test_the_example_spec_loads_and_its_result_keeps_its_constraints(tmp_path, capsys):
    import yaml

    from studio.io.presets import PRESETS_DIR

    spec = PRESETS_DIR.parent / "examples" / "optimize-oval.yaml"
    problem = problem_from_dict(yaml.safe_load(spec.read_text()))
    assert [g.names for g in problem.groups] == [("H1s", "H1p", "H2s", "H2p"), ("V1s", "V1p")]
    out = tmp_path / "best.yaml"
    assert (
        main(
            [
                "optimize",
                "--spec",
                str(spec),
                "--generations",
                "20",
                "--population",
                "6",
                "--local-evaluations",
                "100",
                "--serial",
                "--quiet",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    design = load_design(out)
    _assert_constraints_hold(design, problem, prepare(design, problem))
    assert "keep-out clearance" in capsys.readouterr().out


# -- the manoeuvre objective ----------------------------------------------------------------------------


def test_manoeuvre_speed_is_below_terminal_speed_and_approaches_it():
    # On the sphere (no Munk moment: equal added mass on every axis) with the attitude held, the speed made
    # good over the run is below the terminal speed — the smaller of u*, where 0.9 × capacity meets the surge
    # damping (X_u u + X_u|u| u² = 0.9 X_max), and the steady top speed, where the thrust falling with the
    # inflow runs out first (the power report's) — and close to it after a long run.
    from studio.optimize.search import manoeuvre_speed
    from studio.vehicle.analysis import analyze

    design = load_preset("paper-sphere-hover")
    a = analyze(design)
    thrust = 0.9 * a.max_wrench[0, 1]
    d_lin, d_quad = -a.linear_damping[0], -a.quadratic_damping[0]
    u_star = (-d_lin + math.sqrt(d_lin**2 + 4 * d_quad * thrust)) / (2 * d_quad)
    u_star = min(u_star, a.performance.top_speeds_m_s[0])
    short = manoeuvre_speed(design, Objective("manoeuvre", dofs=("surge",), manoeuvre_duration_s=10.0))
    long = manoeuvre_speed(design, Objective("manoeuvre", dofs=("surge",), manoeuvre_duration_s=60.0))
    assert 0 < short < long < u_star
    assert long > 0.9 * u_star


# -- the command ----------------------------------------------------------------------------------------


def test_optimize_command_writes_a_design_that_loads_back(tmp_path, capsys):
    out = tmp_path / "best.yaml"
    report = tmp_path / "report.json"
    code = main(
        [
            "optimize",
            "--preset",
            "paper-sphere-hover",
            "--thrusters",
            "6",
            "--objective",
            "sigma-min",
            "--offset-m",
            "0.02",  # on the surface (0) jets confine each thruster to near-tangent pushes: see above
            "--generations",
            "60",
            "--seed",
            "0",
            "--model",
            "T200-16V",
            "--serial",
            "--quiet",
            "-o",
            str(out),
            "--report",
            str(report),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "best sigma-min" in text and f"wrote {out}" in text
    assert "history: gen 1 " in text and "→ refined " in text
    design = load_design(out)
    assert len(design.thrusters) == 6
    # The written layout scores what the command said.
    from studio.vehicle.analysis import analyze

    a = analyze(design)
    assert design.hull.diameter_m is not None  # the sphere
    radius = design.hull.diameter_m / 2
    s = score_layout(
        a.allocation_matrix,
        a.thrust_min_n,
        a.thrust_max_n,
        Objective("sigma-min"),
        reference_length_m=a.reference_length_m,
        drag_centres_m=a.hull.drag_centres_m,
    )
    assert s.value >= 0.99 * T_MEAN * math.sqrt(1 + (radius / a.reference_length_m) ** 2)
    import json

    data = json.loads(report.read_text())
    assert data["best"]["score"]["value"] == pytest.approx(s.value, rel=1e-9)
    assert data["history"][-1]["evaluations"] == data["evaluations"]


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--thrusters", "0"], "--thrusters"),
        (
            ["--thrusters", "4", "--directions", "cone", "--cone-axis", "0,0,0"],
            "--cone-axis: must not be zero-length",
        ),
        (["--thrusters", "4", "--keep-out", "0,0,0,-1"], "--keep-out: radius_m must be > 0"),
        (["--thrusters", "4", "--seed", "-1"], "--seed: must be a whole number"),
        (["--thrusters", "4", "--generations", "0"], "--generations: must be a whole number ≥ 1"),
        (["--thrusters", "4", "--frame", "0,0,0,0.1,0.1,0.1"], "--frame: must enclose the hull"),
        (["--spec", str(EXAMPLE_SPEC), "--offset-m", "0.05"], "--offset-m: describes the problem"),
        (["--thrusters", "4", "--dofs", "surge,wobble"], "--dofs"),
        ([], "--thrusters: is required"),
        (["--thrusters", "4", "--fixed", "ghost"], "--fixed: names no thruster"),
        (["--thrusters", "4", "--serial", "--scheduler", "tcp://127.0.0.1:1"], "--serial"),
    ],
)
def test_optimize_command_refuses_bad_options(tmp_path, capsys, argv, words):
    where = [] if "--serial" in argv else ["--serial"]
    code = main(
        [
            "optimize",
            "--preset",
            "paper-sphere-hover",
            *argv,
            *where,
            "--quiet",
            "-o",
            str(tmp_path / "x.yaml"),
        ]
    )
    assert code == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "x.yaml").exists()


def test_the_command_line_lists_the_same_kinds_as_the_core():
    from studio.cli import DIRECTION_KINDS as CLI_DIRECTIONS
    from studio.cli import OBJECTIVE_KINDS as CLI_OBJECTIVES
    from studio.optimize.problem import DIRECTION_KINDS, OBJECTIVE_KINDS

    assert CLI_OBJECTIVES == OBJECTIVE_KINDS
    assert CLI_DIRECTIONS == DIRECTION_KINDS


def test_a_frame_mounts_thrusters_on_its_faces():
    design = load_preset("vectored-6-rov")
    from studio.vehicle.analysis import vehicle_hull

    bounds = np.asarray(vehicle_hull(design).mesh.bounds)
    lo, hi = tuple(bounds[0] - 0.05), tuple(bounds[1] + 0.05)
    problem = LayoutProblem(groups=(ThrusterGroup(6, symmetric=True),), frame_m=(lo, hi), offset_m=0.01)
    prepared = prepare(design, problem)
    rng = np.random.default_rng(1)
    b = np.array(prepared.bounds)
    for x in rng.uniform(b[:, 0], b[:, 1], size=(30, len(b))):
        for p in prepared.placement(x).positions_m:
            outside = np.maximum(np.array(lo) - p, p - np.array(hi))
            # On exactly one face, 1 cm out; within the face's extent on the other two axes.
            assert outside.max() == pytest.approx(0.01, abs=1e-12)
            assert np.sort(outside)[1] < 0
    with pytest.raises(DesignError, match="frame_m: must enclose the hull"):
        prepare(
            design,
            LayoutProblem(groups=(ThrusterGroup(2),), frame_m=((-0.01, -0.01, -0.01), (0.01, 0.01, 0.01))),
        )


def test_symmetry_needs_a_symmetric_hull(sphere):
    shifted = dataclasses.replace(sphere, hull=dataclasses.replace(sphere.hull, centre_m=(0.0, 0.05, 0.0)))
    with pytest.raises(DesignError, match=r"groups\[0\]\.symmetric: needs a hull"):
        prepare(shifted, LayoutProblem(groups=(ThrusterGroup(2, symmetric=True),)))
    prepare(shifted, LayoutProblem(groups=(ThrusterGroup(2),)))  # without symmetry it is fine


def test_a_hard_to_satisfy_problem_is_searched_until_feasible(sphere):
    # Two thrusters confined to a small box plus six free ones: the first generations are all infeasible,
    # and a relative convergence test on their ~1e6 energies would have stopped the search there.
    problem = LayoutProblem(
        groups=(
            ThrusterGroup(2, name="A", within_m=((-0.3, -0.06, -0.06), (-0.1, 0.06, 0.06))),
            ThrusterGroup(6, name="B"),
        ),
        min_spacing_m=0.05,
    )
    result = optimize_layout(
        sphere, problem, SearchSettings(seed=0, max_generations=50, population=5, local_max_evaluations=0)
    )
    assert result.best is not None and result.best.constraints.violation_m == 0.0
    assert result.history[0].best_value is None  # it did start infeasible


def test_next_best_layouts_are_distinct_even_with_a_single_allowed_axis(sphere):
    problem = LayoutProblem(
        groups=(
            ThrusterGroup(2, DirectionSet("axes", axes=((0, 0, 1),)), name="V"),
            ThrusterGroup(4, name="H"),
        )
    )
    result = optimize_layout(
        sphere, problem, SearchSettings(seed=2, max_generations=10, population=5, local_max_evaluations=0)
    )
    params = [_best(result).parameters, *(c.parameters for c in result.others)]
    assert len(params) > 1 and len(set(params)) == len(params)


def test_fixed_thrusters_named_like_placed_ones_get_another_prefix(tmp_path, capsys):
    first = tmp_path / "first.yaml"
    assert (
        main(
            [
                "optimize",
                "--preset",
                "paper-sphere-hover",
                "--thrusters",
                "6",
                "--generations",
                "3",
                "--population",
                "4",
                "--local-evaluations",
                "0",
                "--serial",
                "--quiet",
                "-o",
                str(first),
            ]
        )
        == 0
    )
    second = tmp_path / "second.yaml"
    assert (
        main(
            [
                "optimize",
                str(first),
                "--thrusters",
                "4",
                "--fixed",
                "T1,T2",
                "--generations",
                "3",
                "--population",
                "4",
                "--local-evaluations",
                "0",
                "--serial",
                "--quiet",
                "-o",
                str(second),
            ]
        )
        == 0
    )
    assert load_design(second).thruster_names == ("T1", "T2", "N1", "N2", "N3", "N4")


@pytest.mark.parametrize("count", [4, 6, 8])
def test_the_soft_capacity_is_a_close_lower_bound_of_the_capacity(sphere, count):
    from studio.optimize.objective import required_capacity, soft_capacity
    from studio.physics.envelope import envelope_unchecked

    problem = LayoutProblem(
        groups=(ThrusterGroup(count),),
        min_spacing_m=0.0,
        objective=Objective("capacity", dofs=("surge", "heave", "yaw")),
    )
    prepared = prepare(sphere, problem)
    rng = np.random.default_rng(4)
    lo, hi = np.array(prepared.bounds).T
    for x in rng.uniform(lo, hi, size=(40, len(lo))):
        B = prepared.matrix(prepared.placement(x))
        env = envelope_unchecked(B, prepared.f_min, prepared.f_max, 1e-9, prepared.reference_length_m)
        true = required_capacity(np.array(env.max_wrench), problem.objective, prepared.reference_length_m)
        for beta in (10.0, 30.0, 100.0):
            soft = soft_capacity(env, problem.objective, prepared.reference_length_m, beta)
            k = len(env.offsets) * 6
            assert soft <= true + 1e-9
            assert soft >= true - true / beta * math.log(max(k, 1)) - 1e-9


def test_a_prepared_problem_is_used_only_with_its_own_design_and_problem(sphere):
    problem = LayoutProblem(groups=(ThrusterGroup(6),))
    prepared = prepare(sphere, problem)
    quick = SearchSettings(seed=5, max_generations=3, population=4, local_max_evaluations=0)
    assert (
        _best(optimize_layout(sphere, problem, quick, prepared=prepared)).parameters
        == _best(optimize_layout(sphere, problem, quick)).parameters
    )
    with pytest.raises(ValueError, match="prepared"):
        optimize_layout(sphere, LayoutProblem(groups=(ThrusterGroup(4),)), quick, prepared=prepared)
