"""Tests of studio.geometry.surface against the analytic ellipsoid and sphere the meshes approximate."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.geometry import cylinder_mesh, mesh_queries
from studio.geometry.surface import (
    HullSurface,
    SurfacePoint,
    constrain_direction,
    mirror_y,
    slide,
)
from studio.io.presets import load_preset
from studio.vehicle.analysis import vehicle_hull

SPHERE_RADIUS_M = 0.15
FAST = settings(max_examples=40, deadline=None)


def unit_sphere_sag(mesh: trimesh.Trimesh, semi_axes_m: np.ndarray) -> float:
    """Return how far the mesh dips inside its ellipsoid, as a fraction of the unit sphere.

    The mesh's vertices lie on the ellipsoid, so scaling by 1/semi_axes maps it to a polyhedron inscribed in
    the unit sphere. Each face's plane is then 1 − sag from the centre, and every point of the mesh has
    scaled radius in [1 − sag, 1] (the foot of the perpendicular lies inside the near-equilateral faces).
    """
    scaled = trimesh.Trimesh(mesh.vertices / semi_axes_m, mesh.faces, process=False)
    plane_distance = np.einsum("ij,ij->i", scaled.face_normals, scaled.vertices[scaled.faces[:, 0]])
    return float(1.0 - plane_distance.min())


def analytic_normal(point_m: np.ndarray, semi_axes_m: np.ndarray) -> np.ndarray:
    """Return the outward unit normal of the ellipsoid x²/a² + y²/b² + z²/c² = 1 through ``point_m``."""
    gradient = point_m / semi_axes_m**2
    return gradient / np.linalg.norm(gradient)


def angle_deg(u: np.ndarray, v: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(np.dot(u, v), -1.0, 1.0))))


class Shape:
    """A hull surface together with the analytic ellipsoid its mesh is inscribed in."""

    def __init__(self, mesh: trimesh.Trimesh, semi_axes_m: tuple[float, float, float]) -> None:
        self.surface = HullSurface(mesh)
        self.mesh = mesh
        self.axes = np.asarray(semi_axes_m, dtype=float)
        self.sag = unit_sphere_sag(mesh, self.axes)
        # Facet angle: the largest angle between a face normal and the analytic normal at its vertices.
        corners = mesh.vertices[mesh.faces]
        exact = corners / self.axes**2
        exact /= np.linalg.norm(exact, axis=2, keepdims=True)
        cosines = np.einsum("fkj,fj->fk", exact, mesh.face_normals)
        self.facet_angle_deg = math.degrees(math.acos(float(cosines.min())))

    def scaled_radius(self, point_m: np.ndarray) -> float:
        return float(np.linalg.norm(point_m / self.axes))

    def radial_gap_m(self, point_m: np.ndarray) -> float:
        """Distance along the ray from the centre out to the ellipsoid (≥ the Euclidean distance to it)."""
        rho = self.scaled_radius(point_m)
        return float(np.linalg.norm(point_m)) * (1.0 / rho - 1.0)

    def assert_on_surface(self, point_m: np.ndarray) -> None:
        # On the mesh means inside or on the ellipsoid, by no more than the faceting sag.
        assert 1.0 - self.sag - 1e-9 <= self.scaled_radius(point_m) <= 1.0 + 1e-9
        assert -1e-9 <= self.radial_gap_m(point_m) <= self.axes.max() * self.sag + 1e-9
        assert abs(self.surface.offset_of(point_m)) < 1e-9


@pytest.fixture(scope="module")
def preset():
    return load_preset()


@pytest.fixture(scope="module")
def oval(preset) -> Shape:
    hull = preset.hull
    assert hull.shape == "oval" and tuple(hull.centre_m) == (0.0, 0.0, 0.0)
    return Shape(vehicle_hull(preset).mesh, hull.semi_axes_m)


@pytest.fixture(scope="module")
def sphere() -> Shape:
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    mesh.apply_scale(SPHERE_RADIUS_M)
    return Shape(mesh, (SPHERE_RADIUS_M, SPHERE_RADIUS_M, SPHERE_RADIUS_M))


@pytest.fixture(scope="module", params=["oval", "sphere"])
def shape(request) -> Shape:
    return request.getfixturevalue(request.param)


unit_vectors = (
    st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 3)
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(lambda v: v / np.linalg.norm(v))
)
stand_offs = st.floats(0.0, 0.05)


def test_faceting_errors_are_what_the_meshes_promise(oval: Shape, sphere: Shape) -> None:
    # Sanity of the yardsticks the other tests use: sub-millimetre sag, a few degrees of facet angle.
    assert 0.0 < oval.sag * oval.axes.max() < 5e-4
    assert 0.0 < sphere.sag * SPHERE_RADIUS_M < 1e-3
    assert oval.facet_angle_deg < 8.0 and sphere.facet_angle_deg < 6.0


@FAST
@given(u=unit_vectors, scale=st.floats(0.3, 2.0))
def test_closest_lies_on_surface_with_outward_normals(oval: Shape, sphere: Shape, u, scale) -> None:
    for shape in (oval, sphere):
        query = u * shape.axes * scale
        hit = shape.surface.closest(query)
        assert isinstance(hit, SurfacePoint)
        shape.assert_on_surface(hit.point_m)
        for normal in (hit.normal, hit.smooth_normal):
            assert abs(np.linalg.norm(normal) - 1.0) < 1e-12
            assert np.dot(hit.point_m, normal) > 0.0
        exact = analytic_normal(hit.point_m, shape.axes)
        assert angle_deg(hit.normal, exact) <= shape.facet_angle_deg + 0.5
        assert angle_deg(hit.smooth_normal, exact) <= 1.0
        np.testing.assert_allclose(hit.normal, shape.mesh.face_normals[hit.face])
        # The signed distance is + outside, − inside, and its size is the gap to the surface point.
        assert abs(abs(hit.distance_m) - np.linalg.norm(query - hit.point_m)) < 1e-12
        rho = shape.scaled_radius(query)
        if rho > 1.0 + 1e-6:
            assert hit.distance_m > 0.0
        elif rho < 1.0 - shape.sag - 1e-6:
            assert hit.distance_m < 0.0


def test_closest_on_sphere_known_answer(sphere: Shape) -> None:
    hit = sphere.surface.closest((0.0, 0.0, -1.0))
    assert hit.point_m[2] == pytest.approx(-SPHERE_RADIUS_M, abs=SPHERE_RADIUS_M * sphere.sag + 1e-12)
    assert hit.distance_m == pytest.approx(1.0 - SPHERE_RADIUS_M, abs=SPHERE_RADIUS_M * sphere.sag + 1e-12)
    assert angle_deg(hit.smooth_normal, np.array([0.0, 0.0, -1.0])) < 0.5


@FAST
@given(u=unit_vectors, offset=stand_offs)
def test_snap_holds_the_offset_along_the_normal(shape: Shape, u, offset) -> None:
    snapped = shape.surface.snap(u * shape.axes * 1.3, offset_m=offset)
    shape.assert_on_surface(snapped.surface.point_m)
    np.testing.assert_allclose(snapped.position_m, snapped.surface.point_m + offset * snapped.normal)
    assert shape.surface.offset_of(snapped.position_m) == pytest.approx(offset, abs=1e-9)


@FAST
@given(start=unit_vectors, target=unit_vectors, offset=stand_offs, d=unit_vectors)
def test_slide_preserves_the_stand_off(shape: Shape, start, target, offset, d) -> None:
    position = shape.surface.snap(start * shape.axes, offset_m=offset).position_m
    before = shape.surface.offset_of(position)
    assert before == pytest.approx(offset, abs=1e-9)
    new_position, new_direction = slide(shape.surface, position, d, target * shape.axes * 1.2, mode="normal")
    assert shape.surface.offset_of(new_position) == pytest.approx(before, abs=1e-9)
    under = shape.surface.closest(new_position)
    np.testing.assert_allclose(np.abs(new_direction), np.abs(under.smooth_normal), atol=1e-12)
    # Passing the stand-off measured at drag start gives the same pose.
    again = slide(shape.surface, position, d, target * shape.axes * 1.2, mode="normal", offset_m=before)
    np.testing.assert_allclose(again[0], new_position, atol=1e-15)


def test_slide_keeps_a_top_thruster_pushing_down(oval: Shape) -> None:
    surface = oval.surface
    position = np.array([0.12, 0.0, -0.095])
    down = np.array([0.0, 0.0, 1.0])
    new_position, direction = slide(surface, position, down, (0.05, 0.03, -0.2), mode="normal")
    assert direction[2] > 0.99  # still pushes down (+z), along the inward normal
    assert new_position[2] < 0.0 and new_position[0] == pytest.approx(0.05, abs=0.02)
    assert surface.offset_of(new_position) == pytest.approx(surface.offset_of(position), abs=1e-9)
    _, fixed = slide(surface, position, down, (0.05, 0.03, -0.2), mode="fixed-z")
    np.testing.assert_array_equal(fixed, [0.0, 0.0, 1.0])


@FAST
@given(u=unit_vectors, distance=st.floats(0.05, 3.0))
def test_cast_toward_centre_hits_near_side(shape: Shape, u, distance) -> None:
    origin = u * (shape.axes.max() + distance)
    hit = shape.surface.cast(origin, -origin * 7.0)  # the direction's length must not matter
    assert hit is not None
    shape.assert_on_surface(hit.point_m)
    assert np.dot(hit.point_m, u) > 0.0  # the near side, not the far one
    assert hit.distance_m == pytest.approx(np.linalg.norm(hit.point_m - origin), abs=1e-9)
    assert hit.distance_m > 0.0
    np.testing.assert_allclose(np.cross(hit.point_m, u), 0.0, atol=1e-9)  # on the ray through the centre


def test_cast_known_answer_and_misses(sphere: Shape, oval: Shape) -> None:
    hit = sphere.surface.cast((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0))
    assert hit is not None
    assert hit.point_m[0] == pytest.approx(SPHERE_RADIUS_M, abs=SPHERE_RADIUS_M * sphere.sag + 1e-12)
    assert hit.distance_m == pytest.approx(1.0 - hit.point_m[0])
    for shape in (sphere, oval):
        assert shape.surface.cast((1.0, 0.0, 0.0), (1.0, 0.0, 0.0)) is None  # pointing away
        assert shape.surface.cast((1.0, 0.5, 0.0), (-1.0, 0.0, 0.0)) is None  # passing beside
        assert shape.surface.cast((0.0, 0.0, -1.0), (0.0, 0.3, 1.0)) is None  # passing beside
    inside = oval.surface.cast((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))  # from inside: the bottom, from within
    assert inside is not None and inside.distance_m < 0.0
    assert inside.point_m[2] == pytest.approx(0.1, abs=oval.axes.max() * oval.sag)


def test_bad_inputs_raise(oval: Shape) -> None:
    with pytest.raises(ValueError, match=r"point_m must have shape \(3,\), got shape \(2,\)"):
        oval.surface.closest((0.0, 1.0))
    with pytest.raises(ValueError, match="direction must not be zero-length"):
        oval.surface.cast((1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="offset_m must be finite"):
        oval.surface.snap((1.0, 0.0, 0.0), offset_m=math.nan)
    open_mesh = trimesh.creation.icosphere(subdivisions=1)
    open_mesh.update_faces(np.arange(len(open_mesh.faces)) > 0)
    with pytest.raises(ValueError, match="watertight"):
        HullSurface(open_mesh)
    inverted = trimesh.creation.icosphere(subdivisions=1)
    inverted.invert()
    with pytest.raises(ValueError, match="outward normals"):
        HullSurface(inverted)


def test_flat_cylinder_rims_do_not_tilt_the_side_normals() -> None:
    surface = HullSurface(cylinder_mesh(0.5, 0.2, ends="flat"))
    for x in (-0.2, 0.0, 0.2):
        hit = surface.closest((x, 0.0, 0.15))
        assert abs(hit.smooth_normal[0]) < 1e-9  # without the crease rule the rims would tilt it ~45°
        assert angle_deg(hit.smooth_normal, np.array([0.0, 0.0, 1.0])) < 3.0
    cap = surface.closest((0.3, 0.01, 0.02))
    np.testing.assert_allclose(cap.smooth_normal, [1.0, 0.0, 0.0], atol=1e-9)
    assert cap.distance_m == pytest.approx(0.05)


def test_preset_thrusters_sit_outside_and_snap_nearly_in_place(preset, oval: Shape) -> None:
    for thruster in preset.thrusters:
        position = np.array(thruster.position_m)
        offset = oval.surface.offset_of(position)
        assert 0.004 < offset < 0.036, thruster.name
        # Over a face the snap is a fixed point. Over an edge or vertex the thruster is re-hung along one
        # face's normal, which is within the dihedral angle (≤ 2 facet angles) of the old offset direction.
        snapped = oval.surface.snap(position, offset_m=offset)
        shift = float(np.linalg.norm(snapped.position_m - position))
        assert shift <= 2.0 * offset * math.sin(math.radians(oval.facet_angle_deg)) + 1e-12, thruster.name
        assert oval.surface.offset_of(snapped.position_m) == pytest.approx(offset, abs=1e-9)


def test_results_are_read_only(oval: Shape) -> None:
    hit = oval.surface.closest((0.3, 0.0, 0.0))
    with pytest.raises(ValueError, match="read-only"):
        hit.point_m[0] = 0.0


# --- direction constraints -------------------------------------------------------------------------------


@FAST
@given(d=unit_vectors, n=unit_vectors, length=st.floats(0.01, 100.0))
def test_constrain_direction_modes(d, n, length) -> None:
    along = float(np.dot(d, n))
    free = constrain_direction(d * length, n, "free")
    np.testing.assert_allclose(free, d, atol=1e-12)

    normal = constrain_direction(d * length, n, "normal")
    np.testing.assert_allclose(np.abs(normal), np.abs(n), atol=1e-12)
    if abs(along) > 1e-9:
        assert np.sign(np.dot(normal, n)) == np.sign(along)

    tangent = constrain_direction(d * length, n, "tangent")
    assert abs(np.linalg.norm(tangent) - 1.0) < 1e-12
    assert abs(np.dot(tangent, n)) < 1e-9
    if abs(along) < 0.99:
        projected = d - along * n
        np.testing.assert_allclose(tangent, projected / np.linalg.norm(projected), atol=1e-9)

    for axis, mode in enumerate(("fixed-x", "fixed-y", "fixed-z")):
        fixed = constrain_direction(d * length, n, mode)
        expected = np.zeros(3)
        expected[axis] = 1.0 if d[axis] >= 0.0 else -1.0
        np.testing.assert_array_equal(fixed, expected)


@pytest.mark.parametrize(
    ("direction", "normal", "expected"),
    [
        ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0)),  # top of the hull: the tangent closest to +x
        ((0.0, 0.0, -2.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0)),
        ((0.0, 0.6, 0.8), (0.0, 0.6, 0.8), (1.0, 0.0, 0.0)),  # +x is already tangent to a tilted normal
        ((0.6, 0.0, -0.8), (0.6, 0.0, -0.8), (0.8, 0.0, 0.6)),  # +x projected onto the tangent plane
        ((1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),  # the nose: +x has no tangent part, so +y
    ],
)
def test_tangent_along_normal_falls_back_toward_plus_x(direction, normal, expected) -> None:
    np.testing.assert_allclose(constrain_direction(direction, normal, "tangent"), expected, atol=1e-12)


def test_constrain_direction_known_answers() -> None:
    top = (0.0, 0.0, -1.0)  # outward normal on the top of the hull (z down)
    np.testing.assert_array_equal(constrain_direction((0.0, 0.1, 3.0), top, "normal"), [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(constrain_direction((0.0, 0.1, -3.0), top, "normal"), [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(constrain_direction((0.3, -0.2, 0.0), top, "fixed-y"), [0.0, -1.0, 0.0])
    np.testing.assert_allclose(constrain_direction((3.0, 0.0, 4.0), top, "tangent"), [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="'sideways'"):
        constrain_direction((1.0, 0.0, 0.0), top, "sideways")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="'sideways'"):
        slide(None, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), mode="sideways")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="normal must not be zero-length"):
        constrain_direction((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), "normal")


# --- mirroring -------------------------------------------------------------------------------------------


@FAST
@given(p=st.tuples(*[st.floats(-10.0, 10.0)] * 3), d=unit_vectors)
def test_mirror_y_is_an_involution(p, d) -> None:
    mirrored_p, mirrored_d = mirror_y(p, d)
    np.testing.assert_array_equal(mirrored_p, [p[0], -p[1], p[2]])
    back_p, back_d = mirror_y(mirrored_p, mirrored_d)
    np.testing.assert_array_equal(back_p, p)
    np.testing.assert_array_equal(back_d, d)


def test_mirror_y_pairs_the_preset_thrusters(preset, oval: Shape) -> None:
    by_name = {t.name: t for t in preset.thrusters}
    twin_p, twin_d = mirror_y(by_name["h-front-starboard"].position_m, by_name["h-front-starboard"].direction)
    np.testing.assert_allclose(twin_p, by_name["h-front-port"].position_m)
    np.testing.assert_allclose(twin_d, by_name["h-front-port"].direction)
    # The hull is symmetric, so the twin keeps the stand-off.
    original = oval.surface.offset_of(by_name["h-front-starboard"].position_m)
    assert oval.surface.offset_of(twin_p) == pytest.approx(original, abs=1e-9)


def test_closest_point_is_trimeshs_bit_for_bit(oval: Shape, sphere: Shape) -> None:
    """mesh_queries.closest_point keeps the vertex KD-tree between calls; every point, distance and face
    (the tie between faces sharing a vertex or an edge included) is trimesh's own proximity.closest_point."""
    rng = np.random.default_rng(24)
    cylinder = cylinder_mesh(0.5, 0.2, ends="flat", sections=48)
    for mesh in (oval.mesh, sphere.mesh, cylinder):
        scale = mesh.extents / 2.0
        queries = [
            rng.normal(size=(3, 3)) * scale,  # inside, outside, far
            mesh.vertices[rng.integers(len(mesh.vertices), size=4)] * 1.02,  # over vertices: ties
            mesh.triangles[rng.integers(len(mesh.faces), size=4)][:, :2].mean(axis=1) * 1.05,  # over edges
            mesh.vertices[:1].copy(),  # on a vertex: a tie at distance 0
        ]
        for points in queries:
            mine = mesh_queries.closest_point(mesh, points)
            theirs = trimesh.proximity.closest_point(mesh, points)
            for got, expected in zip(mine, theirs):
                np.testing.assert_array_equal(got, expected)
        assert mesh_queries.closest_point(mesh, np.zeros((0, 3)))[0].shape == (0, 3)
