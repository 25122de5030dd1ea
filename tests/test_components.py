"""Mass components: the YAML contract, their own inertia and displaced volume in the analysis (closed form,
brute force), and the placement checks (out of the hull, overlapping) on every hull kind."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from studio.errors import DesignError
from studio.findings import of_code
from studio.geometry.mesh_queries import signed_distance
from studio.io.design_yaml import design_from_dict, design_to_dict, dumps, loads
from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze, vehicle_hull
from studio.vehicle.components import outside_depth_m, overlap, own_inertia_kg_m2
from studio.vehicle.design import COMPONENT_KINDS, Component, Design, Hull, PointMass

ROOT = Path(__file__).resolve().parent.parent


def _oval() -> Design:
    return load_preset("paper-oval-hover")


def _with(design: Design, *extra: PointMass, add_mass: bool = True) -> Design:
    spec = design.mass
    added = sum(c.mass_kg for c in extra) if add_mass else 0.0
    return dataclasses.replace(
        design,
        mass=dataclasses.replace(spec, mass_kg=spec.mass_kg + added, components=(*spec.components, *extra)),
    )


# ---------------------------------------------------------------------------------------------- contract
def test_component_is_point_mass_and_old_components_keep_their_defaults() -> None:
    assert Component is PointMass
    c = _oval().mass.components[0]
    assert (c.kind, c.shape, c.size_m, c.volume_m3, c.mount) == ("other", "point", None, None, "internal")
    assert c.displaced_volume_m3 == 0.0
    assert set(COMPONENT_KINDS) == {"battery", "electronics", "payload", "foam", "ballast", "other"}


def test_yaml_round_trip_writes_only_keys_that_differ_from_their_defaults() -> None:
    foam = PointMass(
        "foam",
        0.1,
        (0.0, 0.0, -0.12),
        kind="foam",
        shape="box",
        size_m=(0.1, 0.08, 0.04),
        mount="external",
    )
    can = PointMass("can", 1.0, (0.1, 0.0, 0.0), kind="payload", shape="cylinder", size_m=(0.2, 0.06, 0.06))
    design = _with(_oval(), foam, can)
    data = design_to_dict(design)
    items = data["mass"]["components"]
    assert items[0] == {"name": "battery", "mass_kg": 3.0, "position_m": [0.0, 0.0, 0.05]}
    assert items[2] == {
        "name": "foam",
        "mass_kg": 0.1,
        "position_m": [0.0, 0.0, -0.12],
        "kind": "foam",
        "shape": "box",
        "size_m": [0.1, 0.08, 0.04],
        "mount": "external",
    }
    assert loads(dumps(design)) == design


@pytest.mark.parametrize(
    ("item", "field", "words"),
    [
        (
            "{name: x, mass_kg: 1, position_m: [0, 0, 0], colour: red}",
            "mass.components[2].colour",
            "unknown key",
        ),
        ("{name: x, mass_kg: 1, position_m: [0, 0, 0], kind: lead}", "mass.components[2].kind", "battery"),
        ("{name: x, mass_kg: 1, position_m: [0, 0, 0], shape: sphere}", "mass.components[2].shape", "box"),
        ("{name: x, mass_kg: 1, position_m: [0, 0, 0], shape: box}", "mass.components[2].size_m", "required"),
        (
            "{name: x, mass_kg: 1, position_m: [0, 0, 0], size_m: [0.1, 0.1, 0.1]}",
            "mass.components[2].size_m",
            "point",
        ),
        (
            "{name: x, mass_kg: 1, position_m: [0, 0, 0], shape: cylinder, size_m: [0.2, 0.05, 0.06]}",
            "mass.components[2].size_m",
            "diameters",
        ),
        (
            "{name: x, mass_kg: 1, position_m: [0, 0, 0], shape: box, size_m: [0.1, 0, 0.1]}",
            "mass.components[2].size_m[1]",
            "> 0",
        ),
        (
            "{name: x, mass_kg: 1, position_m: [0, 0, 0], volume_m3: -1}",
            "mass.components[2].volume_m3",
            "≥ 0",
        ),
        (
            "{name: x, mass_kg: 1, position_m: [0, 0, 0], mount: tunnel}",
            "mass.components[2].mount",
            "internal",
        ),
    ],
)
def test_a_bad_component_key_is_refused_naming_the_field(item: str, field: str, words: str) -> None:
    data = design_to_dict(_oval())
    data["mass"]["components"].append(yaml.safe_load(item))
    with pytest.raises(DesignError) as err:
        design_from_dict(data)
    assert err.value.field == field, str(err.value)
    assert words in str(err.value)


# ---------------------------------------------------------------------------------------------- mass
def _brute_inertia(c: PointMass, n: int = 40) -> np.ndarray:
    """Inertia about the centre of a uniform solid, summed over a dense midpoint grid of its volume."""
    assert c.size_m is not None
    a, b, h = c.size_m
    u = (np.arange(n) + 0.5) / n - 0.5
    x, y, z = np.meshgrid(u * a, u * b, u * h, indexing="ij")
    pts = np.column_stack((x.ravel(), y.ravel(), z.ravel()))
    if c.shape == "cylinder":
        pts = pts[pts[:, 1] ** 2 + pts[:, 2] ** 2 <= (b / 2) ** 2]
    dm = c.mass_kg / len(pts)
    r2 = np.einsum("ki,ki->k", pts, pts)
    return dm * (r2.sum() * np.eye(3) - pts.T @ pts)


@pytest.mark.parametrize(
    "comp",
    [
        PointMass("box", 2.0, (0.0, 0.0, 0.0), shape="box", size_m=(0.3, 0.1, 0.05)),
        PointMass("can", 3.0, (0.0, 0.0, 0.0), shape="cylinder", size_m=(0.25, 0.08, 0.08)),
    ],
)
def test_own_inertia_matches_a_brute_force_sum_over_the_solid(comp: PointMass) -> None:
    closed = own_inertia_kg_m2(comp)
    brute = _brute_inertia(comp)
    assert np.allclose(closed, brute, rtol=0.01, atol=1e-7)
    assert np.allclose(closed, np.diag(np.diag(closed)))


def test_a_shaped_component_adds_its_own_inertia_to_the_point_masses_parallel_axis_terms() -> None:
    base = _oval()
    box = PointMass(
        "pod", 1.5, (0.08, 0.02, 0.03), kind="electronics", shape="box", size_m=(0.12, 0.08, 0.06)
    )
    point = dataclasses.replace(box, shape="point", size_m=None)
    as_box, as_point = analyze(_with(base, box)), analyze(_with(base, point))
    # Same mass at the same centre: the CG agrees and the inertias differ by the box's own inertia.
    assert np.allclose(as_box.mass.centre_of_gravity_m, as_point.mass.centre_of_gravity_m)
    a, b, h = box.size_m or (0, 0, 0)
    hand = np.diag([b * b + h * h, a * a + h * h, a * a + b * b]) * 1.5 / 12.0
    assert np.allclose(as_box.mass.inertia_cg_kg_m2 - as_point.mass.inertia_cg_kg_m2, hand, atol=1e-12)


def test_the_cg_counts_a_component_where_it_sits() -> None:
    base = _oval()
    a0 = analyze(base)
    pod = PointMass("pod", 0.5, (0.1, -0.02, 0.04))
    a1 = analyze(_with(base, pod))
    m0 = base.mass.mass_kg
    hand = (m0 * a0.mass.centre_of_gravity_m + 0.5 * np.array(pod.position_m)) / (m0 + 0.5)
    assert np.allclose(a1.mass.centre_of_gravity_m, hand, atol=1e-12)


# ---------------------------------------------------------------------------------------------- buoyancy
def test_an_external_component_displaces_its_volume_at_its_position_and_an_internal_one_nothing() -> None:
    base = _oval()
    a0 = analyze(base)
    size = (0.1, 0.08, 0.04)
    foam = PointMass(
        "foam", 0.1, (-0.05, 0.0, -0.125), kind="foam", shape="box", size_m=size, mount="external"
    )
    a1 = analyze(_with(base, foam))
    v = size[0] * size[1] * size[2]
    assert a1.displaced_volume_m3 == pytest.approx(a0.displaced_volume_m3 + v, rel=1e-12)
    hand_cb = (a0.displaced_volume_m3 * a0.centre_of_buoyancy_m + v * np.array(foam.position_m)) / (
        a0.displaced_volume_m3 + v
    )
    assert np.allclose(a1.centre_of_buoyancy_m, hand_cb, atol=1e-12)
    rho, g = base.water.density_kg_m3, base.water.gravity_m_s2
    assert a1.hydrostatics.net_buoyancy_n - a0.hydrostatics.net_buoyancy_n == pytest.approx(
        rho * g * v - 0.1 * g, rel=1e-9
    )
    # A given volume replaces the shape's; internal, it displaces nothing beyond the hull.
    given = dataclasses.replace(foam, volume_m3=2e-4)
    assert analyze(_with(base, given)).displaced_volume_m3 == pytest.approx(a0.displaced_volume_m3 + 2e-4)
    inside = dataclasses.replace(foam, mount="internal", position_m=(0.0, 0.0, -0.05))
    assert analyze(_with(base, inside)).displaced_volume_m3 == pytest.approx(a0.displaced_volume_m3)


def test_a_cylinder_displaces_pi_r_squared_l() -> None:
    can = PointMass("can", 0.0, (0, 0, 0), shape="cylinder", size_m=(0.3, 0.1, 0.1), mount="external")
    assert can.displaced_volume_m3 == pytest.approx(math.pi * 0.05**2 * 0.3)


# ---------------------------------------------------------------------------------------------- placement
HULLS = {
    "oval": Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2),
    "cylinder": Hull(shape="cylinder", length_m=0.6, diameter_m=0.2, ends="flat"),
    "myring": Hull(
        shape="myring",
        nose_length_m=0.15,
        mid_length_m=0.3,
        tail_length_m=0.15,
        diameter_m=0.2,
        nose_exponent=2.0,
        tail_half_angle_rad=math.radians(25.0),
    ),
    "mesh": Hull(shape="mesh", file=str(ROOT / "meshes" / "cylinder-rounded.stl"), scale_m_per_unit=1.0),
}


@pytest.mark.parametrize(
    "hull",
    [
        *(h for k, h in HULLS.items() if k != "mesh"),
        Hull(shape="cylinder", length_m=0.6, diameter_m=0.2, ends="rounded", centre_m=(0.05, 0.0, 0.01)),
        Hull(shape="saucer", diameter_m=0.5, height_m=0.2),
    ],
    ids=lambda h: h.shape + ("-" + h.ends if h.ends else ""),
)
def test_the_parametric_inside_test_agrees_with_the_hull_mesh(hull: Hull) -> None:
    design = dataclasses.replace(_oval(), hull=hull)
    mesh = vehicle_hull(design).mesh
    lo, hi = mesh.bounds
    rng = np.random.default_rng(7)
    pts = rng.uniform(lo - 0.03, hi + 0.03, size=(4000, 3))
    ours = outside_depth_m(hull, mesh, pts)
    mesh_out = -signed_distance(mesh, pts)
    clear = np.abs(mesh_out) > 0.003  # away from the faceting of the surface
    assert clear.sum() > 3000
    assert np.array_equal(ours[clear] > 0.0, mesh_out[clear] > 0.0)


@pytest.mark.parametrize("kind", sorted(HULLS))
def test_a_component_poking_out_of_any_hull_is_named_and_one_inside_is_not(kind: str) -> None:
    base = dataclasses.replace(_oval(), hull=HULLS[kind])
    # 10 cm tall box centred 5 cm below the axis of a 20 cm hull: its bottom reaches 10 cm down, outside.
    out = PointMass("pod", 0.5, (0.0, 0.0, 0.06), shape="box", size_m=(0.06, 0.06, 0.1))
    inside = PointMass("pod", 0.5, (0.0, 0.0, 0.02), shape="box", size_m=(0.06, 0.06, 0.06))
    found = of_code(analyze(_with(base, out)).warnings, "component-outside-hull")
    assert [f.subject for f in found] == ["pod"], [str(f) for f in found]
    assert "pod" in found[0].text and "pokes out" in found[0].text
    assert 0.008 < found[0].numbers["outside_m"] < 0.02
    assert not of_code(analyze(_with(base, inside)).warnings, "component-outside-hull")


def test_a_point_component_outside_the_hull_is_named() -> None:
    far = PointMass("lost", 0.2, (0.4, 0.0, 0.0))
    found = of_code(analyze(_with(_oval(), far)).warnings, "component-outside-hull")
    assert [f.subject for f in found] == ["lost"]


def test_an_external_component_inside_the_hull_is_named() -> None:
    foam = PointMass(
        "foam", 0.0, (0.0, 0.0, 0.0), kind="foam", shape="box", size_m=(0.02, 0.02, 0.02), mount="external"
    )
    found = of_code(analyze(_with(_oval(), foam)).warnings, "component-outside-hull")
    assert [f.subject for f in found] == ["foam"] and "inside the hull" in found[0].text


def _inside_both(a: PointMass, b: PointMass, n: int = 60) -> bool:
    """Brute force: does a dense grid over the intersection of the two bounding boxes hold a point strictly
    inside both shapes? (The grid spans only the shared box, so it resolves thin overlaps too.)"""

    def inside(c: PointMass, p: np.ndarray) -> np.ndarray:
        assert c.size_m is not None
        d = p - np.asarray(c.position_m)
        half = np.asarray(c.size_m) / 2
        along = np.abs(d[:, 0]) < half[0]
        if c.shape == "box":
            return along & (np.abs(d[:, 1]) < half[1]) & (np.abs(d[:, 2]) < half[2])
        return along & (d[:, 1] ** 2 + d[:, 2] ** 2 < half[1] ** 2)

    assert a.size_m is not None and b.size_m is not None
    lo = np.maximum(
        np.subtract(a.position_m, np.divide(a.size_m, 2)), np.subtract(b.position_m, np.divide(b.size_m, 2))
    )
    hi = np.minimum(
        np.add(a.position_m, np.divide(a.size_m, 2)), np.add(b.position_m, np.divide(b.size_m, 2))
    )
    if np.any(hi <= lo):
        return False
    u = (np.arange(n) + 0.5) / n
    x, y, z = np.meshgrid(*(lo[k] + u * (hi[k] - lo[k]) for k in range(3)), indexing="ij")
    pts = np.column_stack((x.ravel(), y.ravel(), z.ravel()))
    return bool(np.any(inside(a, pts) & inside(b, pts)))


def test_overlap_agrees_with_a_brute_force_search_for_boxes_and_cylinders() -> None:
    rng = np.random.default_rng(20)
    checked = {True: 0, False: 0}
    for _ in range(300):
        shapes = rng.choice(["box", "cylinder"], size=2)
        comps = []
        for k, shape in enumerate(shapes):
            size = rng.uniform(0.02, 0.1, size=3)
            if shape == "cylinder":
                size[2] = size[1]
            pos = rng.uniform(-0.06, 0.06, size=3)
            at = (float(pos[0]), float(pos[1]), float(pos[2]))
            edges = (float(size[0]), float(size[1]), float(size[2]))
            comps.append(PointMass(f"c{k}", 1.0, at, shape=shape, size_m=edges))
        exact = overlap(comps[0], comps[1])
        assert exact == overlap(comps[1], comps[0])
        assert exact == _inside_both(comps[0], comps[1]), comps
        checked[exact] += 1
    assert checked[True] > 30 and checked[False] > 30


def test_overlapping_components_are_named_and_points_never_overlap() -> None:
    a = PointMass("battery-pack", 2.0, (0.0, 0.0, 0.04), shape="box", size_m=(0.1, 0.08, 0.04))
    b = PointMass("pod", 0.5, (0.06, 0.0, 0.04), shape="cylinder", size_m=(0.06, 0.04, 0.04))
    c = PointMass("pin", 0.1, (0.0, 0.0, 0.04))
    found = of_code(analyze(_with(_oval(), a, b, c)).warnings, "components-overlap")
    assert len(found) == 1 and "battery-pack" in found[0].text and "pod" in found[0].text
    apart = dataclasses.replace(b, position_m=(0.09, 0.0, 0.04))
    assert not of_code(analyze(_with(_oval(), a, apart, c)).warnings, "components-overlap")
