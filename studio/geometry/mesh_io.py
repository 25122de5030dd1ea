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

import hashlib
import io
import math
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np
import trimesh

from studio.errors import DesignError, shown

SUPPORTED_FILE_TYPES: tuple[str, ...] = ("stl", "obj", "glb", "ply", "step", "stp")
#: CAD exchange formats a designer may try that the studio does not read, and what to do instead.
_CAD_ONLY = (
    "iges",
    "igs",
    "sat",
    "sab",
    "x_t",
    "x_b",
    "3dm",
    "sldprt",
    "ipt",
    "catpart",
    "prt",
    "f3d",
    "dwg",
    "dxf",
)
#: STEP (ISO 10303) files name their own length unit; OpenCASCADE (through cascadio) tessellates them in
#: metres, so their scale is 1 and any other is a slip.
_STEP_TYPES = ("step", "stp")
CAD_EXTRA_HINT = 'reading STEP files needs the optional cad extra: pip install "auv-studio[cad]"'
#: OpenCASCADE tessellates a STEP file at about 5 s per MiB of faceted B-rep on this 2-core machine (a
#: curved CAD hull is far smaller than the triangles it becomes); 8 MiB bounds an upload to well under a
#: minute. The tessellated meshes of the last few files are kept, so a reload does not tessellate again.
MAX_STEP_BYTES = 8 * 2**20
_STEP_MEMO_SIZE = 8
_step_memo: OrderedDict[str, trimesh.Trimesh] = OrderedDict()
_step_memo_lock = threading.Lock()


#: Limits on a hull mesh, checked before the mesh is built (so a small file cannot expand to gigabytes):
#: file size, triangles after every instance is placed, and placed instances of a GLB scene. A hull
#: needs a few thousand triangles; 300 000 is a detailed CAD export.
MAX_MESH_BYTES = 64 * 2**20
MAX_MESH_FACES = 300_000
MAX_MESH_INSTANCES = 256

# A hull whose enclosed volume is below this fraction of its largest extent cubed is a sheet or a
# self-cancelling surface, not a solid; a 1 m × 1 m × 1 mm plate is still 1e-3, far above it.
_MIN_VOLUME_FRACTION = 1e-6


def load_hull_mesh(path: str | Path, *, scale_m_per_unit: float, field: str) -> trimesh.Trimesh:
    """Load a hull mesh file, scale it to metres and check it is one closed solid.

    Parameters
    ----------
    path : str or Path
        An STL, OBJ, GLB, PLY or STEP file; the type is taken from the extension.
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
        ``"stl"``, ``"obj"``, ``"glb"``, ``"ply"``, ``"step"`` or ``"stp"`` (case and a leading dot are ignored).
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
            f"(1.0 for metres, 0.001 for millimetres), got {shown(scale_m_per_unit)}",
        )
    return scale


def _require_file_type(file_type: str, field: str, *, source: str) -> str:
    """Return the normalised file type, or raise listing the supported ones."""
    kind = file_type.lower().lstrip(".")
    if kind in _CAD_ONLY:
        raise DesignError(
            field,
            f"{source} is a '.{kind}' CAD file, which the studio does not read: export the hull from your CAD "
            "tool as STEP (.step, .stp) or as a closed STL mesh",
        )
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
    if len(data) > MAX_MESH_BYTES:
        raise DesignError(
            field,
            f"{source} is {len(data) / 2**20:.1f} MiB; a hull mesh may be at most {MAX_MESH_BYTES / 2**20:.0f} MiB "
            "— simplify it (a hull needs a few thousand triangles)",
        )
    if file_type in _STEP_TYPES:
        _require_step_reader(field)
        if scale != 1.0:
            raise DesignError(
                field,
                f"{source} is a STEP file, which states its own length unit (the studio reads it in metres): "
                f"scale_m_per_unit must be 1.0, got {shown(scale)}",
            )
        if len(data) > MAX_STEP_BYTES:
            raise DesignError(
                field,
                f"{source} is {len(data) / 2**20:.1f} MiB; a STEP hull may be at most "
                f"{MAX_STEP_BYTES / 2**20:.0f} MiB (tessellating it takes seconds per MiB) — simplify it, "
                "or export a closed STL",
            )
        mesh = _step_mesh(data, field, source=source)
    else:
        mesh = _parse(data, file_type, field, source=source)
    mesh = _scaled_and_merged(mesh, scale, field, source=source)
    mesh = _without_degenerate_faces(mesh)
    _require_closed(mesh, field, source=source)
    _require_one_body(mesh, field, source=source)
    _orient_outward(mesh, field, source=source)
    _require_volume(mesh, field, source=source)
    _require_no_overlap(mesh, field, source=source)
    return mesh


def _require_step_reader(field: str) -> None:
    """Raise saying how to get it unless cascadio (OpenCASCADE's STEP reader for trimesh) is installed."""
    import importlib.util

    if importlib.util.find_spec("cascadio") is None:
        raise DesignError(field, CAD_EXTRA_HINT)


def _step_mesh(data: bytes, field: str, *, source: str) -> trimesh.Trimesh:
    """Tessellate a STEP file (or take the mesh of the same bytes tessellated lately)."""
    digest = hashlib.sha256(data).hexdigest()
    with _step_memo_lock:
        known = _step_memo.get(digest)
        if known is not None:
            _step_memo.move_to_end(digest)
            return known.copy()
    mesh = _parse(data, "step", field, source=source)
    with _step_memo_lock:
        _step_memo[digest] = mesh.copy()
        while len(_step_memo) > _STEP_MEMO_SIZE:
            _step_memo.popitem(last=False)
    return mesh


def _parse(data: bytes, file_type: str, field: str, *, source: str) -> trimesh.Trimesh:
    """Parse bytes into one mesh, baking scene transforms and concatenating every triangle geometry."""
    if not data:
        raise DesignError(field, f"{source} is empty (0 bytes); export the hull again")
    try:
        # load_scene gives one code path for single meshes and for GLB scenes with node transforms; trimesh
        # hands STEP to cascadio, which tessellates the B-rep with OpenCASCADE into such a scene.
        scene = trimesh.load_scene(io.BytesIO(data), file_type=file_type)
        _require_bounded_scene(scene, field, source=source)
        meshes = [g for g in scene.dump() if isinstance(g, trimesh.Trimesh) and len(g.faces) > 0]
    except DesignError:
        raise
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
    if len(meshes) == 1:
        return meshes[0]
    joined = trimesh.util.concatenate(meshes)
    if not isinstance(joined, trimesh.Trimesh):
        raise TypeError(f"joining the triangle meshes of {source} gave a {type(joined).__name__}")
    return joined


def _require_bounded_scene(scene: trimesh.Scene, field: str, *, source: str) -> None:
    """Refuse a scene whose placed instances or triangles exceed the limits, before they are placed.

    A 2.6 MB GLB that instances one mesh 20 000 times would otherwise become 5.9 GB of triangles.
    """
    placed = scene.graph.nodes_geometry
    if len(placed) > MAX_MESH_INSTANCES:
        raise DesignError(
            field,
            f"{source} places {len(placed)} mesh instances; a hull may have at most {MAX_MESH_INSTANCES} "
            "— export the hull as one mesh",
        )
    faces = 0
    for node in placed:
        geometry = scene.geometry.get(scene.graph[node][1])
        faces += len(getattr(geometry, "faces", ()))
    if faces > MAX_MESH_FACES:
        raise DesignError(
            field,
            f"{source} has {faces} triangles; a hull mesh may have at most {MAX_MESH_FACES} — decimate it "
            "(a hull needs a few thousand)",
        )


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


#: Points at which the winding number is sampled, at most; fewer on big meshes to bound the cost to
#: about 5·10⁶ point-triangle terms (~0.1 s).
_WINDING_POINTS = 256
_WINDING_BUDGET = 5e6


def winding_numbers(mesh: trimesh.Trimesh, points_m: np.ndarray) -> np.ndarray:
    """Return the generalised winding number of a closed mesh about each point (Jacobson et al. 2013,
    "Robust inside-outside segmentation using generalized winding numbers", ACM TOG 32(4)).

    w(p) = Σ Ω_t(p) / 4π over the triangles, with each solid angle from Van Oosterom & Strackee (1983):
    tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|), a, b, c the corners minus p.
    It is 1 inside a simple closed surface, 0 outside, and 2 where a self-intersecting one overlaps itself.
    """
    tri = np.asarray(mesh.triangles, dtype=np.float64)  # (F, 3, 3)
    corners = [[tri[:, k, i] for i in range(3)] for k in range(3)]  # corner k, coordinate i: (F,)
    out = np.empty(len(points_m))
    for j, p in enumerate(np.asarray(points_m, dtype=np.float64)):
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = ([c[i] - p[i] for i in range(3)] for c in corners)
        la, lb, lc = (
            np.sqrt(ax * ax + ay * ay + az * az),
            np.sqrt(bx * bx + by * by + bz * bz),
            np.sqrt(cx * cx + cy * cy + cz * cz),
        )
        det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
        den = (
            la * lb * lc
            + (ax * bx + ay * by + az * bz) * lc
            + (ax * cx + ay * cy + az * cz) * lb
            + (bx * cx + by * cy + bz * cz) * la
        )
        out[j] = np.arctan2(det, den).sum() / (2.0 * math.pi)
    return out


def _require_no_overlap(mesh: trimesh.Trimesh, field: str, *, source: str) -> None:
    """Raise if the closed surface overlaps itself (winding number 2 somewhere inside its box).

    A self-intersecting mesh (two shells glued without a boolean union) is closed and consistently
    wound, so it passed every other check, but its divergence-theorem volume counts the overlap twice.
    Quasi-random points in the bounding box catch any overlap of more than about 1/256 of the box.
    """
    from scipy.stats import qmc

    n = int(min(_WINDING_POINTS, max(32, _WINDING_BUDGET / max(1, len(mesh.faces)))))
    lo, hi = mesh.bounds
    # scipy ≥ 1.15 names the argument rng, and still takes seed (the >= 1.11 the project supports know no rng).
    points = qmc.scale(qmc.Halton(d=3, seed=0).random(n), lo, hi)  # pyright: ignore[reportCallIssue]
    w = winding_numbers(mesh, points)
    if (w > 1.5).any() or (w < -0.5).any():
        raise DesignError(
            field,
            f"{source} intersects itself: its winding number runs from {w.min():.0f} to {w.max():.0f}, where "
            "a simple closed surface has 0 outside and 1 inside, so its volume is wrong where it overlaps; "
            "join the parts with a boolean union (or repair the folded faces) before exporting",
        )


def _volume_m3(mesh: trimesh.Trimesh) -> float:
    """Return the enclosed volume without the divide-by-zero warning trimesh emits for a flat sheet."""
    # trimesh computes the centre of mass alongside the volume, dividing by a volume that may be zero.
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(mesh.volume)
