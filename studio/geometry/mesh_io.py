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
import re
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np
import trimesh

from studio.errors import DesignError, shown
from studio.geometry import mesh_queries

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
        if file_type == "obj":
            _require_obj_indices(data, field, source=source)
        mesh = _parse(data, file_type, field, source=source)
    return checked_solid(mesh, scale_m_per_unit=scale, field=field, source=source)


def checked_solid(
    mesh: trimesh.Trimesh, *, scale_m_per_unit: float, field: str, source: str
) -> trimesh.Trimesh:
    """Return ``mesh`` scaled to metres and cleaned once it is one closed, simple solid; the checks every
    loader's parsed mesh goes through.

    Degenerate (zero-area) faces are removed and inverted winding is repaired; a mesh that is open, falls
    apart, touches itself at a vertex only (a bow-tie), crosses itself (a folded or self-intersecting
    surface), overlaps itself or encloses no volume raises :class:`~studio.errors.DesignError` starting
    with ``field`` and naming ``source``.
    """
    mesh = _scaled_and_merged(mesh, _require_scale(scale_m_per_unit, field), field, source=source)
    mesh = _without_degenerate_faces(mesh)
    _require_closed(mesh, field, source=source)
    _require_manifold_vertices(mesh, field, source=source)
    _require_one_body(mesh, field, source=source)
    _orient_outward(mesh, field, source=source)
    _require_volume(mesh, field, source=source)
    _require_no_crossing(mesh, field, source=source)
    _require_no_overlap(mesh, field, source=source)
    return mesh


_OBJ_FACE = re.compile(rb"(?m)^[ \t]*f[ \t]+([^\r\n]*)")
_OBJ_ZERO = re.compile(rb"(?:^|[ \t])[+-]?0+(?=[/ \t]|$)")


def _require_obj_indices(data: bytes, field: str, *, source: str) -> None:
    """Refuse an OBJ face that names vertex 0: OBJ counts vertices from 1 (negative numbers count back
    from the last), so 0 names none, and trimesh silently reads it as some other vertex."""
    for match in _OBJ_FACE.finditer(data):
        if _OBJ_ZERO.search(match.group(1)) is not None:
            line = data.count(b"\n", 0, match.start()) + 1
            raise DesignError(
                field,
                f"{source} line {line}: a face names vertex 0, but OBJ numbers vertices from 1; the file "
                "is damaged or was written by a faulty exporter, so export the hull again",
            )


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


def _require_manifold_vertices(mesh: trimesh.Trimesh, field: str, *, source: str) -> None:
    """Raise if a vertex joins two or more fans of faces that meet only there (a bow-tie vertex).

    Every edge of such a mesh joins two faces, so it passes as watertight, yet the surface pinches to a
    point: two solids touching at a corner, or one folded onto itself. Each (face, corner) slot at a
    vertex is joined to the slot of the face across each of its two edges through that vertex; a manifold
    vertex's slots form one ring, a bow-tie's more than one.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    faces = np.asarray(mesh.faces)
    pairs = np.asarray(mesh.face_adjacency)  # (P, 2) faces sharing an edge
    shared = np.asarray(mesh.face_adjacency_edges)  # (P, 2) that edge's vertices
    if len(pairs) == 0:
        return
    slots_a, slots_b = [], []
    for k in range(2):
        vertex = shared[:, k]
        corner_a = np.argmax(faces[pairs[:, 0]] == vertex[:, None], axis=1)
        corner_b = np.argmax(faces[pairs[:, 1]] == vertex[:, None], axis=1)
        slots_a.append(pairs[:, 0] * 3 + corner_a)
        slots_b.append(pairs[:, 1] * 3 + corner_b)
    a, b = np.concatenate(slots_a), np.concatenate(slots_b)
    n = 3 * len(faces)
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    _, ring = connected_components(graph, directed=False)
    vertex_of_slot = faces.reshape(-1)
    rings_per_vertex = np.bincount(
        vertex_of_slot[np.unique(ring, return_index=True)[1]], minlength=len(mesh.vertices)
    )
    pinched = np.flatnonzero(rings_per_vertex > 1)
    if len(pinched):
        where = ", ".join(f"{v:.4g}" for v in mesh.vertices[pinched[0]])
        raise DesignError(
            field,
            f"{source} pinches to a point at {len(pinched)} vertex(es) (the first at ({where}) m): separate "
            "sheets of faces meet there and nowhere else (a bow-tie), so it is not one simple solid; "
            "join the parts with a boolean union or move them apart before exporting",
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


#: Tolerance of the crossing test, as a fraction of the barycentric and segment parameters: contacts
#: closer than this to an edge or a corner are the mesh's own shared edges and vertices, not crossings.
_CROSSING_TOLERANCE = 1e-7
#: Triangle pairs tested at once (bounds the working memory to some 100 MB).
_CROSSING_CHUNK = 200_000


def _crossing_pairs(mesh: trimesh.Trimesh) -> np.ndarray:
    """Return the (P, 2) pairs of faces (i < j) whose bounding boxes overlap, from trimesh's R-tree."""
    return mesh_queries.overlapping_face_pairs(mesh, pad_m=1e-9 * float(mesh.extents.max()))


def _segments_cross(p0: np.ndarray, p1: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Return which segments p0→p1 (n, 3) cross the interior of triangles ``tri`` (n, 3, 3).

    Möller & Trumbore (1997), "Fast, minimum storage ray-triangle intersection", J. Graphics Tools 2(1),
    with the ray parameter kept strictly inside the segment and the hit strictly inside the triangle.
    """
    eps = _CROSSING_TOLERANCE
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    d = p1 - p0
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    scale = np.linalg.norm(d, axis=1) * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    ok = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)  # not parallel to the plane
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = p0 - tri[:, 0]
    u = np.einsum("ij,ij->i", s, h) * inv
    q = np.cross(s, e1)
    v = np.einsum("ij,ij->i", d, q) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    return ok & (u > eps) & (v > eps) & (u + v < 1.0 - eps) & (t > eps) & (t < 1.0 - eps)


def _require_no_crossing(mesh: trimesh.Trimesh, field: str, *, source: str) -> None:
    """Raise if two faces cross each other (a folded or self-intersecting surface).

    Two triangles of a simple closed surface meet only at their shared edge or corner; where two cross,
    an edge of one passes through the inside of the other (every crossing of two non-coplanar triangles
    has such an edge). Candidate pairs are those whose bounding boxes overlap (trimesh's R-tree), then each
    edge of each is tested against the other (Möller–Trumbore). A fold too thin for the winding-number
    sample below is caught here.
    """
    pairs = _crossing_pairs(mesh)
    if len(pairs) == 0:
        return
    tri = np.asarray(mesh.triangles, dtype=np.float64)
    for start in range(0, len(pairs), _CROSSING_CHUNK):
        a, b = pairs[start : start + _CROSSING_CHUNK].T
        hit = np.zeros(len(a), dtype=bool)
        for one, other in ((a, b), (b, a)):
            for k in range(3):
                hit |= _segments_cross(tri[one, k], tri[one, (k + 1) % 3], tri[other])
        if hit.any():
            i, j = a[hit][0], b[hit][0]
            where = ", ".join(f"{v:.4g}" for v in tri[i].mean(axis=0))
            raise DesignError(
                field,
                f"{source} intersects itself: {int(hit.sum())} pair(s) of faces cross"
                f"{' (at least)' if start + _CROSSING_CHUNK < len(pairs) else ''}, the first faces {i} and "
                f"{j} near ({where}) m, so it is folded or two parts pass through each other and its "
                "volume is wrong; join the parts with a boolean union (or repair the folded faces) before "
                "exporting",
            )


def _volume_m3(mesh: trimesh.Trimesh) -> float:
    """Return the enclosed volume without the divide-by-zero warning trimesh emits for a flat sheet."""
    # trimesh computes the centre of mass alongside the volume, dividing by a volume that may be zero.
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(mesh.volume)
