"""Write a triangle mesh as a STEP file (ISO 10303-21, AP203 faceted B-rep), for the STEP hull tests.

Each triangle is a planar ``FACE_SURFACE`` bounded by a ``POLY_LOOP`` inside one ``CLOSED_SHELL`` of a
``FACETED_BREP``, lengths in millimetres as CAD tools write them: the shape OpenCASCADE reads back is the
mesh itself, so a test can compare what the studio makes of the STEP file with the mesh it came from.
"""

from __future__ import annotations

import numpy as np
import trimesh


def faceted_step_bytes(mesh: trimesh.Trimesh, *, name: str = "hull") -> bytes:
    """Return ``mesh`` (vertices in millimetres) as the text of a STEP file."""
    lines: list[str] = []

    def add(entity: str) -> int:
        lines.append(f"#{len(lines) + 1}={entity};")
        return len(lines)

    def point(p: np.ndarray) -> int:
        return add(f"CARTESIAN_POINT('',({p[0]:.12g},{p[1]:.12g},{p[2]:.12g}))")

    def direction(d: np.ndarray) -> int:
        return add(f"DIRECTION('',({d[0]:.12g},{d[1]:.12g},{d[2]:.12g}))")

    vertices = np.asarray(mesh.vertices, dtype=float)
    points = [point(p) for p in vertices]
    faces = []
    for a, b, c in np.asarray(mesh.faces):
        loop = add(f"POLY_LOOP('',(#{points[a]},#{points[b]},#{points[c]}))")
        bound = add(f"FACE_OUTER_BOUND('',#{loop},.T.)")
        pa, pb, pc = vertices[a], vertices[b], vertices[c]
        normal = np.cross(pb - pa, pc - pa)
        ref = pb - pa
        axis = add(
            f"AXIS2_PLACEMENT_3D('',#{point(pa)},#{direction(normal / np.linalg.norm(normal))},"
            f"#{direction(ref / np.linalg.norm(ref))})"
        )
        plane = add(f"PLANE('',#{axis})")
        faces.append(add(f"FACE_SURFACE('',(#{bound}),#{plane},.T.)"))
    shell = add("CLOSED_SHELL('',(" + ",".join(f"#{f}" for f in faces) + "))")
    brep = add(f"FACETED_BREP('{name}',#{shell})")
    origin = add(
        f"AXIS2_PLACEMENT_3D('',#{point(np.zeros(3))},#{direction(np.array([0, 0, 1.0]))},"
        f"#{direction(np.array([1.0, 0, 0]))})"
    )
    length = add("(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.))")
    angle = add("(NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.))")
    solid = add("(NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT())")
    tolerance = add(
        f"UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-06),#{length},'distance_accuracy_value','')"
    )
    context = add(
        f"(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#{tolerance})) "
        f"GLOBAL_UNIT_ASSIGNED_CONTEXT((#{length},#{angle},#{solid})) REPRESENTATION_CONTEXT('',''))"
    )
    shape = add(f"FACETED_BREP_SHAPE_REPRESENTATION('',(#{brep},#{origin}),#{context})")
    application = add(
        "APPLICATION_CONTEXT('configuration controlled 3d designs of mechanical parts and assemblies')"
    )
    add(
        f"APPLICATION_PROTOCOL_DEFINITION('international standard','config_control_design',1994,#{application})"
    )
    product_context = add(f"PRODUCT_CONTEXT('',#{application},'mechanical')")
    product = add(f"PRODUCT('{name}','{name}','',(#{product_context}))")
    formation = add(f"PRODUCT_DEFINITION_FORMATION('','',#{product})")
    definition_context = add(f"PRODUCT_DEFINITION_CONTEXT('part definition',#{application},'design')")
    definition = add(f"PRODUCT_DEFINITION('design','',#{formation},#{definition_context})")
    definition_shape = add(f"PRODUCT_DEFINITION_SHAPE('','',#{definition})")
    add(f"SHAPE_DEFINITION_REPRESENTATION(#{definition_shape},#{shape})")
    header = (
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('hull'),'2;1');\n"
        f"FILE_NAME('{name}.step','2026-12-23T00:00:00',(''),(''),'','','');\n"
        "FILE_SCHEMA(('CONFIG_CONTROL_DESIGN'));\nENDSEC;\nDATA;\n"
    )
    return (header + "\n".join(lines) + "\nENDSEC;\nEND-ISO-10303-21;\n").encode("ascii")
