"""The Myring hull against independent references: numerical quadrature of its profile, half-ellipsoid
and cone closed forms, REMUS 100's published dimensions, and a 3-D boundary-element solve of the same body."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from scipy.integrate import quad

from studio.errors import DesignError
from studio.geometry.myring import MyringShape, myring_mesh, myring_profile_xr
from studio.io.design_yaml import dumps, loads
from studio.vehicle.analysis import analyze

#: REMUS 100 (Prestero 2001, Table 2.1): nose a, mid-body b, tail c, diameter d, n, θ.
REMUS = MyringShape(0.191, 0.654, 0.541, 0.191, 2.0, math.radians(25.0))

SHAPES = [
    REMUS,
    MyringShape(0.30, 0.0, 0.50, 0.25, 1.0, 0.0),  # no mid-body, pointed nose, tail ending flat on the axis
    MyringShape(0.10, 1.20, 0.35, 0.32, 3.5, math.atan(1.5 * 0.32 / 0.35)),  # the steepest tail allowed
]


def _quad(fn, shape: MyringShape) -> float:
    a, b = shape.nose_length_m, shape.mid_length_m
    value, _ = quad(fn, 0.0, shape.length_m, points=[a, a + b], limit=400, epsabs=0.0, epsrel=1e-12)
    return float(value)


def _r(shape: MyringShape, s: float) -> float:
    return float(shape.radius_m(s))


@pytest.mark.parametrize("shape", SHAPES)
def test_volume_and_centre_of_buoyancy_equal_the_integrals_of_the_profile(shape: MyringShape) -> None:
    volume = _quad(lambda s: math.pi * _r(shape, s) ** 2, shape)
    moment = _quad(lambda s: s * math.pi * _r(shape, s) ** 2, shape)
    assert shape.volume_m3 == pytest.approx(volume, rel=1e-10)
    assert shape.centroid_from_nose_m == pytest.approx(moment / volume, rel=1e-10)
    side = _quad(lambda s: 2.0 * _r(shape, s), shape)
    side_moment = _quad(lambda s: s * 2.0 * _r(shape, s), shape)
    assert shape.side_area_m2 == pytest.approx(side, rel=1e-10)
    assert shape.side_centroid_from_nose_m == pytest.approx(side_moment / side, rel=1e-10)


def test_an_elliptic_nose_is_half_a_spheroid_and_a_level_tail_a_hand_integral() -> None:
    # n = 2 makes the nose half a prolate spheroid, (2/3)·π·R²·a; with θ = 0 the tail is
    # r = R·(1 − 3u² + 2u³), u = ξ/c, and ∫₀¹ (1 − 3u² + 2u³)² du = 13/35 by hand.
    a, c, d = 0.2, 0.4, 0.2
    r = d / 2
    shape = MyringShape(a, 0.0, c, d, 2.0, 0.0)
    assert shape.volume_m3 == pytest.approx(
        2.0 / 3.0 * math.pi * r * r * a + 13.0 / 35.0 * math.pi * r * r * c
    )


def test_remus_100_displaces_its_published_volume() -> None:
    # PHYSICS_NOTES (Myring profile, REMUS 100 dimensions): about 31.7 L.
    assert REMUS.volume_m3 == pytest.approx(31.7e-3, rel=2e-3)
    assert REMUS.length_m == pytest.approx(1.386)


@pytest.mark.parametrize("shape", SHAPES)
def test_the_profile_joins_smoothly_and_ends_at_the_tail_angle(shape: MyringShape) -> None:
    a, b, c = shape.nose_length_m, shape.mid_length_m, shape.tail_length_m
    radius = shape.diameter_m / 2
    assert _r(shape, 0.0) == 0.0
    assert _r(shape, a) == pytest.approx(radius)
    assert _r(shape, a + b + c) == pytest.approx(0.0, abs=1e-12)
    h = 1e-6
    slope_end = (_r(shape, a + b + c) - _r(shape, a + b + c - h)) / h
    assert slope_end == pytest.approx(-math.tan(shape.tail_half_angle_rad), abs=1e-4)
    slope_join = (_r(shape, a + b + h) - _r(shape, a + b)) / h
    assert slope_join == pytest.approx(0.0, abs=1e-4)
    s = np.linspace(0.0, shape.length_m, 2001)
    r = shape.radius_m(s)
    assert (r >= 0.0).all() and (r <= radius + 1e-12).all()


@pytest.mark.parametrize("shape", SHAPES)
def test_the_mesh_is_the_body_placed_on_its_centroid(shape: MyringShape) -> None:
    mesh = myring_mesh(shape)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(shape.volume_m3, rel=5e-3)
    assert mesh.volume < shape.volume_m3  # inscribed facets
    np.testing.assert_allclose(mesh.center_mass, 0.0, atol=2e-3 * shape.length_m)
    np.testing.assert_allclose(mesh.extents, [shape.length_m, shape.diameter_m, shape.diameter_m], rtol=2e-3)
    nose_x = shape.centroid_from_nose_m
    assert mesh.bounds[1][0] == pytest.approx(nose_x, abs=1e-9)


def test_profile_runs_pole_to_pole_with_x_not_decreasing() -> None:
    prof = myring_profile_xr(REMUS, panel_m=0.01)
    assert prof[0, 1] == 0.0 and prof[-1, 1] == 0.0
    assert (np.diff(prof[:, 0]) >= 0.0).all()


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"tail_half_angle_rad": 1.2}, "tail_half_angle_rad"),
        ({"tail_half_angle_rad": -0.1}, "tail_half_angle_rad"),
        ({"nose_exponent": 0.0}, "nose_exponent"),
        ({"mid_length_m": -0.1}, "mid_length_m"),
        ({"nose_length_m": 0.0}, "nose_length_m"),
    ],
)
def test_an_impossible_profile_is_refused_naming_the_field(changes: dict, field: str) -> None:
    values = {**REMUS.__dict__, **changes}
    with pytest.raises(DesignError) as err:
        MyringShape(**values)
    assert err.value.field == field


def _remus_design_yaml(paper_data: dict) -> str:
    data = dict(paper_data)
    data["hull"] = {
        "shape": "myring",
        "nose_length_m": 0.191,
        "mid_length_m": 0.654,
        "tail_length_m": 0.541,
        "diameter_m": 0.191,
        "nose_exponent": 2.0,
        "tail_half_angle_rad": math.radians(25.0),
    }
    data["thrusters"] = [
        {**t, "position_m": [-0.75 if i % 2 else 0.6, 0.0, 0.12 if t["position_m"][2] > 0 else -0.12]}
        for i, t in enumerate(paper_data["thrusters"][:4])
    ]
    return yaml.safe_dump(data, sort_keys=False)


def test_a_myring_design_round_trips_and_analyses_with_the_exact_volume(paper_data, tmp_path) -> None:
    design = loads(_remus_design_yaml(paper_data), base_dir=tmp_path)
    assert design.hull.shape == "myring"
    again = loads(dumps(design), base_dir=tmp_path)
    assert again.hull == design.hull
    a = analyze(design)
    assert a.hull.volume_m3 == pytest.approx(REMUS.volume_m3, rel=1e-12)
    np.testing.assert_allclose(a.hull.centroid_m, design.hull.centre_m)
    # Cross flow pushes at the side shadow's centroid, aft of the centre of buoyancy on REMUS's long tail.
    side_x = REMUS.centroid_from_nose_m - REMUS.side_centroid_from_nose_m
    assert a.hull.drag_centres_m[1][0] == pytest.approx(side_x)
    assert side_x < 0.0


@pytest.mark.bem
def test_the_added_mass_equals_a_converged_three_dimensional_solve_of_the_same_body(tmp_path, monkeypatch):
    """The studio's axisymmetric solve against Capytaine in 3-D on the same body, remeshed evenly."""
    pytest.importorskip("capytaine")
    monkeypatch.setenv("AUV_STUDIO_BEM_CACHE", str(tmp_path))
    from studio.geometry.panels import bem_panel_mesh
    from studio.physics.bem import added_mass_bem
    from studio.vehicle.design import Hull
    from studio.vehicle.mesh_added_mass import compute_added_mass

    hull = Hull(
        shape="myring",
        diameter_m=0.191,
        nose_length_m=0.191,
        mid_length_m=0.654,
        tail_length_m=0.541,
        nose_exponent=2.0,
        tail_half_angle_rad=math.radians(25.0),
    )
    studio_value = np.diag(compute_added_mass(hull, 1000.0).matrix)
    fine = myring_mesh(REMUS, sections=128, panel_m=REMUS.length_m / 256)
    levels = []
    for panels in (2000, 4000):
        mesh = bem_panel_mesh(fine, max_panels=panels)
        result = added_mass_bem(
            np.asarray(mesh.vertices),
            np.asarray(mesh.faces),
            rho_kg_m3=1000.0,
            rotation_centre_m=(0.0, 0.0, 0.0),
        )
        levels.append(np.diag(result.matrix))
    coarse, finest = levels
    keep = [0, 1, 2, 4, 5]  # roll is zero for a body of revolution
    # The 3-D solve has converged to within 1 % between its last two levels …
    np.testing.assert_allclose(finest[keep], coarse[keep], rtol=0.01)
    # … and the studio's value is within 2 % of it.
    np.testing.assert_allclose(studio_value[keep], finest[keep], rtol=0.02)


def test_every_export_writes_a_myring_design_and_mujoco_compiles_its_mesh(paper_data, tmp_path) -> None:
    from studio.io.exports.registry import FORMATS, export_files

    a = analyze(loads(_remus_design_yaml(paper_data), base_dir=tmp_path))
    for fmt in FORMATS:
        assert export_files(a, fmt.name).files, fmt.name
    mujoco = pytest.importorskip("mujoco")
    files = dict(export_files(a, "mjcf").files)
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    xml = next(name for name in files if name.endswith(".xml"))
    model = mujoco.MjModel.from_xml_path(str(tmp_path / xml))
    assert model.nmesh == 1  # the hull is its mesh: no primitive has a Myring's shape
