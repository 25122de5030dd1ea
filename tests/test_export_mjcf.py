"""The ``mjcf`` export loaded by MuJoCo (the ``mujoco`` package) with its ``auv_studio_hydro`` callback: the
compiled model has the design's mass, inertia, thruster sites and limits, added mass and buoyancy (in
FLU), and 10 s under constant thrust it follows the studio's own simulation to well within 1 %."""

from __future__ import annotations

import importlib
import math
from typing import Any

import numpy as np
import pytest

from studio.io.exports.frames import FRD_TO_FLU, WRENCH_FRD_TO_FLU
from studio.sim.model import SimModel
from studio.sim.simulate import simulate

from .export_cases import CASES, case_analysis, load_module, write_export

# MuJoCo's compiled bindings ship no type stubs: the module is used untyped.
mujoco: Any = importlib.import_module("mujoco")

DURATION_S = 10.0


def _load_module(path):
    return load_module(path, f"auv_studio_hydro_{abs(hash(path))}")


@pytest.fixture(scope="module", params=CASES)
def exported(request, tmp_path_factory):
    analysis = case_analysis(request.param)
    files = write_export(analysis, "mjcf", tmp_path_factory.mktemp(f"mjcf-{request.param}"))
    xml = next(p for n, p in files.items() if n.endswith(".xml"))
    model = mujoco.MjModel.from_xml_path(str(xml))
    return analysis, model, _load_module(files["auv_studio_hydro.py"])


@pytest.fixture
def installed(exported):
    analysis, model, module = exported
    hydro = module.install(model)
    yield analysis, model, hydro
    module.uninstall()


def _site_axes(model: Any) -> np.ndarray:
    axes = []
    for k in range(model.nsite):
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.site_quat[k])
        axes.append(rot.reshape(3, 3)[:, 2])
    return np.array(axes)


def test_mujoco_compiles_the_design_mass_and_inertia(exported) -> None:
    analysis, model, _ = exported
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "vehicle")
    assert model.body_mass[body] == pytest.approx(analysis.mass.mass_kg, rel=1e-12)
    np.testing.assert_allclose(
        model.body_ipos[body], FRD_TO_FLU @ analysis.mass.centre_of_gravity_m, atol=1e-12
    )
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body])
    rot = rot.reshape(3, 3)
    inertia = rot @ np.diag(model.body_inertia[body]) @ rot.T  # MuJoCo keeps principal axes
    np.testing.assert_allclose(
        FRD_TO_FLU @ inertia @ FRD_TO_FLU.T, analysis.mass.inertia_cg_kg_m2, rtol=1e-9, atol=1e-9
    )
    assert model.opt.timestep == 0.01 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4


def test_thruster_sites_and_actuators_are_the_designs(exported) -> None:
    analysis, model, module = exported
    thrusters = analysis.design.thrusters
    assert model.nu == model.nsite == len(thrusters)
    np.testing.assert_allclose(
        model.site_pos, np.array([t.position_m for t in thrusters]) @ FRD_TO_FLU.T, atol=1e-12
    )
    np.testing.assert_allclose(
        _site_axes(model), np.array([t.direction for t in thrusters]) @ FRD_TO_FLU.T, atol=1e-9
    )
    np.testing.assert_allclose(
        model.actuator_ctrlrange, np.column_stack([analysis.thrust_min_n, analysis.thrust_max_n])
    )  # the analysis's limits, jet shares included (tests/test_export_limits.py)
    np.testing.assert_allclose(model.actuator_dynprm[:, 0], [t.time_constant_s for t in thrusters])
    assert np.all(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_FILTER)
    # The callback builds its thrust matrix from the compiled sites: it is the design's B.
    hydro = module.Hydrodynamics(model)
    np.testing.assert_allclose(WRENCH_FRD_TO_FLU @ hydro.allocation, analysis.allocation_matrix, atol=1e-9)


def _geom_volume(model: Any, geom: int) -> float:
    size = model.geom_size[geom]
    kind = model.geom_type[geom]
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return 4.0 / 3.0 * math.pi * size[0] * size[1] * size[2]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return 4.0 / 3.0 * math.pi * size[0] ** 3
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return math.pi * size[0] ** 2 * 2.0 * size[1]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return math.pi * size[0] ** 2 * 2.0 * size[1] + 4.0 / 3.0 * math.pi * size[0] ** 3
    raise AssertionError(f"no closed form for geom type {kind}")


def test_hull_geom_added_mass_and_buoyancy_are_the_designs(installed) -> None:
    analysis, model, hydro = installed
    hull = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "hull")
    if analysis.design.hull.shape != "mesh":
        assert _geom_volume(model, hull) == pytest.approx(analysis.hull.volume_m3, rel=1e-12)
    else:
        assert model.geom_type[hull] == mujoco.mjtGeom.mjGEOM_MESH
    np.testing.assert_allclose(
        WRENCH_FRD_TO_FLU @ hydro.added_mass @ WRENCH_FRD_TO_FLU, analysis.added_mass, atol=1e-12
    )
    water = analysis.design.water
    expected_b = water.density_kg_m3 * water.gravity_m_s2 * analysis.displaced_volume_m3
    assert hydro.buoyancy_n == pytest.approx(expected_b, rel=1e-12)
    # At rest and level the callback's wrench is the buoyancy: straight up, with the moment of the CB.
    cb = FRD_TO_FLU @ analysis.centre_of_buoyancy_m
    tau, _ = hydro.hydro_wrench(np.eye(3), np.zeros(6))
    np.testing.assert_allclose(tau, [0.0, 0.0, expected_b, *np.cross(cb, [0.0, 0.0, expected_b])], atol=1e-9)
    # And MuJoCo then accelerates the body as (M_RB + M_A)·ν̇ = weight + buoyancy: its own rigid body and
    # gravity, with the added mass the callback solves for.
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    weight = analysis.hydrostatics.weight_n
    cg = FRD_TO_FLU @ analysis.mass.centre_of_gravity_m
    up = np.array([0.0, 0.0, 1.0])
    restoring = np.concatenate(
        [(expected_b - weight) * up, np.cross(cb, expected_b * up) - np.cross(cg, weight * up)]
    )
    mass = (
        WRENCH_FRD_TO_FLU @ (analysis.mass.rigid_body_mass_matrix + analysis.added_mass) @ WRENCH_FRD_TO_FLU
    )
    np.testing.assert_allclose(data.qacc[0:6], np.linalg.solve(mass, restoring), atol=1e-9)


def constant_wrench(analysis) -> np.ndarray:
    """A wrench on every axis the layout controls — 20 % of its positive force capacity, 2 % of its moment
    capacity — so a run exercises all the physics at once without spinning up to tens of rad/s (where
    RK4 at 0.01 s in MuJoCo's coordinates and in the studio's drift apart by their truncation errors)."""
    share = np.array([0.2, 0.2, 0.2, 0.02, 0.02, 0.02])
    return share * analysis.max_wrench[:, 1] * (np.abs(analysis.max_wrench[:, 1]) > 1e-9)


def test_ten_seconds_of_constant_thrust_match_the_studios_simulation(installed) -> None:
    analysis, model, _ = installed
    # The export's actuators make their (lagged) control, as at rest: the studio's run to match is the one
    # without thrust falling with inflow (docs/exports.md).
    at_rest = SimModel.from_analysis(analysis).without(inflow=True)
    result = simulate(analysis, duration_s=DURATION_S, wrench=constant_wrench(analysis), model=at_rest)
    assert not result.diverged
    command = result.thrust_command_n
    np.testing.assert_allclose(command, np.broadcast_to(command[0], command.shape), atol=1e-9)  # constant
    data = mujoco.MjData(model)
    data.ctrl[:] = command[0]
    steps = round(DURATION_S / model.opt.timestep)
    track = np.empty((steps + 1, 3))
    track[0] = data.qpos[0:3]
    for k in range(steps):
        mujoco.mj_step(model, data)
        track[k + 1] = data.qpos[0:3]
    ned = track @ FRD_TO_FLU.T  # MuJoCo's z-up world with x north → NED: (x, −y, −z)
    travelled = np.linalg.norm(result.position_m - result.position_m[0], axis=1).max()
    error = np.linalg.norm(ned - result.position_m, axis=1).max()
    assert travelled > 0.5  # the run goes somewhere
    assert error <= 0.01 * travelled, f"MuJoCo is {error:.3g} m off after {travelled:.3g} m"
    # In fact they agree to well under a millimetre: the same equations, both RK4 at 0.01 s.
    assert error < 1e-3
    np.testing.assert_allclose(data.act, result.thrust_n[-1], rtol=1e-6, atol=1e-9)
