"""Time what one preview of a hull-handle drag costs: the resize (the new hull's mesh and surface, the
thrusters re-seated, the components checked) and the analysis of the resized vehicle, for the default oval's
length handle and a Myring hull's length handle.

Usage: python benchmarks/hull_handles.py [--repeat 20]

Prints median and 90th-percentile times (ms) of each part; every call is a new size, so nothing comes from
the hull cache (as in a drag, where each pointer move is a new hull).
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

from studio.geometry.surface import HullSurface
from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze, vehicle_hull
from studio.vehicle.design import Design, Hull
from studio.vehicle.hull_edits import hull_handles, resize_hull


def _times(fn, repeat: int) -> tuple[float, float]:
    out = []
    for k in range(repeat):
        t = time.perf_counter()
        fn(k)
        out.append((time.perf_counter() - t) * 1e3)
    return float(np.median(out)), float(np.percentile(out, 90))


def _bench(name: str, design: Design, repeat: int) -> None:
    analyze(design)  # kernels and the present hull's model
    surface = HullSurface(vehicle_hull(design).mesh)
    nose = next(h for h in hull_handles(design.hull) if h.kind == "length").position_m[0]
    # Distinct sizes: every call builds a new hull; the analysis then finds it cached, as a preview does.
    xs = nose + np.linspace(0.001, 0.1, repeat)
    resized: list[Design] = []
    med, p90 = _times(
        lambda k: resized.append(resize_hull(design, "length", float(xs[k]), surface=surface)[0]), repeat
    )
    print(f"{name}: resize (hull, surface, re-seat)  median {med:.1f} ms, p90 {p90:.1f} ms")
    med, p90 = _times(lambda k: analyze(resized[k]), repeat)
    print(f"{name}: analysis of the resized vehicle  median {med:.1f} ms, p90 {p90:.1f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description="Time one preview of a hull-handle drag.")
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    base = load_preset("paper-oval-hover")
    _bench("oval", base, args.repeat)
    myring = Hull(
        shape="myring",
        nose_length_m=0.1,
        mid_length_m=0.3,
        tail_length_m=0.2,
        diameter_m=0.18,
        nose_exponent=2.0,
        tail_half_angle_rad=math.radians(20.0),
    )
    _bench("myring", dataclasses.replace(base, hull=myring), args.repeat)


if __name__ == "__main__":
    main()
