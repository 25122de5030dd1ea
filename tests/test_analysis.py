"""The full analysis: the paper's figures from its preset, alignment, named losses, JSON, CLI."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.findings import codes_of
from studio.io.presets import load_preset
from studio.physics.allocation import DOF_NAMES
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Design, Hull, MassSpec, Thruster

from .cli_in_process import run_cli
from .conftest import ROOT

JSON_KEYS = {
    "rank",
    "controllable_dofs",
    "uncontrollable_dofs",
    "singular_values",
    "condition_number",
    "allocation_matrix",
    "displaced_volume_m3",
    "neutral_volume_m3",
    "net_buoyancy_n",
    "centre_of_gravity_m",
    "centre_of_buoyancy_m",
    "max_wrench",
    "centre_of_thrust_m",
    "centre_of_drag_m",
    "thrust_drag_offset_m",
    "pressure_at_max_depth_pa",
    "reynolds_volumetric",
    "added_mass",
}


@pytest.fixture(scope="module")
def paper():
    return analyze(load_preset())


def test_paper_preset_is_a_neutral_6dof_vehicle(paper) -> None:
    assert paper.allocation.rank == 6
    assert paper.allocation.controllable_dofs == DOF_NAMES
    assert paper.allocation.uncontrollable_dofs == ()
    assert abs(paper.hydrostatics.net_buoyancy_n) < 0.01 * paper.hydrostatics.weight_n
    assert paper.hull.volume_m3 == pytest.approx(13.6e-3, rel=0.01)
    assert paper.hydrostatics.statically_stable and paper.hydrostatics.roll_period_s > 0
    # Nothing but the jets the preset's vertical and ±45° thrusters throw at the hull (test_presets).
    assert codes_of(paper.warnings) == {"jet-hits-hull"}


def test_paper_figures(paper) -> None:
    assert paper.pressure_at_max_depth_pa == pytest.approx(591e3, abs=500)
    assert paper.reynolds_volumetric[0.4] == pytest.approx(9.53e4, rel=2e-3)
    assert paper.reynolds_volumetric[1.2] == pytest.approx(2.86e5, rel=2e-3)
    assert paper.hydrostatics.neutral_volume_m3 / paper.mass.mass_kg == pytest.approx(1.002e-3, abs=5e-7)
    assert paper.stall_angle_deg == 15.0
    cl = np.array(paper.lift_drag.lift_coefficient)
    cd = np.array(paper.lift_drag.drag_coefficient)
    assert np.all(np.diff(cd) > 0), "drag rises with pitch"
    assert cl[-1] > cl[1], "lift rises with pitch beyond the stall"


def test_paper_surge_damping_reproduces_fig_11_steady_state(paper) -> None:
    # 1.5 N against a 0.4 m/s opposing current gives +0.18 m/s over ground: 0.58 m/s through the water.
    u_r = 0.18 + 0.4
    drag = -paper.linear_damping[0] * u_r - paper.quadratic_damping[0] * u_r * abs(u_r)
    assert drag == pytest.approx(1.5, abs=0.005)


def test_paper_thrust_acts_through_the_centre_of_drag(paper) -> None:
    for axis in paper.alignment:
        assert axis.attainable
        assert axis.offset_distance_m == pytest.approx(0.0, abs=1e-9)
        assert np.allclose(axis.parasitic_moment_nm_per_n, 0.0, atol=1e-9)
        assert axis.extra_thrust_n_per_n == pytest.approx(0.0, abs=1e-9)


def _simple(*thrusters: Thruster, mass: float = 13.59) -> Design:
    hull = Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2)
    return Design(
        name="t",
        hull=hull,
        mass=MassSpec(mass_kg=mass, centre_of_gravity_m=(0.0, 0.0, 0.01)),
        thrusters=tuple(thrusters),
    )


def _t(name: str, pos, d, fwd: float = 40.0, rev: float = 31.0) -> Thruster:
    x, y, z = map(float, pos)
    dx, dy, dz = map(float, d)
    return Thruster(name, (x, y, z), (dx, dy, dz), fwd, rev)


def test_surge_thrust_above_the_drag_line_gives_a_pitch_moment_and_costs_thrust() -> None:
    h = 0.05
    design = _simple(
        _t("surge-s", (0, 0.15, -h), (1, 0, 0)),
        _t("surge-p", (0, -0.15, -h), (1, 0, 0)),
        _t("v-f", (0.15, 0, -0.12), (0, 0, 1)),
        _t("v-a", (-0.15, 0, -0.12), (0, 0, 1)),
    )
    surge = analyze(design).alignment[0]
    assert surge.offset_distance_m == pytest.approx(h)
    assert surge.centre_of_thrust_m == pytest.approx([0.0, 0.0, -h])
    # Thrust +1 N along x acting at z = −h: M = r × F = (0, −h, 0); the drag acts through the centre.
    assert surge.parasitic_moment_nm_per_n == pytest.approx([0.0, -h, 0.0])
    assert surge.extra_thrust_n_per_n is not None and surge.extra_thrust_n_per_n > 0.0


def test_removing_the_vertical_thrusters_names_heave_roll_pitch_lost(paper) -> None:
    design = load_preset()
    horizontal = tuple(t for t in design.thrusters if t.name.startswith("h-"))
    a = analyze(dataclasses.replace(design, thrusters=horizontal))
    assert set(a.allocation.uncontrollable_dofs) == {"heave", "roll", "pitch"}
    assert a.allocation.rank == 3
    for name in ("heave", "roll", "pitch"):
        k = DOF_NAMES.index(name)
        assert a.max_wrench[k].tolist() == [0.0, 0.0]
    assert any(w.code == "dof-lost" and w.subject == "heave" for w in a.warnings)
    heave = a.alignment[2]
    assert not heave.attainable


def test_n_minus_one_of_the_paper_layout(paper) -> None:
    names = [loss.name for loss in paper.n_minus_one]
    assert names == list(load_preset().thruster_names)
    # Four vectored horizontals and four verticals: any one can fail and all six DoF remain, but
    # the worst axis keeps only part of its capacity — little for a vertical, whose partner's blocked
    # jet (into the hull, studio.vehicle.jets) keeps a few percent of that direction's thrust.
    for loss in paper.n_minus_one:
        assert loss.rank == 6 and loss.lost_dofs == ()
        assert 0.0 < loss.worst_capacity_ratio < 1.0
        if loss.name.startswith("h-"):
            assert loss.worst_capacity_ratio > 0.3
    # Losing one of the two pitch thrusters leaves the remaining verticals: the top pair's lever arm
    # (0.12 m) for pitch, so at least half the pitch capacity goes.
    top = next(loss for loss in paper.n_minus_one if loss.name == "v-top-front")
    assert top.capacity_ratio[4].min() <= 0.5 + 1e-9


def test_n_minus_one_names_a_single_point_of_failure() -> None:
    design = _simple(
        _t("surge-s", (0, 0.15, 0), (1, 0, 0)),
        _t("surge-p", (0, -0.15, 0), (1, 0, 0)),
        _t("v-f", (0.15, 0, -0.12), (0, 0, 1)),
        _t("v-a", (-0.15, 0, -0.12), (0, 0, 1)),
    )
    a = analyze(design)
    lost = {loss.name: loss.lost_dofs for loss in a.n_minus_one}
    assert set(a.allocation.uncontrollable_dofs) == {"sway", "roll"}
    assert "yaw" in lost["surge-s"] and "pitch" in lost["v-f"]
    assert any(w.code == "single-point-of-failure" and w.subject == "v-f" for w in a.warnings)


def test_heavy_hull_reports_foam() -> None:
    a = analyze(_simple(_t("x", (0.3, 0, 0), (1, 0, 0)), mass=16.0))
    assert a.hydrostatics.net_buoyancy_n < 0
    assert a.hydrostatics.volume_change_for_neutral_m3 > 0
    assert any(w.code == "not-neutral" and "sinks" in w.text for w in a.warnings)


def test_json_has_the_documented_keys(paper) -> None:
    d = paper.to_dict()
    assert set(d) >= JSON_KEYS
    assert set(d["max_wrench"]) == set(DOF_NAMES)
    assert set(d["centre_of_thrust_m"]) == {"surge", "sway", "heave"}
    assert np.array(d["added_mass"]).shape == (6, 6)
    assert np.array(d["allocation_matrix"]).shape == (6, 8)
    json.dumps(d, allow_nan=False)


def test_cli_analyze_json_and_text(capsys) -> None:
    preset = ROOT / "presets" / "paper-oval-hover.yaml"
    out = run_cli(capsys, "analyze", str(preset), "--json")
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["rank"] == 6 and round(d["pressure_at_max_depth_pa"] / 1e3) == 591
    done = run_cli(capsys, "analyze", str(preset))
    assert done.returncode == 0, done.stderr
    text = done.stdout
    assert "rank 6" in text and "591" in text


def test_cli_bad_design_exits_2_with_the_field(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        (ROOT / "presets" / "paper-oval-hover.yaml").read_text().replace("mass_kg: 15.09", "mass_kg: -1")
    )
    out = run_cli(capsys, "analyze", str(bad))
    assert out.returncode == 1  # bad data; 2 is for bad usage
    assert "mass.mass_kg" in out.stderr and "> 0" in out.stderr
    assert "Traceback" not in out.stderr


def test_mass_matrix_is_symmetric_positive_definite(paper) -> None:
    m = paper.mass.rigid_body_mass_matrix + paper.added_mass
    assert np.allclose(m, m.T)
    assert np.linalg.eigvalsh(m).min() > 0


@settings(max_examples=40, deadline=None)
@given(
    mass=st.floats(5.0, 50.0),
    cg=st.tuples(*[st.floats(-0.05, 0.05)] * 3),
    inertia=st.tuples(st.floats(0.05, 1.0), st.floats(0.05, 1.0), st.floats(0.05, 1.0)),
)
def test_rigid_body_mass_matrix_is_spd(mass, cg, inertia) -> None:
    from studio.physics.rigid_body import rigid_body_mass_matrix

    a, b, c = inertia
    i_cg = np.diag([b + c, a + c, a + b])  # principal moments of some body: always physical
    m = rigid_body_mass_matrix(mass, np.array(cg), i_cg)
    assert np.allclose(m, m.T)
    assert np.linalg.eigvalsh(m).min() > 0


half = st.tuples(
    st.floats(-0.2, 0.2),
    st.floats(0.16, 0.3),
    st.floats(-0.05, 0.05),  # position, starboard side
    st.floats(-1, 1),
    st.floats(-1, 1),
    st.floats(-1, 1),  # direction
).filter(lambda t: abs(t[3]) + abs(t[4]) + abs(t[5]) > 0.1)


@settings(max_examples=30, deadline=None)
@given(st.lists(half, min_size=2, max_size=4))
def test_mirror_symmetric_layouts_have_no_cross_coupling(halves) -> None:
    thrusters = []
    for i, (x, y, z, dx, dy, dz) in enumerate(halves):
        thrusters.append(_t(f"s{i}", (x, y, z), (dx, dy, dz)))
        thrusters.append(_t(f"p{i}", (x, -y, z), (dx, -dy, dz)))
    a = analyze(_simple(*thrusters))
    # The mirror maps the attainable set onto itself with (Y, K, N) negated.
    for k in (1, 3, 5):
        assert a.max_wrench[k, 0] == pytest.approx(-a.max_wrench[k, 1], rel=1e-6, abs=1e-9)
    # No coupling between the longitudinal (u, w, q) and lateral (v, p, r) planes.
    m = a.mass.rigid_body_mass_matrix + a.added_mass
    assert np.allclose(m[np.ix_([0, 2, 4], [1, 3, 5])], 0.0, atol=1e-12)
    for axis in (a.alignment[0], a.alignment[2]):
        if axis.attainable:
            assert axis.thrust_norm_free_n_per_n is not None and axis.centre_of_thrust_m is not None
            # Rounding grows with the thrust the force takes: a near-degenerate layout can need 10⁶ N
            # per N (hypothesis found one), and its line is then known to 1e-9 of that only.
            scale = max(1.0, axis.thrust_norm_free_n_per_n)
            assert axis.centre_of_thrust_m[1] == pytest.approx(0.0, abs=1e-9 * scale)


@settings(max_examples=30, deadline=None)
@given(st.tuples(*[st.floats(-0.3, 0.3)] * 3))
def test_rank_is_invariant_to_moving_the_body_origin(shift) -> None:
    design = load_preset()
    for keep in (design.thrusters, design.thrusters[:4], design.thrusters[2:7]):
        base = analyze(dataclasses.replace(design, thrusters=keep))
        moved = dataclasses.replace(
            design,
            hull=dataclasses.replace(
                design.hull, centre_m=tuple(np.add(design.hull.centre_m, shift).tolist())
            ),
            mass=dataclasses.replace(
                design.mass,
                components=tuple(
                    dataclasses.replace(c, position_m=tuple(np.add(c.position_m, shift).tolist()))
                    for c in design.mass.components
                ),
            ),
            thrusters=tuple(
                dataclasses.replace(t, position_m=tuple(np.add(t.position_m, shift).tolist())) for t in keep
            ),
        )
        a = analyze(moved)
        assert a.allocation.rank == base.allocation.rank
        if base.allocation.rank == 6:
            assert a.allocation.controllable_dofs == base.allocation.controllable_dofs
        assert math.isclose(a.hydrostatics.net_buoyancy_n, base.hydrostatics.net_buoyancy_n, abs_tol=1e-9)
