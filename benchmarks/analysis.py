"""Time the full analysis of a layout, as the studio runs it on every drag.

Usage: python benchmarks/analysis.py [--repeat 300]

Prints the median and 90th-percentile time of ``studio.vehicle.analysis.analyze`` for layouts of N = 4, 6, 8
and 12 thrusters on the paper's hull (targets: ≤ 1 ms median at N = 8, ≤ 5 ms at N = 12, one core).
The hull model is built once before timing, as it is in the studio: a drag changes thrusters only.
Each timed call moves one thruster to a position not seen before, so its jet casts against the hull are
recomputed (the others come from the per-pose cache, as in a drag) and no other result can come from a cache.
The last line times the power report of the paper preset (``Analysis.performance``, computed on first use,
not part of a drag's analysis).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Thruster


def ring_layout(n: int) -> tuple[Thruster, ...]:
    """Return n thrusters: half vectored horizontal around the hull, half vertical, all outside it."""
    out = []
    n_h = n // 2
    for i in range(n_h):
        phi = 2 * math.pi * (i + 0.5) / n_h
        pos = (0.3 * math.cos(phi), 0.16 * math.sin(phi), 0.0)
        d = (math.cos(phi + math.pi / 4 * (-1) ** i), math.sin(phi + math.pi / 4 * (-1) ** i), 0.0)
        out.append(Thruster(f"h{i}", pos, d, 36.4, 28.6))
    for i in range(n - n_h):
        phi = 2 * math.pi * (i + 0.25) / (n - n_h)
        pos = (0.2 * math.cos(phi), 0.1 * math.sin(phi), -0.12 if i % 2 else 0.12)
        out.append(Thruster(f"v{i}", pos, (0.05 * (-1) ** i, 0.0, 1.0), 36.4, 28.6))
    return tuple(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=300)
    args = parser.parse_args()
    base = load_preset()
    print(f"full analysis per layout (median / p90 of {args.repeat} calls, hull model cached)")
    for n in (4, 6, 8, 12):
        design = dataclasses.replace(base, thrusters=ring_layout(n))
        analyze(design)  # warm the hull cache and numpy paths
        times = []
        for k in range(args.repeat):
            t0 = design.thrusters[0]
            moved = dataclasses.replace(
                t0, position_m=(t0.position_m[0] + 1e-6 * (k + 1), *t0.position_m[1:])
            )
            d = dataclasses.replace(design, thrusters=(moved, *design.thrusters[1:]))
            start = time.perf_counter()
            a = analyze(d)
            times.append(time.perf_counter() - start)
        med, p90 = np.median(times) * 1e3, np.percentile(times, 90) * 1e3
        print(f"  N = {n:2d}: {med:6.3f} ms median, {p90:6.3f} ms p90   (rank {a.allocation.rank})")
    paper = analyze(base)
    _ = paper.performance  # compile and warm
    times = []
    for _ in range(max(args.repeat // 20, 5)):
        fresh = analyze(base)
        start = time.perf_counter()
        _ = fresh.performance
        times.append(time.perf_counter() - start)
    print(
        f"power report of {base.name} (hover, 3 currents, 3 speeds, thrust left, top speeds): "
        f"{np.median(times) * 1e3:.1f} ms median"
    )


if __name__ == "__main__":
    main()
