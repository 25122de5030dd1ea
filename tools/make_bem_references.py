"""Write tests/data/bem_cylinder_presets.json: converged boundary-element added mass of each cylinder preset.

The shipped table is interpolated between grid points; these references are fresh solves at each cylinder
preset's own L/D (off the grid), refined and extrapolated exactly as the table is
(tools/make_cylinder_added_mass.py), and stored in SI for the preset's water, about the hull centre. The
test suite compares ``auv-studio analyze PRESET --json`` with them (3 % on every diagonal term not ~0)
without needing Capytaine; a test marked ``bem`` re-solves one preset to check this file is what a solve
gives.

Usage: python tools/make_bem_references.py [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from make_cylinder_added_mass import NAMES, _converged_row

from studio.io.presets import PRESETS_DIR, load_preset
from studio.physics.bem import capytaine_version

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "tests" / "data" / "bem_cylinder_presets.json"


def main(argv: list[str] | None = None) -> int:
    """Solve every cylinder preset and write the references."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    out: dict = {
        "generated_by": "tools/make_bem_references.py",
        "solver": f"capytaine {capytaine_version()}",
        "about": "hull centre; diagonal [A11, A22, A33, A44, A55, A66] in kg and kg m^2",
        "presets": {},
    }
    for path in sorted(PRESETS_DIR.glob("*.yaml")):
        design = load_preset(path.stem)
        hull = design.hull
        if hull.shape != "cylinder":
            continue
        ratio = hull.length_m / hull.diameter_m
        row = _converged_row(hull.ends, ratio, 20, 160)
        r = hull.diameter_m / 2.0
        if hull.ends == "rounded":
            volume = math.pi * r * r * (hull.length_m - hull.diameter_m) + 4.0 / 3.0 * math.pi * r**3
        else:
            volume = math.pi * r * r * hull.length_m
        rho_v = design.water.density_kg_m3 * volume
        rot = row["pitch"] * rho_v * hull.length_m**2
        out["presets"][path.stem] = {
            "ends": hull.ends,
            "length_m": hull.length_m,
            "diameter_m": hull.diameter_m,
            "rho_kg_m3": design.water.density_kg_m3,
            "diagonal": [row["surge"] * rho_v, row["sway"] * rho_v, row["sway"] * rho_v, 0.0, rot, rot],
            "error_estimate": {name: row[f"{name}_error"] for name in NAMES},
            "panels": row["panels"],
        }
        print(
            f"{path.stem}: L/D {ratio:.4g}, "
            + ", ".join(f"{v:.5g}" for v in out["presets"][path.stem]["diagonal"])
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
