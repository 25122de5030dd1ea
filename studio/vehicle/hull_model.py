"""What depends only on the hull: its mesh, volume, centre of buoyancy, projected areas, added mass and
damping estimates — computed once per hull (and water density), not on every thruster drag."""

from __future__ import annotations

import hashlib
import math
import os
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import trimesh

from studio.geometry import (
    cylinder_mesh,
    cylinder_projected_areas_m2,
    cylinder_volume_m3,
    ellipsoid_mesh,
    ellipsoid_projected_areas_m2,
    ellipsoid_volume_m3,
    load_hull_mesh,
    myring_mesh,
    projected_areas,
)
from studio.physics import damping
from studio.physics.added_mass import (
    cylinder_added_mass,
    cylinder_added_mass_strip,
    cylinder_table,
    cylinder_table_range,
    ellipsoid_added_mass,
)
from studio.physics.bem import INSTALL_HINT, BemAddedMass, bem_available
from studio.physics.memo import ContentMemo, array_key
from studio.physics.rigid_body import skew
from studio.vehicle.design import Hull, LiftDragTable
from studio.vehicle.mesh_added_mass import cached_added_mass

__all__ = [
    "MESH_ESTIMATE_ERROR",
    "AddedMassKind",
    "AddedMassSource",
    "HullModel",
    "hull_model",
    "transform_to_origin",
]

AddedMassKind = Literal["lamb", "bem", "table", "estimate", "given"]
"""Where an added-mass coefficient came from: Lamb's exact ellipsoid, a boundary-element solve of this
hull, the shipped boundary-element table (cylinders), an engineering estimate, or the design itself."""

#: Error of the equivalent-ellipsoid estimate for mesh hulls against converged boundary-element solutions:
#: (lowest, highest) relative error per kind of term, over the hulls measured for issue 12 and the shipped
#: capsule and flat-cylinder meshes (−15 % and −33 % in surge, −2 % and −42 % in pitch/yaw; checked by
#: tests/test_added_mass_provenance.py against the cylinder table).
MESH_ESTIMATE_ERROR = {"surge": (-0.40, -0.15), "sway/heave": (-0.10, +0.10), "pitch/yaw": (-0.44, +0.76)}


@dataclass(frozen=True)
class AddedMassSource:
    """Where one added-mass coefficient came from, in words and as data."""

    kind: AddedMassKind
    text: str
    """One line for the report: the method and its reference."""
    panels: int | None = None
    solver: str | None = None
    elapsed_s: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Return JSON-ready data (``analyze --json``, ``added_mass_source``)."""
        out: dict[str, Any] = {"kind": self.kind, "text": self.text}
        for name in ("panels", "solver", "elapsed_s"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        return out


GIVEN = AddedMassSource("given", "given in the design")

#: Reference speed for the Reynolds number of the default drag estimate (m/s).
DRAG_REFERENCE_SPEED_M_S = 1.0
#: Angles of the default lift/drag tables (deg).
DEFAULT_ALPHA_DEG = tuple(float(a) for a in range(0, 91, 5))


@dataclass(frozen=True)
class HullModel:
    """Hull-only quantities in the body frame. Volumes m³, areas m², lengths m, matrices SI.

    The mesh is already placed at ``Hull.centre_m``. ``added_mass`` is about the body origin.
    """

    hull: Hull
    rho_kg_m3: float
    mesh: trimesh.Trimesh
    volume_m3: float
    centroid_m: np.ndarray
    """Centre of the displaced volume: the hull's centre of buoyancy."""
    extents_m: np.ndarray
    """Bounding-box size along x, y, z."""
    projected_areas_m2: np.ndarray
    """Shadow areas for flow along x, y, z."""
    drag_centres_m: np.ndarray
    """(3, 3): row k is the centroid of the shadow for flow along axis k — the centre of drag."""
    added_mass_centre: np.ndarray
    """(6, 6) about the hull's centroid, where it is diagonal for the parametric shapes."""
    added_mass: np.ndarray
    """(6, 6) the same about the body origin, positive definite (A = −[X_udot ...])."""
    added_mass_source: AddedMassSource
    """Where all six computed coefficients came from (one method per hull)."""
    drag_coefficients: np.ndarray
    """(3,) C_D along x, y, z on ``projected_areas_m2`` (the default estimate)."""
    drag_sources: tuple[str, str, str]
    """The table or formula each of ``drag_coefficients`` came from."""
    quadratic_damping: np.ndarray
    """(6,) default X_u|u| … N_r|r| (≤ 0)."""
    unit_inertia_m2: np.ndarray
    """(3, 3) inertia about the centroid of the hull as a solid of unit mass."""

    @property
    def added_mass_method(self) -> str:
        """The source's text (kept for callers that only show a line)."""
        return self.added_mass_source.text

    @property
    def reference_area_m2(self) -> float:
        """V^(2/3), the area the paper's volumetric coefficients refer to."""
        return self.volume_m3 ** (2.0 / 3.0)

    def default_lift_drag(self, d_quad_surge: float, d_quad_heave: float) -> LiftDragTable:
        """Return C_L(α), C_D(α) on V^(2/3) as the damping model produces them (no table given).

        With F = −[d_u·u|u|, d_w·w|w|] at u = U·cos α, w = U·sin α, drag is −F along the flow and lift
        F along the normal (sin α, −cos α); both scale with U², so the coefficients do not depend on
        speed. This is what the simulator does without a table; it has no separation, hence no stall.
        ``d_quad_*`` are the positive quadratic coefficients −X_u|u| and −Z_w|w|.
        """
        rho, area = float(self.rho_kg_m3), float(self.reference_area_m2)
        d_u, d_w = float(d_quad_surge), float(d_quad_heave)
        # Every drag of a thruster or a component asks it again with the same four numbers (the hull's and
        # its damping's), and building the table costs ~0.1 ms: kept by their bytes (a signed zero is
        # its own key), the table being frozen.
        return _LIFT_DRAG_MEMO.get(
            array_key(np.array([rho, area, d_u, d_w])), lambda: _default_lift_drag(rho, area, d_u, d_w)
        )


#: ``HullModel.default_lift_drag`` per density, reference area and the two quadratic coefficients.
_LIFT_DRAG_MEMO: ContentMemo[LiftDragTable] = ContentMemo(maxsize=64)


def clear_lift_drag_memo() -> None:
    """Forget the default lift/drag tables kept by content (``studio.vehicle.analysis.clear_caches``)."""
    _LIFT_DRAG_MEMO.clear()


def _default_lift_drag(
    rho_kg_m3: float, area_m2: float, d_quad_surge: float, d_quad_heave: float
) -> LiftDragTable:
    """``HullModel.default_lift_drag`` computed afresh."""
    alpha = np.radians(np.array(DEFAULT_ALPHA_DEG))
    c, s = np.cos(alpha), np.sin(alpha)
    fx, fz = -d_quad_surge * c * c, -d_quad_heave * s * s
    q_area = 0.5 * rho_kg_m3 * area_m2
    drag = -(fx * c + fz * s) / q_area
    lift = (fx * s - fz * c) / q_area
    return LiftDragTable(DEFAULT_ALPHA_DEG, tuple(lift.tolist()), tuple(drag.tolist()), None)


def transform_to_origin(matrix_at_point: np.ndarray, point_m: np.ndarray) -> np.ndarray:
    """Move a (6, 6) inertia-like matrix from ``point_m`` to the body origin: Mₒ = Hᵀ·M_c·H.

    H(r) = [[I, S(r)ᵀ], [0, I]] maps origin velocities to velocities at r (Fossen 2021, Eq. 3.42).
    """
    h = np.eye(6)
    h[:3, 3:] = skew(point_m).T
    return h.T @ matrix_at_point @ h


def _shape_mesh(hull: Hull) -> trimesh.Trimesh:
    if hull.semi_axes_m is not None:
        return ellipsoid_mesh(hull.semi_axes_m)
    if hull.shape == "cylinder":
        length_m, diameter_m, ends = hull.cylinder
        return cylinder_mesh(length_m, diameter_m, ends=ends)
    if hull.shape == "myring":
        return myring_mesh(hull.myring)
    path, scale = hull.mesh_file
    return load_hull_mesh(path, scale_m_per_unit=scale, field="hull.file")


def _equivalent_semi_axes(extents: np.ndarray, volume: float) -> tuple[float, float, float]:
    """Semi-axes of the ellipsoid with the mesh's extent ratios and the mesh's volume."""
    ratio = extents / extents.max()
    scale = (volume / (4.0 / 3.0 * math.pi * float(np.prod(ratio)))) ** (1.0 / 3.0)
    a, b, c = (float(r * scale) for r in ratio)
    return (a, b, c)


def _cylinder_added_mass(hull: Hull, rho_kg_m3: float) -> tuple[np.ndarray, AddedMassSource]:
    """Table inside its L/D range, the documented strip-theory estimate outside."""
    rounded = hull.ends == "rounded"
    length, diameter = float(hull.length_m or 0.0), float(hull.diameter_m or 0.0)
    lo, hi = cylinder_table_range(rounded_ends=rounded)
    ratio = length / diameter
    if lo <= ratio <= hi:
        table = cylinder_table()
        return cylinder_added_mass(length, diameter, rounded_ends=rounded, rho_kg_m3=rho_kg_m3), (
            AddedMassSource(
                "table",
                f"boundary-element table for {hull.ends}-ended cylinders at L/D {ratio:.3g} "
                f"({table['solver']}, converged, studio/data/cylinder_added_mass.json)",
                solver=table["solver"],
            )
        )
    return cylinder_added_mass_strip(length, diameter, rounded_ends=rounded, rho_kg_m3=rho_kg_m3), (
        AddedMassSource(
            "estimate",
            f"strip theory + Lamb's spheroid in surge (estimate: L/D {ratio:.3g} is outside the table's "
            f"{lo:g}…{hi:g})",
        )
    )


def _mesh_estimate_source(what: str = "a mesh hull") -> AddedMassSource:
    err = MESH_ESTIMATE_ERROR
    how = (
        "the boundary-element value is computed on load (auv-studio analyze/serve, or "
        "studio.vehicle.mesh_added_mass.compute_added_mass)"
        if bem_available()
        else f"for the boundary-element value: {INSTALL_HINT}"
    )
    return AddedMassSource(
        "estimate",
        f"Lamb's ellipsoid of equal volume and extent ratios (estimate for {what}: "
        f"{err['surge'][0]:+.0%}…{err['surge'][1]:+.0%} in surge, "
        f"{err['pitch/yaw'][0]:+.0%}…{err['pitch/yaw'][1]:+.0%} in pitch/yaw; {how})",
    )


def _drag(
    hull: Hull, extents: np.ndarray, kinematic_viscosity_m2_s: float
) -> tuple[np.ndarray, tuple[str, ...]]:
    """C_D per translation axis on the projected areas, and the source of each."""
    cd = np.empty(3)
    sources: list[str] = []
    if hull.shape in ("cylinder", "myring"):
        if hull.shape == "myring":
            length, diameter = hull.myring.length_m, hull.myring.diameter_m
        else:
            length, diameter = float(hull.length_m or 0.0), float(hull.diameter_m or 0.0)
        ratio = length / diameter
        reynolds = DRAG_REFERENCE_SPEED_M_S * length / kinematic_viscosity_m2_s
        if hull.ends == "flat":
            cd[0] = damping.cylinder_axial_drag_coefficient(ratio)
            sources.append(f"flat-faced cylinder in axial flow at L/D {ratio:.3g} (Hoerner; White Table 7.3)")
        else:
            cd[0] = damping.body_drag_coefficient(ratio, reynolds)
            sources.append(
                f"Hoerner's body of revolution at fineness {ratio:.3g}, ITTC friction at Re {reynolds:.2g} "
                "(sphere blend below 2)"
            )
        cross = damping.cylinder_cross_flow_drag_coefficient(ratio)
        cd[1] = cd[2] = cross
        sources += [f"finite cylinder in cross flow at L/D {ratio:.3g} (Hoerner; White Table 7.2)"] * 2
        return cd, tuple(sources)
    for k in range(3):
        others = [extents[j] for j in range(3) if j != k]
        d = math.sqrt(others[0] * others[1])
        reynolds = DRAG_REFERENCE_SPEED_M_S * extents[k] / kinematic_viscosity_m2_s
        cd[k] = damping.body_drag_coefficient(extents[k] / d, reynolds)
        sources.append(
            f"Hoerner's body of revolution at fineness {extents[k] / d:.3g} along the axis "
            f"(extents; sphere and disc blends below 2), ITTC friction at Re {reynolds:.2g}"
        )
    return cd, tuple(sources)


#: The hull-model cache keeps at most this many hulls and this many bytes of meshes (with trimesh's
#: caches, ~8× the vertex and face arrays): a 66 MB upload once left 1.8 GB held by 32 cached hulls.
CACHE_MAX_HULLS = 32
CACHE_MAX_BYTES = 512 * 2**20

_cache: OrderedDict[tuple, tuple[HullModel, int]] = OrderedDict()
_cache_bytes = 0
_cache_lock = threading.Lock()
_digests: dict[tuple, str] = {}


def _file_digest(path: str) -> str:
    """Return the SHA-256 of a mesh file's content, re-read when its size, time or inode changes."""
    try:
        st = os.stat(path)
    except OSError:
        return "missing"  # load_hull_mesh then raises the DesignError that names the field
    key = (path, st.st_size, st.st_mtime_ns, st.st_ino)
    digest = _digests.get(key)
    if digest is None:
        with open(path, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        if len(_digests) > 256:
            _digests.clear()
        _digests[key] = digest
    return digest


def _model_bytes(model: HullModel) -> int:
    mesh = model.mesh
    return 8 * (np.asarray(mesh.vertices).nbytes + np.asarray(mesh.faces).nbytes) + 4096


def hull_model(hull: Hull, rho_kg_m3: float, kinematic_viscosity_m2_s: float) -> HullModel:
    """Return the hull-only model for ``hull`` in water of the given properties, cached.

    A mesh hull is cached by its file's content, not its path, so a mesh changed on disk is read again;
    the cache is bounded by count and by memory (``CACHE_MAX_HULLS``, ``CACHE_MAX_BYTES``), least
    recently used first out. A mesh hull takes its boundary-element added mass when one is known (this
    process or the disk cache, :mod:`studio.vehicle.mesh_added_mass`) and the equivalent-ellipsoid
    estimate until then; the lookup is a ``stat`` and a dictionary hit, so a result that lands later is
    used by the next call.
    """
    global _cache_bytes
    bem = cached_added_mass(hull, rho_kg_m3) if hull.shape in ("mesh", "myring") else None
    key = (
        hull,
        float(rho_kg_m3),
        float(kinematic_viscosity_m2_s),
        _file_digest(hull.file) if hull.file is not None else None,
        bem,
    )
    with _cache_lock:
        hit = _cache.get(key)
        if hit is not None:
            _cache.move_to_end(key)
            return hit[0]
    model = _build_hull_model(hull, rho_kg_m3, kinematic_viscosity_m2_s, bem)
    size = _model_bytes(model)
    with _cache_lock:
        if key not in _cache:
            _cache[key] = (model, size)
            _cache_bytes += size
        while _cache and (len(_cache) > CACHE_MAX_HULLS or _cache_bytes > CACHE_MAX_BYTES):
            _, (_, dropped) = _cache.popitem(last=False)
            _cache_bytes -= dropped
    return model


def clear_hull_cache() -> None:
    """Forget every cached hull model."""
    global _cache_bytes
    with _cache_lock:
        _cache.clear()
        _cache_bytes = 0


hull_model.cache_clear = clear_hull_cache  # type: ignore[attr-defined]


def _build_hull_model(
    hull: Hull, rho_kg_m3: float, kinematic_viscosity_m2_s: float, bem: BemAddedMass | None
) -> HullModel:
    """Build the hull-only model for ``hull`` in water of the given properties."""
    mesh = _shape_mesh(hull).copy()
    centre = np.asarray(hull.centre_m, dtype=float)
    mesh.apply_translation(centre)
    # A faceted mesh sits inside the true surface (0.2 % less volume at 5k faces), so parametric hulls
    # take their volume and shadow areas from the closed forms; the mesh serves for drawing, ray
    # queries and what has no closed form. Their three symmetry planes put every shadow centroid on
    # the centre, which also spares the ~0.1 s shadow union on every hull edit.
    centres = np.tile(centre, (3, 1))
    if hull.semi_axes_m is not None:
        volume = ellipsoid_volume_m3(hull.semi_axes_m)
        areas = ellipsoid_projected_areas_m2(hull.semi_axes_m)
    elif hull.shape == "cylinder":
        volume = cylinder_volume_m3(*hull.cylinder)
        areas = cylinder_projected_areas_m2(*hull.cylinder)
    elif hull.shape == "myring":
        # Exact integrals of the profile; the side shadow's centroid (where cross flow pushes) is not the
        # volume centroid on a body with a blunt nose and a long tail.
        profile = hull.myring
        volume = profile.volume_m3
        areas = profile.projected_areas_m2()
        side_x = float(profile.body_x_m(profile.side_centroid_from_nose_m))
        centres = centres + np.array([[0.0, 0.0, 0.0], [side_x, 0.0, 0.0], [side_x, 0.0, 0.0]])
    else:
        volume = float(mesh.volume)
        areas, centres = projected_areas(mesh)
    areas = np.asarray(areas, dtype=float)
    centroid = np.asarray(mesh.center_mass, dtype=float) if hull.shape == "mesh" else centre.copy()
    extents = np.asarray(mesh.extents, dtype=float)

    if hull.semi_axes_m is not None:
        a_centre = ellipsoid_added_mass(hull.semi_axes_m, rho_kg_m3)
        source = AddedMassSource("lamb", "Lamb (1932) §§114–115, ellipsoid (exact)")
    elif hull.shape == "cylinder":
        a_centre, source = _cylinder_added_mass(hull, rho_kg_m3)
    elif bem is not None and hull.shape == "myring":
        a_centre = np.array(bem.matrix)
        source = AddedMassSource(
            "bem",
            f"axisymmetric boundary-element solve of this Myring profile ({bem.solver}, {bem.panels} panels, "
            f"{bem.elapsed_s:.1f} s)",
            panels=bem.panels,
            solver=bem.solver,
            elapsed_s=bem.elapsed_s,
        )
    elif bem is not None:
        # Solved about the mesh's own volume centroid, which is where ``centroid`` sits in the body.
        a_centre = np.array(bem.matrix)
        source = AddedMassSource(
            "bem",
            f"boundary-element solve of this mesh ({bem.solver}, {bem.panels} panels, {bem.elapsed_s:.1f} s)",
            panels=bem.panels,
            solver=bem.solver,
            elapsed_s=bem.elapsed_s,
        )
    else:
        a_centre = ellipsoid_added_mass(_equivalent_semi_axes(extents, volume), rho_kg_m3)
        source = _mesh_estimate_source("a Myring hull" if hull.shape == "myring" else "a mesh hull")
    added = transform_to_origin(a_centre, centroid)

    cd, drag_sources = _drag(hull, extents, kinematic_viscosity_m2_s)
    quadratic = np.empty(6)
    quadratic[:3] = damping.translational_quadratic_damping(cd, areas, rho_kg_m3)
    quadratic[3:] = damping.rotational_quadratic_damping(
        mesh.triangles_center - centroid, mesh.face_normals, mesh.area_faces, rho_kg_m3
    )
    unit_inertia = np.asarray(mesh.moment_inertia, dtype=float) / float(mesh.volume)

    for arr in (centroid, extents, areas, centres, a_centre, added, cd, quadratic, unit_inertia):
        arr.setflags(write=False)
    return HullModel(
        hull=hull,
        rho_kg_m3=rho_kg_m3,
        mesh=mesh,
        volume_m3=volume,
        centroid_m=centroid,
        extents_m=extents,
        projected_areas_m2=areas,
        drag_centres_m=centres,
        added_mass_centre=a_centre,
        added_mass=added,
        added_mass_source=source,
        drag_coefficients=cd,
        drag_sources=drag_sources,  # type: ignore[arg-type]
        quadratic_damping=quadratic,
        unit_inertia_m2=unit_inertia,
    )
