"""Jets and intakes: the closed-form ray casts against the mesh, Dang & Laheij's relations, the deductions,
findings and caching of the analysis, and an optimiser that never returns a layout whose jets are blocked."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.findings import of_code
from studio.geometry.rays import CHORD_MIN_M, mesh_entry
from studio.io.presets import load_preset
from studio.optimize import (
    DirectionSet,
    LayoutProblem,
    Objective,
    SearchSettings,
    ThrusterGroup,
    optimize_layout,
)
from studio.optimize.search import prepare
from studio.physics.envelope import wrench_envelope
from studio.physics.interaction import hull_jet_ratio, inline_ratio, jet_pair_losses, off_axis_ratio
from studio.sweep.metrics import KEY_METRICS, variant_metrics
from studio.vehicle import jets as jets_module
from studio.vehicle.analysis import analyze, vehicle_hull
from studio.vehicle.catalog import CATALOG
from studio.vehicle.design import Hull
from studio.vehicle.hull_model import hull_model
from studio.vehicle.jets import JET_REACH_D, NOTICE_LOSS, cast_hull

HULLS = (
    Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2),
    Hull(shape="sphere", diameter_m=0.2962, centre_m=(0.01, -0.02, 0.005)),
    Hull(shape="saucer", diameter_m=0.4, height_m=0.16),
    Hull(shape="cylinder", length_m=0.6, diameter_m=0.18, ends="rounded"),
    Hull(shape="cylinder", length_m=0.6, diameter_m=0.18, ends="flat"),
)


@pytest.mark.parametrize("hull", HULLS, ids=lambda h: f"{h.shape}-{h.ends}")
def test_closed_form_casts_agree_with_the_mesh(hull) -> None:
    model = hull_model(hull, 998.19, 1.002e-6)
    rng = np.random.default_rng(7)
    centre = np.asarray(hull.centre_m)
    # Origins outside the hull; directions aimed near its centre (most enter) or anywhere (many miss).
    origins = centre + rng.normal(size=(60, 3)) * 0.25
    origins += 0.4 * origins / np.linalg.norm(origins, axis=1)[:, None]
    aim = centre + rng.normal(size=(60, 3)) * 0.08 - origins
    dirs = np.vstack([aim[:40], rng.normal(size=(20, 3))])
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    x, cos = cast_hull(model, origins, dirs)
    x_mesh, cos_mesh = mesh_entry(model.mesh, origins, dirs)
    both = np.isfinite(x) & np.isfinite(x_mesh)
    assert both.sum() >= 30
    # Where both see an entry they agree to the mesh's faceting; where only one does, the ray grazes.
    np.testing.assert_allclose(x[both], x_mesh[both], atol=2e-3)
    np.testing.assert_allclose(cos[both], cos_mesh[both], atol=0.05)
    assert np.count_nonzero(np.isfinite(x) != np.isfinite(x_mesh)) <= 2


def test_a_ray_from_the_surface_counts_only_when_it_runs_into_the_body() -> None:
    model = hull_model(HULLS[1], 998.19, 1.002e-6)
    c = np.asarray(HULLS[1].centre_m)
    assert HULLS[1].diameter_m is not None  # a sphere
    r = HULLS[1].diameter_m / 2
    on = c + np.array([r, 0.0, 0.0])
    inside = c + np.array([r - 0.001, 0.0, 0.0])  # within the mounting tolerance
    rays = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    x, cos = cast_hull(model, np.array([on, on, on]), rays)
    assert x[0] == 0.0 and cos[0] == pytest.approx(1.0)  # straight in from the surface
    assert x[1] == math.inf and x[2] == math.inf  # straight out, and tangent
    x, _ = cast_hull(model, np.array([inside, inside]), rays[:2])
    assert x[0] == 0.0 and x[1] == math.inf  # out of the body within CHORD_MIN_M is no entry
    assert CHORD_MIN_M > 0.001


def test_dang_and_laheij_relations() -> None:
    assert inline_ratio(0.0) == 0.0
    assert inline_ratio(10.0) == pytest.approx(1.0 - 0.75 ** (10.0 ** (2.0 / 3.0)))
    assert inline_ratio(10.0) == pytest.approx(0.737, abs=1e-3)  # a quarter lost 10 D downstream
    t = np.linspace(0.05, 0.95, 7)
    np.testing.assert_allclose(off_axis_ratio(t, 0.0), t)
    assert np.all(np.diff(off_axis_ratio(0.5, np.array([0.0, 5.0, 10.0, 20.0, 45.0]))) > 0)
    assert off_axis_ratio(0.5, 90.0) > 0.999
    # The hull relation: nothing left at the nozzle head on, nothing lost for a jet along the surface.
    assert hull_jet_ratio(0.0, 1.0) == 0.0 and hull_jet_ratio(0.0, 0.0) == 1.0
    assert hull_jet_ratio(10.0, 1.0) == pytest.approx(inline_ratio(10.0))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_compiled_pair_check_is_the_relations(seed) -> None:
    rng = np.random.default_rng(seed)
    n = 5
    p = rng.normal(size=(n, 3)) * 0.3
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    dia = np.full(n, 0.076)
    hull_x = np.where(rng.random((n, 2)) < 0.3, rng.random((n, 2)) * 0.3, np.inf)
    out = [np.empty(n * n, dtype=np.int64), np.empty(n * n, dtype=np.int64)] + [
        np.empty(n * n) for _ in range(3)
    ]
    out.append(np.empty(n * n, dtype=np.int64))
    k = jet_pair_losses(p, d, dia, hull_x, NOTICE_LOSS, *out)
    found = {(int(out[0][m]), int(out[1][m])): (out[2][m], out[5][m]) for m in range(k)}
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            v = p[j] - p[i]
            along = float(v @ d[i])
            dist = float(np.linalg.norm(v))
            col = 1 if along > 0 else 0
            phi = math.degrees(math.acos(min(abs(along) / dist, 1.0)))
            ratio = float(off_axis_ratio(inline_ratio(dist / 0.076), phi))
            expected = abs(along) < hull_x[i, col] and 1.0 - ratio >= NOTICE_LOSS
            assert ((i, j) in found) == expected
            if expected:
                assert found[i, j][0] == pytest.approx(ratio, rel=1e-12)
                assert found[i, j][1] == col


@pytest.fixture(scope="module")
def sphere():
    return load_preset("paper-sphere-hover")


def _pointed(design, name, direction):
    thrusters = tuple(
        dataclasses.replace(t, direction=direction) if t.name == name else t for t in design.thrusters
    )
    return dataclasses.replace(design, thrusters=thrusters)


def test_a_jet_into_the_hull_is_named_deducted_and_costs_capacity(sphere) -> None:
    # h-front-starboard at (0.1, 0.144, 0) turned to push +y: its forward jet runs along −y into the hull.
    design = _pointed(sphere, "h-front-starboard", (0.0, 1.0, 0.0))
    a = analyze(design)
    found = [w for w in of_code(a.warnings, "jet-hits-hull") if w.subject == "h-front-starboard"]
    assert len(found) == 1 and "'h-front-starboard'" in found[0].text and "forward" in found[0].text
    # By hand: the ray y ↓ from (0.1, 0.144) meets the sphere of radius 0.1481 at y = √(r² − 0.1²).
    r = sphere.hull.diameter_m / 2
    y_hit = math.sqrt(r * r - 0.1 * 0.1)
    x = 0.144 - y_hit
    normal = np.array([0.1, y_hit, 0.0]) / r
    cos = float(normal @ np.array([0.0, 1.0, 0.0]))
    ratio = 1.0 - cos**2 * 0.75 ** ((x / 0.076) ** (2.0 / 3.0))
    assert found[0].numbers["distance_m"] == pytest.approx(x, abs=1e-9)
    assert a.jets.forward_ratio[0] == pytest.approx(ratio, rel=1e-9)
    assert a.thrust_max_n[0] == pytest.approx(ratio * CATALOG["T200-12V"].max_forward_n, rel=1e-12)
    # The envelope uses the deducted limits: sway capacity below what the bollard limits would give.
    bollard = wrench_envelope(
        a.allocation_matrix,
        a.bollard_thrust_min_n,
        a.bollard_thrust_max_n,
        reference_length_m=a.reference_length_m,
    )
    assert a.max_wrench[1, 1] < bollard.max_wrench[1, 1] - 1.0
    assert a.to_dict()["jets"][0]["thruster"] == "h-front-starboard"


def test_tunnel_thrusters_are_not_cast_against_their_hull() -> None:
    torpedo = analyze(load_preset("torpedo-auv"))
    tunnels = {t.name for t in torpedo.design.thrusters if t.mount == "tunnel"}
    assert tunnels and not any(h.thruster in tunnels and h.target == "hull" for h in torpedo.jets.hits)


def test_a_thruster_in_anothers_jet_keeps_dang_and_laheijs_share_unless_the_hull_shields_it(sphere) -> None:
    base = sphere.thrusters[0]
    a_t = dataclasses.replace(base, name="A", position_m=(0.5, 0.4, 0.0), direction=(1.0, 0.0, 0.0))
    b_t = dataclasses.replace(base, name="B", position_m=(0.2, 0.4, 0.0), direction=(0.0, 0.0, 1.0))
    design = dataclasses.replace(sphere, thrusters=(a_t, b_t))
    a = analyze(design)
    expected = float(inline_ratio(0.3 / 0.076))
    hits = [h for h in a.jets.hits if h.target == "B"]
    assert [(h.thruster, h.side, h.deducted) for h in hits] == [("A", "forward", "B")]
    assert a.jets.forward_ratio[1] == pytest.approx(expected) and a.jets.reverse_ratio[1] == pytest.approx(
        expected
    )
    assert a.jets.forward_ratio[0] == 1.0
    assert any(w.code == "jet-hits-thruster" and w.subject == "A" and "'B'" in w.text for w in a.warnings)
    # Behind the hull, the same jet meets the hull first and B is shielded.
    b_far = dataclasses.replace(b_t, position_m=(-0.5, 0.0, 0.0))
    a_near = dataclasses.replace(a_t, position_m=(0.5, 0.0, 0.0))
    shielded = analyze(dataclasses.replace(design, thrusters=(a_near, b_far)))
    assert not [h for h in shielded.jets.hits if h.target == "B"]
    assert [h.target for h in shielded.jets.hits if h.thruster == "A"] == ["hull"]
    assert JET_REACH_D * 0.076 > 0.5


def test_hull_casts_are_cached_per_hull_and_pose(monkeypatch, sphere) -> None:
    hull = dataclasses.replace(sphere.hull, diameter_m=0.29621)  # a hull no other test has cast against
    design = dataclasses.replace(sphere, hull=hull)
    calls = []
    real = jets_module.cast_hull

    def counting(model, origins, directions):
        calls.append(len(origins))
        return real(model, origins, directions)

    monkeypatch.setattr(jets_module, "cast_hull", counting)
    first = analyze(design)
    assert calls == [2 * len(design.thrusters)]  # every pose, both rays, in one call
    again = analyze(design)
    assert calls == [2 * len(design.thrusters)]  # nothing recast
    np.testing.assert_array_equal(first.thrust_max_n, again.thrust_max_n)
    t0 = design.thrusters[0]
    moved = dataclasses.replace(t0, position_m=(t0.position_m[0] + 0.001, *t0.position_m[1:]))
    analyze(dataclasses.replace(design, thrusters=(moved, *design.thrusters[1:])))
    assert calls[1:] == [2]  # a drag recasts the dragged thruster only
    vehicle_hull(design)


QUICK = SearchSettings(seed=0, max_generations=25, population=6, local_max_evaluations=300)


def test_the_optimiser_never_returns_a_layout_whose_jets_are_blocked(sphere) -> None:
    start = analyze(sphere)
    assert of_code(start.warnings, "jet-hits-hull")  # the start layout blows into its hull
    problem = LayoutProblem(
        groups=(ThrusterGroup(6, DirectionSet("free"), model="T200-16V"),), offset_m=0.02, min_spacing_m=0.1
    )
    result = optimize_layout(sphere, problem, QUICK)
    assert result.best is not None
    for candidate in (result.best, *result.others):
        a = analyze(candidate.design)
        assert not of_code(a.warnings, "jet-hits-hull") and not [h for h in a.jets.hits if h.target == "hull"]
        assert candidate.constraints.jet_violation_m == 0.0 == candidate.constraints.violation_m
        # A thruster left in another's jet is priced, not forbidden: the score is the analysis' capacity,
        # from the same deducted limits.
        assert candidate.score.capacity_n == pytest.approx(
            min(
                min(-a.max_wrench[k, 0], a.max_wrench[k, 1]) / (1.0 if k < 3 else a.reference_length_m)
                for k in range(6)
            ),
            rel=1e-9,
        )
    # A problem whose every layout blows into the hull (thrust along the outward normal) has no answer.
    blocked = LayoutProblem(
        groups=(ThrusterGroup(6, DirectionSet("normal"), model="T200-16V"),), offset_m=0.02
    )
    assert optimize_layout(sphere, blocked, QUICK).best is None


def test_a_blocked_candidate_is_infeasible_by_its_obstruction(sphere) -> None:
    problem = LayoutProblem(
        groups=(ThrusterGroup(2, DirectionSet("normal"), model="T200-16V"),), min_spacing_m=0.0
    )
    prepared = prepare(sphere, dataclasses.replace(problem, objective=Objective("capacity", dofs=("surge",))))
    x = np.array([0.5, 0.3, -0.5, 2.0])
    placement, v, score = prepared.score(x)
    assert score is None and v > 0.0
    assert v == pytest.approx(prepared.jet_violation(placement))
    # Each placed thruster's inward jet meets the surface head on at the 3 cm stand-off: the reach times the loss.
    jets = prepared.jets(placement)
    assert jets is not None  # a hull to cast on
    hull_hits = [h for h in jets.hits if h.target == "hull" and h.thruster in placement.names]
    assert len(hull_hits) == 2
    assert [h.distance_m for h in hull_hits] == pytest.approx([problem.offset_m] * 2)
    assert sum(h.violation_m for h in hull_hits) == pytest.approx(
        sum(JET_REACH_D * 0.076 * (1.0 - h.thrust_ratio - NOTICE_LOSS) for h in hull_hits)
    )


def test_the_sweep_ranks_jet_losses(sphere) -> None:
    clean = variant_metrics(analyze(dataclasses.replace(sphere, thrusters=sphere.thrusters[:4])))
    blocked = variant_metrics(analyze(sphere))
    assert clean["jet_hits"] == 0 and clean["jet_thrust_lost_n"] == 0.0
    a = analyze(sphere)
    lost = (a.bollard_thrust_max_n - a.thrust_max_n).sum() + (a.thrust_min_n - a.bollard_thrust_min_n).sum()
    assert blocked["jet_hits"] == 4 and blocked["jet_thrust_lost_n"] == pytest.approx(lost)
    metric = next(m for m in KEY_METRICS if m.column == "jet_thrust_lost_n")
    clean_key, blocked_key = metric.key(clean["jet_thrust_lost_n"]), metric.key(blocked["jet_thrust_lost_n"])
    assert clean_key is not None and blocked_key is not None and clean_key > blocked_key
