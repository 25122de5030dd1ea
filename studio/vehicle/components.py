"""Mass components in the analysis: their mass, centre and own inertia, the water the external ones displace,
and where they sit against the hull and each other.

A component (``studio.vehicle.design.PointMass``) is a point, a uniform box (edges along body x, y, z) or a
uniform cylinder along body x. Its own inertia about its centre is the closed form of the solid (a box of
edges a, b, c: I_xx = m(b² + c²)/12 …; a cylinder of radius R and length L along x: I_xx = mR²/2,
I_yy = I_zz = m(3R² + L²)/12; Meriam & Kraige, Engineering Mechanics: Dynamics, Table D/4); the analysis
moves it to the vehicle's CG by the parallel-axis theorem (Fossen 2021, Eq. 3.37). An external component's
volume adds displacement at its position, as the thruster bodies and an external battery do.

Placement checks: an internal component must lie inside the hull's surface (its box corners, edge and face
midpoints, or its cylinder's end and middle rings, tested against the hull mesh every hull kind builds — the
ellipsoids, the cylinder, the Myring profile and a loaded mesh alike); an external one must not sit inside
the hull (its volume would be counted twice); two shaped components must not overlap (boxes and cylinders
are prisms along x, so the test is exact: their x spans overlap and their y–z sections meet). A point has no
extent and overlaps nothing.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from itertools import combinations

import numpy as np
import trimesh

from studio.errors import position_text
from studio.findings import Finding
from studio.geometry import mesh_queries
from studio.vehicle.design import Battery, Design, Hull, PointMass

__all__ = [
    "PLACEMENT_TOLERANCE_M",
    "DisplacedVolumes",
    "MassPoints",
    "displaced_volumes",
    "mass_points",
    "outside_depth_m",
    "overlap",
    "own_inertia_kg_m2",
    "placement_findings",
    "sample_points_m",
]

#: A component may reach this far past the hull's mesh surface before it counts as poking out: the mesh is
#: a faceted copy of the true surface (the thrusters' mounting tolerance, ``checks.INSIDE_TOLERANCE_M``).
PLACEMENT_TOLERANCE_M = 0.002
#: Two shapes must interpenetrate by more than this to overlap (touching faces do not).
OVERLAP_TOLERANCE_M = 1e-6
#: Points around each ring of a cylinder tested against the hull.
RING_POINTS = 16


def own_inertia_kg_m2(c: PointMass) -> np.ndarray:
    """Return the (3, 3) inertia of ``c`` about its own centre, body axes (kg·m²): 0 for a point.

    Uniform box of edges (a, b, c): diag(m(b² + c²), m(a² + c²), m(a² + b²))/12; uniform cylinder along x of
    length L and radius R: diag(mR²/2, m(3R² + L²)/12, m(3R² + L²)/12).
    """
    if c.size_m is None or c.shape == "point":
        return np.zeros((3, 3))
    a, b, h = (float(v) for v in c.size_m)
    m = c.mass_kg
    if c.shape == "box":
        return np.diag([m * (b * b + h * h), m * (a * a + h * h), m * (a * a + b * b)]) / 12.0
    radius = b / 2.0
    side = m * (3.0 * radius * radius + a * a) / 12.0
    return np.diag([m * radius * radius / 2.0, side, side])


@dataclass(frozen=True)
class MassPoints:
    """The carried masses the analysis adds to the hull: thrusters, components and the battery.

    ``mass_kg`` (n,), ``position_m`` (n, 3) their centres; ``own_inertia_kg_m2`` (3, 3) the sum of their
    inertias about their own centres (the parallel-axis terms are the analysis's)."""

    mass_kg: np.ndarray
    position_m: np.ndarray
    own_inertia_kg_m2: np.ndarray


def mass_points(design: Design) -> MassPoints:
    """Return the thrusters', the components' and the battery's masses, centres and own inertia."""
    battery = design.electrical.battery
    components = design.mass.components
    masses = [t.mass_kg for t in design.thrusters] + [c.mass_kg for c in components]
    positions = [t.position_m for t in design.thrusters] + [c.position_m for c in components]
    if battery is not None:
        masses.append(battery.mass_kg)
        positions.append(battery.position_m)
    own = np.zeros((3, 3))
    for c in components:
        if c.shape != "point":
            own = own + own_inertia_kg_m2(c)
    return MassPoints(np.asarray(masses, dtype=float), np.asarray(positions, dtype=float).reshape(-1, 3), own)


@dataclass(frozen=True)
class DisplacedVolumes:
    """The water displaced beyond the hull's: thruster bodies, an external battery, external components.

    ``volume_m3`` (n,) and where each acts, ``position_m`` (n, 3)."""

    volume_m3: np.ndarray
    position_m: np.ndarray


def displaced_volumes(design: Design) -> DisplacedVolumes:
    """Return every volume the design displaces outside its hull, each at its centre."""
    volumes = [t.volume_m3 for t in design.thrusters]
    positions = [t.position_m for t in design.thrusters]
    battery = design.electrical.battery
    if battery is not None and battery.mount == "external":
        volumes.append(battery.volume_m3)
        positions.append(battery.position_m)
    for c in design.mass.components:
        if c.mount == "external":
            volumes.append(c.displaced_volume_m3)
            positions.append(c.position_m)
    return DisplacedVolumes(
        np.asarray(volumes, dtype=float), np.asarray(positions, dtype=float).reshape(-1, 3)
    )


def sample_points_m(c: PointMass | Battery) -> np.ndarray:
    """Return the points of ``c`` tested against the hull (k, 3): its centre for a point (and a battery);
    a box's 8 corners, 12 edge midpoints and 6 face centres; a cylinder's two end rings and its middle ring
    of ``RING_POINTS`` each, and its two end centres."""
    centre = np.asarray(c.position_m, dtype=float)
    if isinstance(c, Battery) or c.size_m is None or c.shape == "point":
        return centre.reshape(1, 3)
    half = np.asarray(c.size_m, dtype=float) / 2.0
    if c.shape == "box":
        steps = np.array([-1.0, 0.0, 1.0])
        grid = np.array(np.meshgrid(steps, steps, steps, indexing="ij")).reshape(3, -1).T
        grid = grid[np.any(grid != 0.0, axis=1)]
        return centre + grid * half
    angles = np.linspace(0.0, 2.0 * math.pi, RING_POINTS, endpoint=False)
    ring = np.column_stack((np.zeros(RING_POINTS), half[1] * np.cos(angles), half[1] * np.sin(angles)))
    rings = [ring + (x, 0.0, 0.0) for x in (-half[0], 0.0, half[0])]
    ends = np.array([[-half[0], 0.0, 0.0], [half[0], 0.0, 0.0]])
    return centre + np.vstack([*rings, ends])


def outside_depth_m(hull: Hull, mesh: trimesh.Trimesh, points_m: np.ndarray) -> np.ndarray:
    """Return how far each point lies outside the hull (m; ≤ 0 inside).

    The parametric hulls answer from their own geometry, exactly or as a close bound, with no mesh query
    (a component drag re-asks on every frame): an ellipsoid (oval, sphere, saucer) by the radial distance
    |p|·(1 − 1/q), q² = Σ(p_i/a_i)²; a cylinder by its exact signed distance (flat ends) or a capsule's
    (rounded); a Myring hull by r − R(s), its profile radius at the station. A mesh hull (``mesh``, placed
    at ``Hull.centre_m``) by trimesh's signed distance.
    """
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    if hull.shape == "mesh":
        return -mesh_queries.signed_distance(mesh, pts)
    p = pts - np.asarray(hull.centre_m, dtype=float)
    r = np.hypot(p[:, 1], p[:, 2])
    semi = hull.semi_axes_m
    if semi is not None:
        q = np.sqrt(((p / np.asarray(semi, dtype=float)) ** 2).sum(axis=1))
        norm = np.linalg.norm(p, axis=1)
        safe = np.where(q > 0.0, q, 1.0)
        return np.where(q > 0.0, norm * (1.0 - 1.0 / safe), -min(semi))
    if hull.shape == "cylinder":
        length, diameter, ends = hull.cylinder
        radius = diameter / 2.0
        if ends == "rounded":
            half = length / 2.0 - radius
            return np.hypot(np.maximum(np.abs(p[:, 0]) - half, 0.0), r) - radius
        dx = np.abs(p[:, 0]) - length / 2.0
        dr = r - radius
        outside = np.hypot(np.maximum(dx, 0.0), np.maximum(dr, 0.0))
        return np.where((dx > 0.0) | (dr > 0.0), outside, np.maximum(dx, dr))
    shape = hull.myring
    s = shape.centroid_from_nose_m - p[:, 0]
    beyond = np.maximum(np.maximum(-s, s - shape.length_m), 0.0)
    radial = r - shape.radius_m(np.clip(s, 0.0, shape.length_m))
    return np.where(beyond > 0.0, np.hypot(beyond, np.maximum(r, 0.0)), radial)


def _box_yz(c: PointMass) -> tuple[float, float, float, float]:
    assert c.size_m is not None
    y, z = c.position_m[1], c.position_m[2]
    return y - c.size_m[1] / 2, y + c.size_m[1] / 2, z - c.size_m[2] / 2, z + c.size_m[2] / 2


def overlap(a: PointMass, b: PointMass) -> bool:
    """Return whether two components' shapes interpenetrate (a point overlaps nothing).

    Both shapes are prisms along body x (boxes axis-aligned, cylinders along x), so they overlap exactly when
    their x spans overlap and their y–z sections (rectangles, discs) do."""
    if a.size_m is None or b.size_m is None or a.shape == "point" or b.shape == "point":
        return False
    tol = OVERLAP_TOLERANCE_M
    ax, bx = a.position_m[0], b.position_m[0]
    if abs(ax - bx) >= (a.size_m[0] + b.size_m[0]) / 2 - tol:
        return False
    if a.shape == "box" and b.shape == "box":
        return all(
            abs(a.position_m[k] - b.position_m[k]) < (a.size_m[k] + b.size_m[k]) / 2 - tol for k in (1, 2)
        )
    if a.shape == "cylinder" and b.shape == "cylinder":
        gap = math.hypot(a.position_m[1] - b.position_m[1], a.position_m[2] - b.position_m[2])
        return gap < (a.size_m[1] + b.size_m[1]) / 2 - tol
    box, cyl = (a, b) if a.shape == "box" else (b, a)
    assert cyl.size_m is not None
    y0, y1, z0, z1 = _box_yz(box)
    cy, cz = cyl.position_m[1], cyl.position_m[2]
    # The disc meets the rectangle when the rectangle's closest point to the disc's centre is within R.
    dy = cy - min(max(cy, y0), y1)
    dz = cz - min(max(cz, z0), z1)
    return math.hypot(dy, dz) < cyl.size_m[1] / 2 - tol


_CACHE_LOCK = threading.Lock()
_CACHE: OrderedDict[tuple, tuple[trimesh.Trimesh, tuple[Finding, ...]]] = OrderedDict()
_CACHE_SIZE = 256


def placement_findings(design: Design, mesh: trimesh.Trimesh) -> tuple[Finding, ...]:
    """Return a warning per component that pokes out of the hull (internal), sits inside it (external) or
    overlaps another, naming it; the battery counts as a point component. Cached per hull and components,
    so a drag of a thruster asks nothing again."""
    battery = design.electrical.battery
    key = (id(mesh), design.hull, design.mass.components, battery)
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
        if hit is not None and hit[0] is mesh:
            _CACHE.move_to_end(key)
            return hit[1]
    found = _placement_findings(design.mass.components, battery, design.hull, mesh)
    with _CACHE_LOCK:
        _CACHE[key] = (mesh, found)  # the mesh is kept so its id is not reused while the entry lives
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return found


def _placement_findings(
    components: tuple[PointMass, ...], battery: Battery | None, hull: Hull, mesh: trimesh.Trimesh
) -> tuple[Finding, ...]:
    placed: list[PointMass | Battery] = [*components, *(() if battery is None else (battery,))]
    out: list[Finding] = []
    if placed:
        samples = [sample_points_m(c) for c in placed]
        centres = np.array([c.position_m for c in placed], dtype=float)
        depth = outside_depth_m(hull, mesh, np.vstack([*samples, centres]))
        centre_depth = depth[len(depth) - len(placed) :]
        start = 0
        for c, pts, at_centre in zip(placed, samples, centre_depth):
            worst = float(depth[start : start + len(pts)].max())
            start += len(pts)
            what = "battery" if isinstance(c, Battery) else "component"
            if c.mount == "internal" and worst > PLACEMENT_TOLERANCE_M:
                out.append(
                    Finding(
                        "component-outside-hull",
                        "warning",
                        f"{what} {c.name!r} at {position_text(c.position_m)} pokes out of the hull by "
                        f"{worst * 1e3:.1f} mm; an internal {what} lies inside the hull (move it in, make it "
                        "smaller or mount it external)",
                        {"outside_m": worst},
                        subject=c.name,
                    )
                )
            elif c.mount == "external" and at_centre < -PLACEMENT_TOLERANCE_M:
                out.append(
                    Finding(
                        "component-outside-hull",
                        "warning",
                        f"external {what} {c.name!r} at {position_text(c.position_m)} has its centre "
                        f"{-at_centre * 1e3:.1f} mm inside the hull, whose volume already counts there: mount "
                        "it internal or move it out",
                        {"inside_m": float(-at_centre)},
                        subject=c.name,
                    )
                )
    for a, b in combinations(components, 2):
        if overlap(a, b):
            out.append(
                Finding(
                    "components-overlap",
                    "warning",
                    f"components {a.name!r} and {b.name!r} overlap: they cannot both sit where they are",
                    subject=a.name,
                )
            )
    return tuple(out)
