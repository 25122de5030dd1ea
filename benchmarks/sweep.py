"""Time the evaluation of design-sweep variants and optimiser candidates, serially and on a local Dask cluster.

Usage: python benchmarks/sweep.py [--workers 2] [--candidates 2000] [--seed 0]

Prints candidates evaluated per second for (a) a grid sweep of 200 variants of the default preset (5 hull
lengths × 5 masses × 8 mirrored angles of the front thrusters; every variant loaded, checked and analysed
as ``auv-studio sweep`` does) and (b) optimiser candidates: parameter vectors drawn uniformly within the
bounds of 8-thruster layout problems on the default preset with no spacing limit (so every candidate is
scored, not turned away as infeasible), scored by ``studio.optimize.search.energy``: the ``capacity``
objective (~0.4 ms each), ``mix`` (with N−1, ~0.9 ms) and the simulated ``manoeuvre`` (~7 ms). Each runs serially in this process and on a local cluster of worker
processes; the cluster's start-up is timed apart, and one small warm-up call (the workers import the
studio, the shared context is scattered) precedes the timed runs on both. It also prints whether the two
gave identical results (they must). No time is asserted.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from studio.io.presets import DEFAULT_PRESET, load_preset
from studio.optimize.problem import LayoutProblem, Objective, ThrusterGroup
from studio.optimize.search import energy, prepare
from studio.parallel import LOCAL, SERIAL, Evaluator
from studio.sweep import run_sweep, sweep_spec_from_dict
from studio.vehicle.hull_model import clear_hull_cache

FRONT = ["h-front-starboard", "h-front-port"]


def sweep_spec(lengths_m: list[float]):
    """Return the benchmark's grid: hull length × mass × mirrored front-thruster angle."""
    return sweep_spec_from_dict(
        {
            "base": DEFAULT_PRESET,
            "mode": "grid",
            "variables": [
                {"field": "hull.length_m", "values": lengths_m},
                {"field": "mass.mass_kg", "range": {"min": 14.0, "max": 16.0, "steps": 5}},
                {
                    "kind": "thruster_angle",
                    "thrusters": FRONT,
                    "axis": "z",
                    "mirror": True,
                    "range_deg": {"min": -35.0, "max": 35.0, "steps": 8},
                },
            ],
        }
    )


def line(label: str, n: int, seconds: float, reference: float | None = None) -> str:
    """Return one result line: time, rate and (for the cluster) the speed-up over serial."""
    rate = n / seconds
    speedup = f"   ×{reference / seconds:.2f} vs serial" if reference is not None else ""
    return f"    {label:<22} {seconds:7.3f} s   {rate:8.1f} per s{speedup}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="local cluster worker processes (default 2)")
    parser.add_argument(
        "--candidates",
        type=int,
        default=2000,
        help="optimiser parameter vectors per objective (default 2000; a tenth for manoeuvre)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the candidate draw")
    args = parser.parse_args()

    spec = sweep_spec([0.46, 0.49, 0.55, 0.58, 0.61])
    warm_spec = sweep_spec_from_dict(
        {"base": DEFAULT_PRESET, "variables": [{"field": "mass.mass_kg", "values": [14.0, 14.5, 15.0, 15.5]}]}
    )
    design = load_preset()
    problems = []
    for kind, count in (
        ("capacity", args.candidates),
        ("mix", args.candidates),
        ("manoeuvre", args.candidates // 10),
    ):
        dofs = ("surge", "heave") if kind == "manoeuvre" else Objective().dofs
        prepared = prepare(
            design,
            LayoutProblem(
                groups=(ThrusterGroup(8),), objective=Objective(kind, dofs=dofs), min_spacing_m=0.0
            ),
        )
        bounds = np.array(prepared.bounds, dtype=float)
        rng = np.random.default_rng(args.seed)
        problems.append(
            (kind, prepared, list(rng.uniform(bounds[:, 0], bounds[:, 1], size=(count, len(bounds)))))
        )

    serial = Evaluator(SERIAL)
    run_sweep(warm_spec, evaluator=serial)
    for _, prepared, xs in problems:
        serial.map(energy, prepared, xs[:4])
    clear_hull_cache()
    t = time.perf_counter()
    sweep_serial = run_sweep(spec, evaluator=serial)
    sweep_serial_s = time.perf_counter() - t
    timed_serial = []
    for _, prepared, xs in problems:
        t = time.perf_counter()
        timed_serial.append((serial.map(energy, prepared, xs), time.perf_counter() - t))

    t = time.perf_counter()
    with Evaluator(LOCAL, n_workers=args.workers) as cluster:
        start_s = time.perf_counter() - t
        run_sweep(warm_spec, evaluator=cluster)
        t = time.perf_counter()
        sweep_cluster = run_sweep(spec, evaluator=cluster)
        sweep_cluster_s = time.perf_counter() - t
        timed_cluster = []
        for _, prepared, xs in problems:
            cluster.map(energy, prepared, xs[:4])
            t = time.perf_counter()
            timed_cluster.append((cluster.map(energy, prepared, xs), time.perf_counter() - t))
        where = cluster.description

    n_sweep = len(sweep_serial.rows)
    print(f"cluster: {where}, started in {start_s:.2f} s; {os.cpu_count()} CPU core(s)")
    print(
        f"(a) design sweep: {n_sweep} variants of {DEFAULT_PRESET} "
        f"({' × '.join(f'{len(v.grid_values())} {v.name}' for v in spec.variables)}), "
        f"{len(sweep_serial.error_rows)} invalid"
    )
    print(line("serial", n_sweep, sweep_serial_s))
    print(line(f"local cluster ({args.workers})", n_sweep, sweep_cluster_s, sweep_serial_s))
    print(f"    rows identical: {'yes' if sweep_cluster.rows == sweep_serial.rows else 'NO'}")
    print(
        f"(b) optimiser candidates: parameter vectors ({problems[0][1].n_parameters} parameters, 8 thrusters) "
        f"drawn uniformly within the bounds, seed {args.seed}"
    )
    for (kind, _, xs), (e_serial, s_serial), (e_cluster, s_cluster) in zip(
        problems, timed_serial, timed_cluster
    ):
        print(f"  {kind} objective, {len(xs)} candidates")
        print(line("serial", len(xs), s_serial))
        print(line(f"local cluster ({args.workers})", len(xs), s_cluster, s_serial))
        print(f"    energies identical: {'yes' if e_cluster == e_serial else 'NO'}")


if __name__ == "__main__":
    main()
