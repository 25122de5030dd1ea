"""Write the shipped hull meshes, all displacing the paper vehicle's 13.614 L, and their parameters.

The reference is the paper's oval hull, a tri-axial ellipsoid 0.52 m long, 0.25 m wide and 0.20 m high,
V = π/6·L·W·H = 13.614 L. Every other shape gets the dimension that gives it the same volume, rounded
to 0.1 mm; each mesh is built from the rounded parameters, so ``meshes.yaml`` describes it exactly.

Usage: python meshes/make_meshes.py [--out-dir DIR]
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import trimesh
import yaml

from studio.geometry import cylinder_mesh, cylinder_volume_m3, ellipsoid_mesh, ellipsoid_volume_m3

# The paper's oval hull, full dimensions in metres along body x, y, z.
PAPER_LENGTH_M = 0.52
PAPER_WIDTH_M = 0.25
PAPER_HEIGHT_M = 0.20
TARGET_VOLUME_M3 = math.pi / 6.0 * PAPER_LENGTH_M * PAPER_WIDTH_M * PAPER_HEIGHT_M

CYLINDER_DIAMETER_M = 0.20
SAUCER_HEIGHT_PER_DIAMETER = 0.4

# Parameters are rounded to 0.1 mm: finer than any hull is built, coarse enough to read.
_DECIMALS_M = 4

_HEADER = (
    "# Hull meshes in this folder and the parameters they were built from.\n"
    "# Written by meshes/make_meshes.py; edit and rerun that script rather than this file.\n"
)


@dataclass(frozen=True)
class HullSpec:
    """One shipped mesh: its file name, shape name, parameters in metres, mesh and analytic volume."""

    file: str
    shape: str
    parameters: dict[str, float | str]
    mesh: trimesh.Trimesh
    volume_m3: float


def _round_m(length_m: float) -> float:
    """Round a length to 0.1 mm."""
    return round(length_m, _DECIMALS_M)


def _ellipsoid_spec(
    file: str, shape: str, parameters: dict[str, float | str], full_m: tuple[float, ...]
) -> HullSpec:
    """Build the spec of an ellipsoidal hull from its full dimensions along x, y, z."""
    semi_axes_m = (full_m[0] / 2.0, full_m[1] / 2.0, full_m[2] / 2.0)
    return HullSpec(file, shape, parameters, ellipsoid_mesh(semi_axes_m), ellipsoid_volume_m3(semi_axes_m))


def oval_spec() -> HullSpec:
    """Return the paper's tri-axial ellipsoid."""
    length_m, width_m, height_m = (_round_m(v) for v in (PAPER_LENGTH_M, PAPER_WIDTH_M, PAPER_HEIGHT_M))
    parameters = {"length_m": length_m, "width_m": width_m, "height_m": height_m}
    return _ellipsoid_spec("paper-oval.stl", "oval", parameters, (length_m, width_m, height_m))


def sphere_spec() -> HullSpec:
    """Return the sphere of the target volume, d = (6·V/π)^(1/3)."""
    diameter_m = _round_m((6.0 * TARGET_VOLUME_M3 / math.pi) ** (1.0 / 3.0))
    return _ellipsoid_spec("sphere.stl", "sphere", {"diameter_m": diameter_m}, (diameter_m,) * 3)


def saucer_spec() -> HullSpec:
    """Return the oblate spheroid of the target volume with H = 0.4·D, from V = π/6·D²·H."""
    diameter_exact_m = (6.0 * TARGET_VOLUME_M3 / (math.pi * SAUCER_HEIGHT_PER_DIAMETER)) ** (1.0 / 3.0)
    diameter_m = _round_m(diameter_exact_m)
    height_m = _round_m(SAUCER_HEIGHT_PER_DIAMETER * diameter_exact_m)
    parameters = {"diameter_m": diameter_m, "height_m": height_m}
    return _ellipsoid_spec("saucer.stl", "saucer", parameters, (diameter_m, diameter_m, height_m))


def cylinder_spec(ends: str) -> HullSpec:
    """Return the cylinder of diameter 0.20 m and the target volume, with rounded or flat ends."""
    radius_m = CYLINDER_DIAMETER_M / 2.0
    end_area_m2 = math.pi * radius_m**2
    if ends == "rounded":
        # V = π·r²·(L − d) + 4/3·π·r³, solved for the overall length L.
        length_exact_m = (TARGET_VOLUME_M3 - 4.0 / 3.0 * math.pi * radius_m**3) / end_area_m2 + 2.0 * radius_m
    else:
        length_exact_m = TARGET_VOLUME_M3 / end_area_m2
    length_m, diameter_m = _round_m(length_exact_m), _round_m(CYLINDER_DIAMETER_M)
    parameters = {"length_m": length_m, "diameter_m": diameter_m, "ends": ends}
    mesh = cylinder_mesh(length_m, diameter_m, ends=ends)  # type: ignore[arg-type]
    volume_m3 = cylinder_volume_m3(length_m, diameter_m, ends)  # type: ignore[arg-type]
    return HullSpec(f"cylinder-{ends}.stl", "cylinder", parameters, mesh, volume_m3)


def hull_specs() -> list[HullSpec]:
    """Return the specs of every shipped mesh, in the order they are listed in meshes.yaml."""
    return [oval_spec(), sphere_spec(), cylinder_spec("rounded"), cylinder_spec("flat"), saucer_spec()]


def catalogue(specs: Sequence[HullSpec]) -> dict[str, object]:
    """Return the machine-readable description of the meshes that meshes.yaml serialises."""
    return {
        "schema_version": 1,
        "units": {"length": "m", "volume": "m3"},
        "body_axes": "x forward, y starboard, z down; origin at the volume centroid",
        "target_volume_m3": round(TARGET_VOLUME_M3, 9),
        "meshes": [
            {
                "file": spec.file,
                "shape": spec.shape,
                "parameters": spec.parameters,
                "volume_m3": round(spec.volume_m3, 9),
                "mesh_volume_m3": round(float(spec.mesh.volume), 9),
                "faces": len(spec.mesh.faces),
            }
            for spec in specs
        ],
    }


def write_meshes(out_dir: Path) -> list[Path]:
    """Write every mesh as binary STL and meshes.yaml into ``out_dir``; return the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = hull_specs()
    written = []
    for spec in specs:
        path = out_dir / spec.file
        path.write_bytes(spec.mesh.export(file_type="stl"))
        written.append(path)
    catalogue_path = out_dir / "meshes.yaml"
    catalogue_path.write_text(_HEADER + yaml.safe_dump(catalogue(specs), sort_keys=False), encoding="utf-8")
    written.append(catalogue_path)
    return written


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line and write the meshes."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out-dir", type=Path, default=Path(__file__).resolve().parent, help="folder to write into"
    )
    args = parser.parse_args(argv)
    for path in write_meshes(args.out_dir):
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
