"""Place six thrusters on a sphere for the best-conditioned allocation, and check it against the known optimum.

Usage: python examples/optimise_layout.py [--offset-m 0.05] [--seed 0] [-o BEST.yaml]

The hull is the paper's sphere twin (preset paper-sphere-hover); its thrusters are replaced by six T200s
(16 V) placed anywhere on a sphere ``offset-m`` outside the hull, each free to push in any direction. The
objective is σ_min, the smallest singular value of the moment-scaled allocation matrix with each column
scaled by its thruster's mean bound. Its optimum is known in closed form (docs/optimize.md): the force block
of M·Mᵀ has trace 6T² and the moment block at most 6T²ρ²/L², so σ_min ≤ T·√2·min(1, ρ/L) for thrusters at
radius ρ, mean bound T and reference length L, attained by three opposite pairs each pushing along a
perpendicular axis. The search (differential evolution, then a local refinement, serially in this process)
is small enough to finish in well under 30 s and reaches the optimum to about 0.1 %.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from studio.io.design_yaml import save_design
from studio.io.presets import load_preset
from studio.optimize import LayoutProblem, Objective, SearchSettings, ThrusterGroup, optimize_layout
from studio.vehicle.analysis import analyze
from studio.vehicle.catalog import lookup

MODEL = "T200-16V"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--offset-m", type=float, default=0.05, help="stand-off from the hull, m (0.05)")
    parser.add_argument("--seed", type=int, default=0, help="the search's seed (0)")
    parser.add_argument("-o", "--output", type=Path, help="write the best layout as a design YAML")
    args = parser.parse_args(argv)

    design = load_preset("paper-sphere-hover")
    if design.hull.diameter_m is None:
        raise SystemExit("the paper-sphere-hover preset has lost its sphere")
    problem = LayoutProblem(
        groups=(ThrusterGroup(6, model=MODEL),),
        objective=Objective("sigma-min"),
        offset_m=args.offset_m,
        min_spacing_m=0.1,
    )
    settings = SearchSettings(seed=args.seed, max_generations=60, population=10, local_max_evaluations=4000)
    started = time.perf_counter()
    result = optimize_layout(design, problem, settings)
    elapsed = time.perf_counter() - started
    if result.best is None:
        print("no feasible layout found")
        return 1
    best = result.best

    thruster = lookup(MODEL)
    mean_bound_n = 0.5 * (thruster.max_forward_n + thruster.max_reverse_n)
    rho_m = design.hull.diameter_m / 2 + args.offset_m
    length_m = analyze(best.design).reference_length_m
    optimum_n = mean_bound_n * math.sqrt(2.0) * min(1.0, rho_m / length_m)

    print(f"hull: {design.name}, six {MODEL} at {args.offset_m:g} m stand-off (radius {rho_m:.4f} m)")
    print(f"search: {result.generations} generations, {result.evaluations} evaluations, {elapsed:.1f} s")
    print(f"sigma_min found: {best.score.value:.4f} N")
    print(f"sigma_min known optimum: {optimum_n:.4f} N")
    print(f"found / optimum: {best.score.value / optimum_n:.5f}")
    for t in best.design.thrusters:
        radius = float(np.linalg.norm(t.position_m))
        pos = ", ".join(f"{v:+.3f}" for v in t.position_m)
        d = ", ".join(f"{v:+.3f}" for v in t.direction)
        print(f"  {t.name}: at [{pos}] m (r = {radius:.4f} m), pushing [{d}]")
    if args.output is not None:
        save_design(best.design, args.output)
        print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
