"""Write studio/data/cylinder_added_mass.json: converged boundary-element added mass of the cylinder family.

For cylinders along x with flat or hemispherical ends over the L/D range of hovering vehicles, this solves
the added mass with Capytaine (studio.physics.bem, axisymmetric) on meshes with twice the panels of the
last around and along, until the last three extrapolate to zero panel size (Richardson, with the observed
order) with an error estimate under 0.5 %, and keeps the extrapolated value with its error estimate. The run stops, writing nothing, if

- the solver misses its known answers: a sphere (½ρV in translation, 0 in rotation) and a prolate spheroid
  of 3 : 1 against Lamb (1932, §§114–115), both within 0.1 % after extrapolation; or
- a coefficient's error estimate (extrapolated minus finest of the last three levels) stays above 0.5 %
  after refining to 160 sectors.

The run prints every level so the convergence can be read. It takes about 20 minutes on one core.

Coefficients (dimensionless, V the cylinder's volume, L its overall length):
surge A₁₁/(ρV), sway = heave A₂₂/(ρV), pitch = yaw A₅₅/(ρ·V·L²); roll is zero for a body of revolution.

Usage: python tools/make_cylinder_added_mass.py [--out PATH] [--first-sectors 20] [--max-sectors 160]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from studio.geometry.panels import cylinder_profile_xr
from studio.physics.added_mass import ellipsoid_added_mass
from studio.physics.bem import added_mass_bem_axisymmetric, capytaine_version

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "studio" / "data" / "cylinder_added_mass.json"
#: L/D grids: log-spaced enough for a cubic spline to stay well inside 2 % between the points.
GRID = {
    "flat": (0.5, 0.625, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0),
    "rounded": (1.0, 1.1, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0),
}
NAMES = ("surge", "sway", "pitch")
MAX_ERROR = 5e-3
CHECK_TOLERANCE = 1e-3
DIAMETER_M = 1.0
RHO = 1.0


def richardson(values: list[float]) -> tuple[float, float, float]:
    """Return (extrapolated, error estimate, observed order) from three levels halving the panel size.

    The order p = log₂(|A₂ − A₁| / |A₃ − A₂|) is clipped to [1, 3]: the direct method converges as h² on
    smooth parts and more slowly near sharp edges; outside that range the levels are not yet asymptotic
    and the clipped order gives the more cautious estimate.
    """
    a1, a2, a3 = values
    d12, d23 = a2 - a1, a3 - a2
    if d23 == 0.0:
        return a3, 0.0, float("nan")
    order = math.log2(abs(d12 / d23)) if d12 != 0.0 else 3.0
    order = min(max(order, 1.0), 3.0)
    extrapolated = a3 + d23 / (2.0**order - 1.0)
    return extrapolated, abs(extrapolated - a3), order


def cylinder_coefficients(ends: str, l_over_d: float, sectors: int) -> tuple[dict[str, float], int, float]:
    """Solve one cylinder on one mesh and return its coefficients, panel count and time."""
    length = l_over_d * DIAMETER_M
    panel = math.pi * DIAMETER_M / sectors
    profile = cylinder_profile_xr(length, DIAMETER_M, ends, panel_m=panel)  # type: ignore[arg-type]
    result = added_mass_bem_axisymmetric(profile, sectors=sectors, rho_kg_m3=RHO)
    r = DIAMETER_M / 2.0
    if ends == "rounded":
        volume = math.pi * r * r * (length - DIAMETER_M) + 4.0 / 3.0 * math.pi * r**3
    else:
        volume = math.pi * r * r * length
    d = np.diag(result.matrix)
    roll_scale = RHO * volume * length * length
    if abs(d[3]) > 1e-6 * roll_scale:
        raise SystemExit(
            f"{ends} L/D {l_over_d}: roll added inertia {d[3]:.3g} is not ~0 for a body of revolution"
        )
    coeffs = {
        "surge": float(d[0] / (RHO * volume)),
        "sway": float(0.5 * (d[1] + d[2]) / (RHO * volume)),
        "pitch": float(0.5 * (d[4] + d[5]) / roll_scale),
    }
    return coeffs, result.panels, result.elapsed_s


def _converged_row(ends: str, l_over_d: float, first: int, max_sectors: int) -> dict:
    """Refine one cylinder (doubling the sectors) until the last three levels agree, and return its row."""
    levels: list[dict[str, float]] = []
    panels: list[int] = []
    n = first
    while True:
        coeffs, count, elapsed = cylinder_coefficients(ends, l_over_d, n)
        levels.append(coeffs)
        panels.append(count)
        print(
            f"{ends:>7} L/D {l_over_d:6.3f} {count:6d} panels {elapsed:6.1f} s  "
            + "  ".join(f"{k} {v:.6f}" for k, v in coeffs.items()),
            flush=True,
        )
        if len(levels) >= 3:
            row = _row(ends, l_over_d, levels[-3:], panels[-3:])
            worst = max(row[f"{name}_error"] for name in NAMES if row[name])
            if worst <= MAX_ERROR:
                print(
                    f"{'':>7} extrapolated "
                    + "  ".join(f"{name} {row[name]:.6f}" for name in NAMES)
                    + f"  error ≤ {worst:.2e}",
                    flush=True,
                )
                return row
        n *= 2
        if n > max_sectors:
            raise SystemExit(f"{ends} L/D {l_over_d}: not converged within {max_sectors} sectors")


def _row(ends: str, l_over_d: float, levels: list[dict[str, float]], panels: list[int]) -> dict:
    """Extrapolate three levels into one table row with its error estimates."""
    row: dict = {"length_over_diameter": l_over_d, "panels": panels}
    for name in NAMES:
        series = [lv[name] for lv in levels]
        if ends == "rounded" and l_over_d == 1.0 and name == "pitch":
            # A sphere turning displaces no water: exactly zero, and relative errors mean nothing.
            value, error, order = 0.0, abs(series[-1]), float("nan")
        else:
            value, error, order = richardson(series)
        row[name] = value
        row[f"{name}_levels"] = series
        row[f"{name}_error"] = error / abs(value) if value else error
        row[f"{name}_order"] = None if math.isnan(order) else order
    return row


def _spheroid_check(sectors: tuple[int, ...]) -> dict[str, float]:
    """Solve a 3 : 1 prolate spheroid at each level and compare the extrapolation with Lamb."""
    a, b = 1.5, 0.5
    lamb = np.diag(ellipsoid_added_mass((a, b, b), RHO))
    levels = []
    for n in sectors:
        t = np.linspace(math.pi, 0.0, max(8, n // 2) + 1)
        profile = np.column_stack([a * np.cos(t), b * np.sin(t)])
        profile[[0, -1], 1] = 0.0
        levels.append(np.diag(added_mass_bem_axisymmetric(profile, sectors=n, rho_kg_m3=RHO).matrix))
    out = {}
    for k, name in ((0, "surge"), (1, "sway"), (4, "pitch")):
        value, _, _ = richardson([float(lv[k]) for lv in levels])
        out[name] = value / lamb[k] - 1.0
    return out


def main(argv: list[str] | None = None) -> int:
    """Build the table, check it and write it."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument(
        "--first-sectors", type=int, default=20, help="panels around the circumference, level 1"
    )
    parser.add_argument("--max-sectors", type=int, default=160, help="finest level allowed")
    args = parser.parse_args(argv)
    max_sectors = args.max_sectors
    sectors = (args.first_sectors, 2 * args.first_sectors, 4 * args.first_sectors)
    started = time.perf_counter()

    spheroid = _spheroid_check(sectors)
    print("prolate spheroid 3:1 vs Lamb: " + ", ".join(f"{k} {v * 100:+.3f} %" for k, v in spheroid.items()))
    table: dict[str, list[dict]] = {}
    for ends, grid in GRID.items():
        table[ends] = [_converged_row(ends, l_over_d, sectors[0], max_sectors) for l_over_d in grid]
    sphere = table["rounded"][0]
    sphere_errors = {"surge": sphere["surge"] / 0.5 - 1.0, "sway": sphere["sway"] / 0.5 - 1.0}
    print("sphere vs ½ρV: " + ", ".join(f"{k} {v * 100:+.3f} %" for k, v in sphere_errors.items()))
    for name, err in {**{f"spheroid {k}": v for k, v in spheroid.items()}, **sphere_errors}.items():
        if abs(err) > CHECK_TOLERANCE:
            raise SystemExit(f"known-answer check failed: {name} off by {err * 100:+.3f} %")

    data = {
        "schema_version": 1,
        "description": "Added mass of cylinders along x (flat or hemispherical ends) in unbounded ideal fluid",
        "generated_by": "tools/make_cylinder_added_mass.py",
        "solver": f"capytaine {capytaine_version()}",
        "method": "direct boundary integral, axisymmetric constant panels, three levels, Richardson extrapolation",
        "first_sectors": sectors[0],
        "coefficients": {
            "surge": "A11 / (rho V)",
            "sway": "A22 / (rho V) = A33 / (rho V)",
            "pitch": "A55 / (rho V L^2) = A66 / (rho V L^2)",
            "roll": "0 (body of revolution)",
        },
        "length_over_diameter_range": {ends: [grid[0], grid[-1]] for ends, grid in GRID.items()},
        "checks": {
            "sphere_relative_error": sphere_errors,
            "prolate_spheroid_3to1_vs_lamb_relative_error": spheroid,
            "max_error_estimate": MAX_ERROR,
        },
        "table": table,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out} in {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
