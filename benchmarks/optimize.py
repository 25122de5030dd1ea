"""Time whole layout optimisations, serially and on a local Dask cluster, and print how good the result is.

Usage: python benchmarks/optimize.py [--workers 2] [--seed 0]

Three problems: the sphere with six free thrusters for σ_min (against its known optimum T√2·min(1, ρ/L),
see docs/optimize.md), the example spec ``examples/optimize-oval.yaml`` (mixed objective with N−1, keep-out
zones, mirror pairs), and six thrusters on the sphere for the simulated manoeuvre score (~7 ms a candidate,
where the cluster pays). Each is run with
the same seed on both evaluators; the script prints wall time, evaluations per second, the objective, and
whether the two runs agree (they must). No time is asserted.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import yaml

from studio.io.presets import load_preset
from studio.optimize import (
    LayoutProblem,
    Objective,
    SearchSettings,
    ThrusterGroup,
    optimize_layout,
    problem_from_dict,
)
from studio.parallel import LOCAL, SERIAL, Evaluator
from studio.vehicle.catalog import lookup

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="local cluster worker processes (default 2)")
    parser.add_argument("--seed", type=int, default=0, help="search seed")
    args = parser.parse_args()

    sphere = load_preset("paper-sphere-hover")
    t200 = lookup("T200-16V")
    optimum = 0.5 * (t200.max_forward_n + t200.max_reverse_n) * math.sqrt(2.0)
    spec = problem_from_dict(yaml.safe_load((ROOT / "examples" / "optimize-oval.yaml").read_text()))
    cases = [
        (
            "sphere, 6 free thrusters, sigma-min",
            sphere,
            LayoutProblem(
                groups=(ThrusterGroup(6, model="T200-16V"),), objective=Objective("sigma-min"), offset_m=0.0
            ),
            SearchSettings(seed=args.seed, max_generations=60, population=10, local_max_evaluations=4000),
            optimum,
        ),
        (
            "oval, examples/optimize-oval.yaml (mix)",
            load_preset("paper-oval-hover"),
            spec,
            SearchSettings(seed=args.seed, max_generations=60, population=10, local_max_evaluations=1000),
            None,
        ),
        (
            "sphere, 6 thrusters, manoeuvre (surge, heave)",
            sphere,
            LayoutProblem(
                groups=(ThrusterGroup(6),), objective=Objective("manoeuvre", dofs=("surge", "heave"))
            ),
            SearchSettings(seed=args.seed, max_generations=5, population=4, local_max_evaluations=0),
            None,
        ),
    ]
    t = time.perf_counter()
    with Evaluator(LOCAL, n_workers=args.workers) as cluster:
        print(
            f"{cluster.description}, started in {time.perf_counter() - t:.2f} s; {os.cpu_count()} CPU core(s)"
        )
        for title, design, problem, settings, known in cases:
            print(title)
            runs = {}
            for label, evaluator in (
                ("serial", Evaluator(SERIAL)),
                (f"local cluster ({args.workers})", cluster),
            ):
                result = optimize_layout(design, problem, settings, evaluator=evaluator)
                runs[label] = result
                value = result.best.score.value if result.best else float("nan")
                versus = f", {100 * value / known:.3f} % of the known optimum" if known else ""
                print(
                    f"    {label:<20} {result.elapsed_s:7.2f} s  {result.evaluations:7d} evaluations  "
                    f"{result.evaluations / result.elapsed_s:8.0f} per s  objective {value:.6g}{versus}"
                )
            a, b = runs.values()
            same = a.best is not None and b.best is not None and a.best.parameters == b.best.parameters
            print(f"    same layout: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
