"""``glb`` and ``stl``: the assembled vehicle (hull and one body per thruster) as meshes.

Each thruster body is a closed bullet (a cylinder with a conical nose on the end its thrust points to).
When the design gives the thruster a displaced volume (``Thruster.volume_m3`` > 0) the body is scaled
to exactly that volume, so the mesh's volume is the analysis' displaced volume (hull plus thrusters, up
to the hull's faceting); a thruster without one is drawn at the nominal size for display only. Every
export says which it did (``thruster_volumes_included``), in the GLB's ``extras`` and the STL header.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from studio.io.exports.frames import FRD_TO_GLTF
from studio.vehicle.analysis import Analysis

__all__ = [
    "THRUSTER_BODY_DIAMETER_M",
    "THRUSTER_BODY_LENGTH_M",
    "THRUSTER_NOSE_LENGTH_M",
    "MeshVolumes",
    "mesh_volumes",
    "thruster_body_mesh",
    "thruster_pose",
    "vehicle_glb",
    "vehicle_mesh",
    "vehicle_scene",
    "vehicle_stl",
]

FloatArray = NDArray[np.float64]

#: The nominal thruster body: a cylinder of this diameter and length centred on the thrust point, with a
#: conical nose pointing along the thrust direction (the way the thruster pushes the vehicle).
THRUSTER_BODY_DIAMETER_M = 0.030
THRUSTER_BODY_LENGTH_M = 0.050
THRUSTER_NOSE_LENGTH_M = 0.020
_THRUSTER_SECTIONS = 32
_HULL_RGBA = (170, 178, 189, 255)
_THRUSTER_RGBA = (235, 120, 40, 255)
_STL_HEADER_BYTES = 80


def thruster_body_mesh(volume_m3: float = 0.0) -> trimesh.Trimesh:
    """Return the drawn thruster body in its own frame: axis +z, centred on the origin, nose at +z.

    A closed solid of revolution: a cylinder of THRUSTER_BODY_DIAMETER_M × THRUSTER_BODY_LENGTH_M with
    a cone of THRUSTER_NOSE_LENGTH_M on its +z end, so the nose shows which way the thruster pushes.
    With ``volume_m3`` > 0 the shape is scaled uniformly to enclose exactly that volume.
    """
    r, h = THRUSTER_BODY_DIAMETER_M / 2, THRUSTER_BODY_LENGTH_M / 2
    profile = np.array([[0.0, -h], [r, -h], [r, h], [0.0, h + THRUSTER_NOSE_LENGTH_M]])
    body = trimesh.creation.revolve(profile, sections=_THRUSTER_SECTIONS)
    if volume_m3 > 0.0:
        body.apply_scale((volume_m3 / float(body.volume)) ** (1.0 / 3.0))
    return body


def thruster_pose(
    position_m: tuple[float, float, float], direction: tuple[float, float, float]
) -> FloatArray:
    """Return the 4×4 body-frame pose taking the body's +z axis to ``direction`` at ``position_m``."""
    pose = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], np.asarray(direction, dtype=float))
    pose = np.asarray(pose, dtype=float)
    pose[:3, 3] = position_m
    return pose


def _coloured(mesh: trimesh.Trimesh, rgba: tuple[int, int, int, int]) -> trimesh.Trimesh:
    colours = np.tile(np.array(rgba, dtype=np.uint8), (len(mesh.vertices), 1))
    return trimesh.Trimesh(
        vertices=mesh.vertices.copy(), faces=mesh.faces.copy(), vertex_colors=colours, process=False
    )


def _node_name(thruster_name: str) -> str:
    return f"thruster_{thruster_name}"


class MeshVolumes:
    """What the exported mesh's volume is made of (m³), against the analysis' displaced volume."""

    def __init__(self, analysis: Analysis) -> None:
        thrusters = analysis.design.thrusters
        self.hull_mesh_m3 = float(analysis.hull.mesh.volume)
        self.thruster_bodies_m3 = tuple(float(thruster_body_mesh(t.volume_m3).volume) for t in thrusters)
        self.without_volume = tuple(t.name for t in thrusters if t.volume_m3 <= 0.0)
        self.displaced_m3 = float(analysis.displaced_volume_m3)

    @property
    def thruster_volumes_included(self) -> bool:
        """True when every thruster body carries its design volume (none is drawn for display only)."""
        return not self.without_volume

    @property
    def total_m3(self) -> float:
        """The volume of the exported parts together (they share no vertices, so volumes add)."""
        return self.hull_mesh_m3 + sum(self.thruster_bodies_m3)

    def note(self) -> str:
        """One line saying what the mesh's volume includes."""
        if self.thruster_volumes_included:
            return (
                f"thruster volumes included: volume {self.total_m3:.6g} m3 = hull + each thruster's "
                f"displacement (analysis displaced volume {self.displaced_m3:.6g} m3)"
            )
        return (
            f"thruster volumes not included for {len(self.without_volume)} thruster(s) without a volume "
            f"(drawn at nominal size); volume {self.total_m3:.6g} m3, analysis {self.displaced_m3:.6g} m3"
        )

    def to_dict(self) -> dict[str, object]:
        """Return the figures for a file's metadata."""
        return {
            "thruster_volumes_included": self.thruster_volumes_included,
            "mesh_volume_m3": self.total_m3,
            "hull_mesh_volume_m3": self.hull_mesh_m3,
            "analysis_displaced_volume_m3": self.displaced_m3,
            "thrusters_drawn_without_volume": list(self.without_volume),
        }


def mesh_volumes(analysis: Analysis) -> MeshVolumes:
    """Return what the vehicle mesh's volume includes."""
    return MeshVolumes(analysis)


def vehicle_scene(analysis: Analysis) -> trimesh.Scene:
    """Return the assembled vehicle: root ``body_frd`` (FRD → glTF y-up), children ``hull`` and
    ``thruster_<name>`` per thruster, each thruster body placed by its node transform."""
    design = analysis.design
    scene = trimesh.Scene(base_frame="world")
    scene.metadata["auv_studio"] = {
        "design": design.name,
        "units": "m",
        "body_frame": "FRD (x forward, y starboard, z down), origin: " + design.body_origin,
        "root_node": "body_frd: its matrix maps FRD to glTF (+X left, +Y up, +Z forward)",
        "thruster_nodes": "local +z = thrust direction, origin = thrust point (position_m)",
        **mesh_volumes(analysis).to_dict(),
    }
    scene.graph.update(frame_from="world", frame_to="body_frd", matrix=FRD_TO_GLTF)
    scene.add_geometry(
        _coloured(analysis.hull.mesh, _HULL_RGBA),
        node_name="hull",
        geom_name="hull",
        parent_node_name="body_frd",
    )
    for t in design.thrusters:
        name = _node_name(t.name)
        scene.add_geometry(
            _coloured(thruster_body_mesh(t.volume_m3), _THRUSTER_RGBA),
            node_name=name,
            geom_name=name,
            parent_node_name="body_frd",
            transform=thruster_pose(t.position_m, t.direction),
        )
    return scene


def vehicle_mesh(analysis: Analysis) -> trimesh.Trimesh:
    """Return hull plus thruster bodies as one mesh in the body frame FRD (m), no frame conversion."""
    parts = [analysis.hull.mesh.copy()]
    for t in analysis.design.thrusters:
        part = thruster_body_mesh(t.volume_m3)
        part.apply_transform(thruster_pose(t.position_m, t.direction))
        parts.append(part)
    return _one_mesh(trimesh.util.concatenate(parts))


def _one_mesh(joined: object) -> trimesh.Trimesh:
    """Return what ``trimesh.util.concatenate`` made of triangle meshes: one triangle mesh."""
    if not isinstance(joined, trimesh.Trimesh):
        raise TypeError(f"joining triangle meshes gave a {type(joined).__name__}, not a Trimesh")
    return joined


def _exported_bytes(data: object, file_type: str) -> bytes:
    """Return a binary export (trimesh's export returns text or a dict for other formats)."""
    if not isinstance(data, bytes):
        raise TypeError(f"trimesh exported {file_type} as {type(data).__name__}, not bytes")
    return data


def vehicle_glb(analysis: Analysis) -> bytes:
    """Return the vehicle scene as a binary glTF 2.0 (GLB); see ``vehicle_scene`` for its nodes."""
    return _exported_bytes(vehicle_scene(analysis).export(file_type="glb"), "glb")


def stl_header(analysis: Analysis) -> bytes:
    """Return the 80-byte STL header: design, frame, units and whether thruster volumes are included."""
    volumes = mesh_volumes(analysis)
    included = "incl" if volumes.thruster_volumes_included else "NOT incl"
    text = f"AUV Studio {analysis.design.name}: FRD m; thruster vols {included}; V={volumes.total_m3:.5g} m3"
    raw = text.encode("ascii", "replace")[:_STL_HEADER_BYTES]
    return raw.ljust(_STL_HEADER_BYTES, b" ")


def vehicle_stl(analysis: Analysis) -> bytes:
    """Return the vehicle as one binary STL in the body frame FRD, metres; the header says what its
    volume includes (``stl_header``)."""
    data = _exported_bytes(vehicle_mesh(analysis).export(file_type="stl"), "stl")
    return stl_header(analysis) + data[_STL_HEADER_BYTES:]
