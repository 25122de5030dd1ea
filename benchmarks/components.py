"""Time what a component drag costs: the analysis with a component moved to a new place each call (its
placement against the hull is queried afresh), the verdict with its trim line, and a make-neutral proposal.

Usage: python benchmarks/components.py [--repeat 100]

Prints median and 90th-percentile times (ms) on the paper preset with a box component added; a thruster
drag leaves the components unchanged and so takes their placement from the cache.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze
from studio.vehicle.balance import make_neutral_and_level
from studio.vehicle.design import Design, PointMass
from studio.vehicle.verdict import verdict


def _with_pod(design: Design, x_m: float) -> Design:
    pod = PointMass("pod", 0.5, (x_m, 0.0, 0.03), kind="payload", shape="box", size_m=(0.08, 0.06, 0.04))
    spec = design.mass
    return dataclasses.replace(
        design, mass=dataclasses.replace(spec, mass_kg=spec.mass_kg + 0.5, components=(*spec.components, pod))
    )


def _times(fn, repeat: int) -> tuple[float, float]:
    out = []
    for k in range(repeat):
        t = time.perf_counter()
        fn(k)
        out.append((time.perf_counter() - t) * 1e3)
    return float(np.median(out)), float(np.percentile(out, 90))


def main() -> None:
    parser = argparse.ArgumentParser(description="Time a component drag, its verdict and a balance proposal.")
    parser.add_argument("--repeat", type=int, default=100)
    args = parser.parse_args()
    base = load_preset("paper-oval-hover")
    analyze(_with_pod(base, 0.0))  # hull model, kernels, caches
    xs = np.linspace(-0.1, 0.1, args.repeat)
    drag = [_with_pod(base, float(x)) for x in xs]
    med, p90 = _times(lambda k: analyze(drag[k]), args.repeat)
    print(f"analysis, component moved each call: median {med:.2f} ms, p90 {p90:.2f} ms")
    fixed = drag[0]
    med, p90 = _times(lambda k: analyze(fixed), args.repeat)
    print(f"analysis, components unchanged:     median {med:.2f} ms, p90 {p90:.2f} ms")
    analyses = [analyze(d) for d in drag]
    med, p90 = _times(lambda k: verdict(analyses[k]), args.repeat)
    print(f"verdict (trim, no battery):          median {med:.2f} ms, p90 {p90:.2f} ms")
    heavy = dataclasses.replace(fixed, mass=dataclasses.replace(fixed.mass, mass_kg=fixed.mass.mass_kg + 0.4))
    med, p90 = _times(lambda k: make_neutral_and_level(heavy), max(5, args.repeat // 10))
    print(f"make neutral and level (add foam):   median {med:.2f} ms, p90 {p90:.2f} ms")


if __name__ == "__main__":
    main()
