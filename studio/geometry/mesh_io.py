"""Load a hull mesh from a file or uploaded bytes and check it is fit for mass properties.

Volume, buoyancy, centre of buoyancy and inertia all come from the divergence theorem over the hull's
triangles, which is only valid for one closed, consistently wound, outward-facing surface. This module
is the gate: whatever passes :func:`load_hull_mesh` or :func:`mesh_from_bytes` can be trusted by
:mod:`studio.geometry.mass_properties` and :mod:`studio.geometry.projected`; whatever cannot raises
:class:`~studio.errors.DesignError` saying why and what to do.

Vertices are taken as body coordinates (x forward, y starboard, z down) after scaling; no axis
convention of the file format (glTF's y-up, for instance) is applied.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import trimesh

from studio.errors import DesignError

SUPPORTED_FILE_TYPES: tuple[str, ...] = ("stl", "obj", "glb", "ply")

# A hull whose enclosed volume is below this fraction of its largest extent cubed is a sheet or a
# self-cancelling surface, not a solid; a 1 m × 1 m × 1 mm plate is still 1e-3, far above it.
_MIN_VOLUME_FRACTION = 1e-6


def load_hull_mesh(path: str | Path, *, scale_m_per_unit: float, field: str) -> trimesh.Trimesh:
    """Load a hull mesh file, scale it to metres and check it is one closed solid.

    Parameters
    ----------
    path : str or Path
        An STL, OBJ, GLB or PLY file; the type is taken from the extension.
    scale_m_per_unit : float
        Metres per file unit: 1.0 for a file in metres, 0.001 for millimetres.
    field : str
        Dotted design field path (``"hull.file"``) that starts every error message.

    Returns
    -------
    trimesh.Trimesh
        One watertight body with outward normals and positive volume, vertices in metres;
        degenerate faces removed, and ``metadata["degenerate_faces_removed"]`` counting them.

    Raises
    ------
    DesignError
        If the file is missing, unreadable, of an unsupported type, or the mesh is not one closed solid.
    """
    scale = _require_scale(scale_m_per_unit, field)
    file_path = Path(path)
    file_type = _require_file_type(file_path.suffix, field, source=f"'{file_path.name}'")
    if not file_path.exists():
        raise DesignError(field, f"hull mesh file '{file_path}' does not exist; check the path and spelling")
    if not file_path.is_file():
        raise DesignError(field, f"'{file_path}' is not a file; give the path of the hull mesh file itself")
    try:
        data = file_path.read_bytes()
    except OSError as exc:
        raise DesignError(
            field, f"hull mesh file '{file_path}' cannot be read ({exc}); check its permissions"
        ) from exc
    return _checked_mesh(data, file_type, scale, field, source=f"'{file_path.name}'")


def mesh_from_bytes(data: bytes, *, file_type: str, scale_m_per_unit: float, field: str) -> trimesh.Trimesh:
    """Parse an uploaded hull mesh, scale it to metres and check it is one closed solid.

    Parameters
    ----------
    data : bytes
        The file's contents, as a browser upload delivers them.
    file_type : str
        ``"stl"``, ``"obj"``, ``"glb"`` or ``"ply"`` (case and a leading dot are ignored).
    scale_m_per_unit : float
        Metres per file unit: 1.0 for a file in metres, 0.001 for millimetres.
    field : str
        Dotted design field path (``"hull.file"``) that starts every error message.

    Returns
    -------
    trimesh.Trimesh
        The same checked mesh as :func:`load_hull_mesh` returns.

    Raises
    ------
    DesignError
        If the type is unsupported or the data is not one closed solid.
    """
    scale = _require_scale(scale_m_per_unit, field)
    kind = _require_file_type(file_type, field, source="the uploaded file")
    return _checked_mesh(bytes(data), kind, scale, field, source=f"the uploaded {kind.upper()} file")


def _require_scale(scale_m_per_unit: float, field: str) -> float:
    """Return the scale as a float, or raise if it is not positive and finite."""
    try:
        scale = float(scale_m_per_unit)
    except (TypeError, ValueError):
        scale = math.nan
    if not (math.isfinite(scale) and scale > 0.0):
        raise DesignError(
            field,
            f"scale_m_per_unit must be a positive finite number of metres per file unit "
            f"(1.0 for metres, 0.001 for millimetres), got {scale_m_per_unit!r}",
        )
    return scale


def _require_file_type(file_type: str, field: str, *, source: str) -> str:
    """Return the normalised file type, or raise listing the supported ones."""
    kind = file_type.lower().lstrip(".")
    if kind not in SUPPORTED_FILE_TYPES:
        shown = f"'.{kind}'" if kind else "no extension"
        raise DesignError(
            field,
            f"{source} has {shown}, which is not a supported mesh type; "
            f"export the hull as one of {', '.join('.' + t for t in SUPPORTED_FILE_TYPES)}",
        )
    return kind


def _checked_mesh(data: bytes, file_type: str, scale: float, field: str, *, source: str) -> trimesh.Trimesh:
    """Parse, scale, clean and check a mesh; the one path both public loaders share."""
    mesh = _parse(data, file_type, field, source=source)
    mesh = _scaled_and_merged(mesh, scale, field, source=source)
    mesh = _without_degenerate_faces(mesh)
    _require_closed(mesh, field, source=source)
    _require_one_body(mesh, field, source=source)
    _orient_outward(mesh, field, source=source)
    _require_volume(mesh, field, source=source)
    return mesh


def _parse(data: bytes, file_type: str, field: str, *, source: str) -> trimesh.Trimesh:
    """Parse bytes into one mesh, baking scene transforms and concatenating every triangle geometry."""
    if not data:
        raise DesignError(field, f"{source} is empty (0 bytes); export the hull again")
    try:
        # load_scene gives one code path for single meshes and for GLB scenes with node transforms.
        scene = trimesh.load_scene(io.BytesIO(data), file_type=file_type)
        meshes = [g for g in scene.dump() if isinstance(g, trimesh.Trimesh) and len(g.faces) > 0]
    except Exception as exc:
        # The format parsers raise anything from ValueError to struct.error on damaged data, and every
        # one of them means the same thing to the designer: this file cannot be read.
        raise DesignError(
            field,
            f"{source} could not be read as {file_type.upper()} ({type(exc).__name__}: {exc}); "
            f"check the file type and export the hull again",
        ) from exc
    if not meshes:
        # trimesh returns an empty scene rather than raising for garbage STL and OBJ data.
        raise DesignError(
            field,
            f"{source} contains no triangles (it may be damaged, a point cloud or not really "
            f"{file_type.upper()}); export the hull as a closed triangle mesh",
        )
    return trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0]


def _scaled_and_merged(mesh: trimesh.Trimesh, scale: float, field: str, *, source: str) -> trimesh.Trimesh:
    """Return a geometry-only copy in metres with coincident vertices merged by position alone."""
    vertices = np.asarray(mesh.vertices, dtype=np.float64) * scale
    if not np.isfinite(vertices).all():
        raise DesignError(
            field, f"{source} has vertices that are NaN or infinite; repair it in your CAD tool"
        )
    # Visuals are dropped on purpose: trimesh keeps vertices apart at UV and normal seams, which would
    # leave an OBJ with texture coordinates looking open; STL triangle soup also needs this merge.
    clean = trimesh.Trimesh(vertices=vertices, faces=np.asarray(mesh.faces), process=False)
    clean.merge_vertices()
    return clean


def _without_degenerate_faces(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Remove zero-area faces, unless removing them opens a mesh that was closed with them."""
    keep = mesh.nondegenerate_faces()
    removed = int((~keep).sum())
    if removed:
        trimmed = mesh.copy()
        trimmed.update_faces(keep)
        trimmed.remove_unreferenced_vertices()
        # A sliver with three collinear vertices can be what closes a T-junction; it adds nothing to
        # volume or inertia, so keeping it is harmless while removing it would open the surface.
        if trimmed.is_watertight or not mesh.is_watertight:
            mesh = trimmed
        else:
            removed = 0
    mesh.metadata["degenerate_faces_removed"] = removed
    return mesh


def _require_closed(mesh: trimesh.Trimesh, field: str, *, source: str) -> None:
    """Raise, counting boundary and non-manifold edges, unless every edge joins exactly two faces."""
    if len(mesh.faces) == 0:
        raise DesignError(field, f"{source} has only degenerate (zero-area) faces; export the hull again")
    if mesh.is_watertight:
        return
    _, uses = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
    boundary = int((uses == 1).sum())
    non_manifold = int((uses > 2).sum())
    raise DesignError(
        field,
        f"{source} is not watertight: {boundary} boundary edges (holes) and {non_manifold} non-manifold "
        f"edges (shared by more than two faces). The volume, buoyancy and inertia of an open mesh are "
        f"meaningless; close the holes (export the hull as a closed solid) and load it again",
    )


def _require_one_body(mesh: trimesh.Trimesh, field: str, *, source: str) -> None:
    """Raise, giving the count, if the mesh falls apart into more than one connected body."""
    bodies = int(mesh.body_count)
    if bodies != 1:
        raise DesignError(
            field,
            f"{source} has {bodies} separate bodies, but a hull must be one closed body; join them into one "
            f"solid (boolean union) or delete the loose parts before exporting",
        )


def _orient_outward(mesh: trimesh.Trimesh, field: str, *, source: str) -> None:
    """Make the winding consistent and the normals point outward, in place, or raise if impossible."""
    if mesh.is_winding_consistent and _volume_m3(mesh) > 0.0:
        return
    # Inverted or partly flipped faces are a common exporter slip, not a design error: repair them.
    mesh.fix_normals(multibody=False)
    if not mesh.is_winding_consistent:
        raise DesignError(
            field,
            f"{source} has face winding that cannot be made consistent (the surface is not orientable "
            f"or intersects itself); repair the mesh in your CAD tool",
        )


def _require_volume(mesh: trimesh.Trimesh, field: str, *, source: str) -> None:
    """Raise unless the closed, outward-wound mesh encloses a positive volume."""
    size_m = float(mesh.extents.max())
    volume_m3 = _volume_m3(mesh)
    if not volume_m3 > _MIN_VOLUME_FRACTION * size_m**3:
        raise DesignError(
            field,
            f"{source} encloses no volume ({volume_m3:.3g} m³ for a {size_m:.3g} m part); it is a flat sheet "
            f"or intersects itself, so export the hull as a solid",
        )


def _volume_m3(mesh: trimesh.Trimesh) -> float:
    """Return the enclosed volume without the divide-by-zero warning trimesh emits for a flat sheet."""
    # trimesh computes the centre of mass alongside the volume, dividing by a volume that may be zero.
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(mesh.volume)
