"""From an optimiser's parameter vector to thruster poses on the hull, and how far they break the constraints.

Positions are parametrised by the direction s from the hull's centre, equal-area in (t, λ):
s = (t, √(1−t²) cos λ, √(1−t²) sin λ), t ∈ [−1, 1], λ ∈ [−π, π] (λ ∈ [−π/2, π/2] keeps y ≥ 0, the
starboard half a mirror pair is placed in; λ = ±π/2 is the centreline plane). The thruster sits where that
ray leaves the hull, moved ``offset_m`` out along the outward normal there. For the parametric hulls
(sphere, oval, saucer, both cylinders) the point and normal are closed-form, so the stand-off is exact;
mesh hulls are ray-cast once onto a (t, λ) grid whose nodes are moved out along their face normals, and
interpolated between, which needs the hull to be star-shaped about its centre (every ray leaves once; the
farthest hit is taken otherwise) and holds the stand-off to a fraction of a millimetre away from sharp
edges. Directions follow the group's :class:`DirectionSet`.

Every constraint is measured in metres of violation (0 when met), so the search can rank infeasible
candidates by how far they are from feasible (Deb's rule as a penalty; Deb 2000, *Comput. Methods Appl.
Mech. Eng.* 186).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from studio.errors import DesignError
from studio.geometry import mesh_queries
from studio.optimize.problem import KeepOut, LayoutProblem, ThrusterGroup
from studio.vehicle.hull_model import HullModel

__all__ = ["Placement", "Slot", "SurfaceMap", "build_slots", "decode", "keep_out_clearance", "violation"]

FloatArray = NDArray[np.float64]

#: Grid of the ray-cast surface map for mesh hulls: t steps × λ steps (3° of λ: the chord between nodes
#: on a 0.3 m radius sags ~0.1 mm; 7 381 rays cast once, ~1.5 s on the rtree intersector).
GRID_T = 61
GRID_LAMBDA = 121


def sphere_direction(t: FloatArray, lam: FloatArray) -> FloatArray:
    """Return the unit vectors (…, 3) with x = t and azimuth λ about x (equal-area in t, λ)."""
    t = np.clip(t, -1.0, 1.0)
    rho = np.sqrt(1.0 - t * t)
    return np.stack([t, rho * np.cos(lam), rho * np.sin(lam)], axis=-1)


def _perpendicular_basis(axis: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return two unit vectors completing ``axis`` (unit) to a right-handed frame, e1 as near +x as possible."""
    ref = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = ref - (ref @ axis) * axis
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


class SurfaceMap:
    """Points held ``offset_m`` off the hull, found by the direction from the hull's centre.

    Parameters
    ----------
    hull : HullModel
        The hull (its mesh is in the body frame).
    offset_m : float
        Stand-off along the outward normal, m.
    """

    def __init__(self, hull: HullModel, offset_m: float, *, frame_m=None) -> None:
        self.offset_m = float(offset_m)
        self.frame_m = None
        shape = hull.hull
        self.centre_m = np.array(shape.centre_m if shape.shape != "mesh" else hull.centroid_m, dtype=float)
        semi = shape.semi_axes_m
        self.semi_axes_m = None if semi is None else np.array(semi, dtype=float)
        self.cylinder = None
        if shape.shape == "cylinder":
            length_m, diameter_m, ends = shape.cylinder
            radius = diameter_m / 2
            straight = length_m / 2 - (radius if ends == "rounded" else 0.0)
            self.cylinder = (radius, straight, ends == "rounded")
        self.grid_positions = self.grid_normals = None
        if frame_m is not None:
            lo, hi = np.array(frame_m[0], dtype=float), np.array(frame_m[1], dtype=float)
            bounds = np.asarray(hull.mesh.bounds, dtype=float)
            if (bounds[0] < lo).any() or (bounds[1] > hi).any():
                raise DesignError(
                    "frame_m",
                    f"must enclose the hull: its bounding box is {bounds[0].round(4).tolist()} "
                    f"… {bounds[1].round(4).tolist()} m",
                )
            self.frame_m = (lo, hi)
            self.centre_m = 0.5 * (lo + hi)
        elif shape.shape in ("mesh", "myring"):  # no closed-form surface point: the ray-cast grid
            self._cast_grid(hull)

    @property
    def exact(self) -> bool:
        """Return True when points come from a closed form, not the interpolated grid of a mesh hull."""
        return self.grid_positions is None

    def _cast_grid(self, hull: HullModel) -> None:
        mesh = hull.mesh
        # Rows uniform in the polar angle from +x (not in t): equal-area rows would be ~15° apart at the nose.
        t = np.cos(np.linspace(math.pi, 0.0, GRID_T))
        lam = np.linspace(-math.pi, math.pi, GRID_LAMBDA)
        dirs = sphere_direction(
            t[:, None] * np.ones_like(lam)[None, :], np.ones_like(t)[:, None] * lam[None, :]
        )
        dirs = dirs.reshape(-1, 3)
        origins = np.repeat(self.centre_m[None, :], len(dirs), axis=0)
        locations, index_ray, index_tri = mesh_queries.ray_hits(mesh, origins, dirs, multiple_hits=True)
        if len(index_ray) == 0:
            raise ValueError("the hull's centre is not inside the hull: no ray from it meets the surface")
        along = np.einsum("ij,ij->i", locations - self.centre_m, dirs[index_ray])
        # The farthest hit per ray: exact for a star-shaped hull, the outer skin otherwise.
        order = np.lexsort((along, index_ray))
        last = np.ones(len(order), dtype=bool)
        last[:-1] = index_ray[order][1:] != index_ray[order][:-1]
        pick = order[last]
        if len(pick) != len(dirs):
            raise ValueError(
                "some rays from the hull's centre miss the surface: the mesh is open or the centre "
                "is outside it, so thrusters cannot be placed on it"
            )
        normals = np.empty((len(dirs), 3))
        normals[index_ray[pick]] = mesh.face_normals[index_tri[pick]]
        positions = np.empty((len(dirs), 3))
        positions[index_ray[pick]] = locations[pick] + self.offset_m * normals[index_ray[pick]]
        self.grid_positions = positions.reshape(GRID_T, GRID_LAMBDA, 3)
        self.grid_normals = normals.reshape(GRID_T, GRID_LAMBDA, 3)

    def place(self, s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return (positions (k, 3), outward unit normals (k, 3)) for unit directions ``s`` (k, 3) from the centre."""
        s = np.atleast_2d(s)
        if self.frame_m is not None:
            return _box_hit(s, self.centre_m, *self.frame_m, self.offset_m)
        if self.semi_axes_m is not None:
            a = self.semi_axes_m
            # The ray c + r s meets x²/a² + y²/b² + z²/c² = 1 at r = 1/|s/a|; the gradient (p/a²) is the normal.
            r = 1.0 / np.sqrt(((s / a) ** 2).sum(axis=1))
            local = s * r[:, None]
            normal = local / (a * a)
            normal /= np.linalg.norm(normal, axis=1)[:, None]
            return self.centre_m + local + self.offset_m * normal, normal
        if self.cylinder is not None:
            local, normal = _cylinder_hit(s, *self.cylinder)
            return self.centre_m + local + self.offset_m * normal, normal
        polar = np.arccos(np.clip(s[:, 0], -1.0, 1.0))
        lam = np.arctan2(s[:, 2], s[:, 1])
        gi = (math.pi - polar) / math.pi * (GRID_T - 1)
        gj = (lam + math.pi) / (2.0 * math.pi) * (GRID_LAMBDA - 1)
        i0 = np.clip(np.floor(gi).astype(int), 0, GRID_T - 2)
        j0 = np.clip(np.floor(gj).astype(int), 0, GRID_LAMBDA - 2)
        fi = (gi - i0)[:, None]
        fj = (gj - j0)[:, None]

        def lerp(grid: FloatArray) -> FloatArray:
            return (
                (1 - fi) * (1 - fj) * grid[i0, j0]
                + fi * (1 - fj) * grid[i0 + 1, j0]
                + (1 - fi) * fj * grid[i0, j0 + 1]
                + fi * fj * grid[i0 + 1, j0 + 1]
            )

        if self.grid_positions is None or self.grid_normals is None:
            raise ValueError("a mesh hull's surface grid is cast on construction; this one has none")
        normal = lerp(self.grid_normals)
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        return lerp(self.grid_positions), normal


def _box_hit(
    s: FloatArray, centre: FloatArray, lo: FloatArray, hi: FloatArray, offset_m: float
) -> tuple[FloatArray, FloatArray]:
    """Return where rays from the box centre along ``s`` leave the box, moved ``offset_m`` out, and the face normals."""
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(s > 0, (hi - centre) / s, np.where(s < 0, (lo - centre) / s, np.inf))
    axis = np.argmin(reach, axis=1)
    r = reach[np.arange(len(s)), axis]
    normal = np.zeros_like(s)
    normal[np.arange(len(s)), axis] = np.sign(s[np.arange(len(s)), axis])
    return centre + s * r[:, None] + offset_m * normal, normal


def _cylinder_hit(
    s: FloatArray, radius: float, straight: float, rounded: bool
) -> tuple[FloatArray, FloatArray]:
    """Return where rays from the centre along ``s`` (k, 3) leave a cylinder along x, and the normals there.

    ``straight`` is the half-length of the straight part; ``rounded`` ends are hemispheres of the cylinder's
    radius centred at x = ±straight (a capsule), flat ends are discs at x = ±straight.
    """
    rho = np.sqrt(s[:, 1] ** 2 + s[:, 2] ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        r_side = np.where(rho > 1e-15, radius / rho, np.inf)
        point = s * r_side[:, None]
    normal = np.zeros_like(s)
    on_side = np.abs(point[:, 0]) <= straight
    normal[on_side, 1:] = point[on_side, 1:] / radius
    ends = ~on_side
    if ends.any():
        se = s[ends]
        sign = np.sign(se[:, 0])
        if rounded:
            # |r s − c|² = R² with c = (±straight, 0, 0): r = s·c + √((s·c)² − |c|² + R²).
            sc = sign * straight * se[:, 0]
            r = sc + np.sqrt(sc * sc - straight * straight + radius * radius)
            p = se * r[:, None]
            n = p.copy()
            n[:, 0] -= sign * straight
            normal[ends] = n / radius
        else:
            r = straight / np.abs(se[:, 0])
            p = se * r[:, None]
            normal[ends, 0] = sign
        point[ends] = p
    return point, normal


@dataclass(frozen=True)
class Slot:
    """One unit of placement: a single thruster, a mirror pair or a centreline thruster of a group."""

    group: int
    kind: str
    """'single', 'pair' or 'centre'."""
    names: tuple[str, ...]
    first: int
    """Index of this slot's first parameter."""
    n_position: int
    n_direction: int


def _direction_parameters(group: ThrusterGroup) -> tuple[list[tuple[float, float]], list[bool]]:
    d = group.directions
    tau = math.pi
    if d.kind == "free":
        return ([(-tau, tau)], [False]) if group.centreline else ([(-1.0, 1.0), (-tau, tau)], [False, False])
    if d.kind in ("tangent", "cone"):
        return [(-tau, tau)], [False]
    if d.kind == "normal":
        return [], []
    axes = _allowed_axes(group)
    return [(0.0, float(len(axes) - 1))], [True]


def _allowed_axes(group: ThrusterGroup) -> np.ndarray:
    axes = np.array(group.directions.axes, dtype=float)
    return axes[np.abs(axes[:, 1]) < 1e-9] if group.centreline else axes


def build_slots(problem: LayoutProblem) -> tuple[tuple[Slot, ...], list[tuple[float, float]], np.ndarray]:
    """Return the placement slots, the parameter bounds and the integrality mask of ``problem``."""
    slots: list[Slot] = []
    bounds: list[tuple[float, float]] = []
    integral: list[bool] = []
    for gi, group in enumerate(problem.groups):
        names = group.names
        dir_bounds, dir_int = _direction_parameters(group)
        if group.symmetric:
            units = [("pair", names[2 * k : 2 * k + 2]) for k in range(group.count // 2)]
            pos_bounds = [(-1.0, 1.0), (-math.pi / 2, math.pi / 2)]
        elif group.centreline:
            units = [("centre", (n,)) for n in names]
            pos_bounds = [(-math.pi, math.pi)]
        else:
            units = [("single", (n,)) for n in names]
            pos_bounds = [(-1.0, 1.0), (-math.pi, math.pi)]
        for kind, unit_names in units:
            slots.append(Slot(gi, kind, tuple(unit_names), len(bounds), len(pos_bounds), len(dir_bounds)))
            bounds += pos_bounds + dir_bounds
            integral += [False] * len(pos_bounds) + dir_int
    return tuple(slots), bounds, np.array(integral, dtype=bool)


@dataclass(frozen=True, eq=False)
class Placement:
    """Where the placed thrusters are: names, positions (k, 3) m, unit directions (k, 3), in slot order."""

    names: tuple[str, ...]
    groups: tuple[int, ...]
    positions_m: FloatArray
    directions: FloatArray


def decode(x: FloatArray, problem: LayoutProblem, slots: tuple[Slot, ...], surface: SurfaceMap) -> Placement:
    """Return the thruster poses that parameter vector ``x`` stands for."""
    x = np.asarray(x, dtype=float)
    starts = np.array([s.first for s in slots])
    centre = np.array([s.kind == "centre" for s in slots])
    # Position directions for every slot at once (the surface map is vectorised).
    s_dir = np.empty((len(slots), 3))
    if (~centre).any():
        idx = starts[~centre]
        s_dir[~centre] = sphere_direction(x[idx], x[idx + 1])
    if centre.any():
        psi = x[starts[centre]]
        s_dir[centre] = np.stack([np.cos(psi), np.zeros_like(psi), np.sin(psi)], axis=1)
    positions, normals = surface.place(s_dir)

    names: list[str] = []
    groups: list[int] = []
    out_p: list[FloatArray] = []
    out_d: list[FloatArray] = []
    flip = np.array([1.0, -1.0, 1.0])
    for k, slot in enumerate(slots):
        group = problem.groups[slot.group]
        d_set = group.directions
        p, n = positions[k], normals[k]
        q = x[slot.first + slot.n_position : slot.first + slot.n_position + slot.n_direction]
        if d_set.kind == "free":
            if slot.kind == "centre":
                direction = np.array([math.cos(q[0]), 0.0, math.sin(q[0])])
            else:
                direction = sphere_direction(q[0], q[1])
        elif d_set.kind == "normal":
            direction = n.copy()
            if slot.kind == "centre":
                direction[1] = 0.0
                direction /= np.linalg.norm(direction)
        elif d_set.kind == "tangent":
            e1, e2 = _perpendicular_basis(n)
            direction = math.cos(q[0]) * e1 + math.sin(q[0]) * e2
        elif d_set.kind == "cone":
            axis = np.array(d_set.axis)
            e1, e2 = _perpendicular_basis(axis)
            theta = math.radians(d_set.angle_deg)
            direction = math.cos(theta) * axis + math.sin(theta) * (math.cos(q[0]) * e1 + math.sin(q[0]) * e2)
        else:
            axes = _allowed_axes(group)
            direction = axes[int(np.clip(round(float(q[0])), 0, len(axes) - 1))].copy()
        names.append(slot.names[0])
        groups.append(slot.group)
        out_p.append(p)
        out_d.append(direction)
        if slot.kind == "pair":
            names.append(slot.names[1])
            groups.append(slot.group)
            out_p.append(p * flip)
            out_d.append(direction * flip)
    return Placement(tuple(names), tuple(groups), np.array(out_p), np.array(out_d))


def keep_out_clearance(zone: KeepOut, positions_m: FloatArray) -> FloatArray:
    """Return each position's signed clearance from ``zone`` (k,), m: + outside, − the depth inside."""
    p = positions_m
    if zone.shape == "sphere":
        return np.linalg.norm(p - np.array(zone.centre_m), axis=1) - zone.radius_m
    lo, hi = np.array(zone.min_m), np.array(zone.max_m)
    depth = np.minimum(p - lo, hi - p).min(axis=1)
    outside = np.linalg.norm(np.maximum(lo - p, 0.0) + np.maximum(p - hi, 0.0), axis=1)
    return np.where(depth > 0, -depth, outside)


def violation(placement: Placement, problem: LayoutProblem, fixed_positions_m: FloatArray) -> float:
    """Return the total constraint violation of ``placement`` in metres (0 when every constraint holds).

    Spacing counts every pair that involves a placed thruster (two fixed thrusters are the designer's
    business); keep-out zones and group boxes apply to the placed thrusters.
    """
    p = placement.positions_m
    total = 0.0
    if problem.min_spacing_m > 0.0:
        allp = np.vstack([p, fixed_positions_m]) if len(fixed_positions_m) else p
        diff = p[:, None, :] - allp[None, :, :]
        dist = np.sqrt((diff * diff).sum(axis=2))
        k = len(p)
        # Placed-placed pairs once (upper triangle), placed-fixed pairs all.
        mask = np.zeros(dist.shape, dtype=bool)
        mask[:, :k] = np.triu(np.ones((k, k), dtype=bool), 1)
        mask[:, k:] = True
        total += float(np.maximum(problem.min_spacing_m - dist[mask], 0.0).sum())
    for zone in problem.keep_out:
        total += float(np.maximum(-keep_out_clearance(zone, p), 0.0).sum())
    for gi, group in enumerate(problem.groups):
        if group.within_m is None:
            continue
        rows = np.array(placement.groups) == gi
        lo, hi = np.array(group.within_m[0]), np.array(group.within_m[1])
        q = p[rows]
        total += float((np.maximum(lo - q, 0.0) + np.maximum(q - hi, 0.0)).sum())
    return total
