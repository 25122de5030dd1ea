"""How near the power report's least-power hover is to the least, and to what the simulator draws hovering.

Usage: python benchmarks/least_power_agreement.py [--layouts 200] [--seconds 20]

Over the random layouts of ``tests/report_reference.py`` (the presets' thrusters moved by up to 3 cm, some
turned, copied or dropped to N = 6..12; seeded), for every one whose hover the report holds:

- against a dense search of B's null space on the curves (``tests/test_power_allocation.py``'s
  ``_dense_minimum``, independent of the allocator), for the 8-thruster ones (a plane to search): how many
  the report is within 1.6 % of, and the largest gap;
- against the closed-loop simulator holding the vehicle still for ``--seconds`` (its mean power over the
  last quarter): how many draw within 2 % of the report, how many more and how many less, and by how much.

These are the figures ``docs/thrusters-and-power.md`` quotes (measured on main at 9d248db, and at 3562f29
before the report took its further starts at rest). They are not timings; the machine's load does not move
them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import scipy.linalg

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from studio.sim.simulate import simulate  # noqa: E402
from studio.vehicle.analysis import analyze  # noqa: E402
from studio.vehicle.performance import PowerLayout, steady_wrench  # noqa: E402
from tests import report_reference  # noqa: E402
from tests.test_power_allocation import _dense_minimum  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--layouts", type=int, default=report_reference.LAYOUTS)
    parser.add_argument("--seconds", type=float, default=20.0)
    args = parser.parse_args()
    randoms = [d for d in report_reference.designs() if d.name.startswith("random-")][: args.layouts]
    dense_gaps: list[float] = []
    sim_gaps: list[float] = []
    for design in randoms:
        a = analyze(design)
        hover = a.performance.hover
        if not hover.held or hover.total_power_w is None:
            continue
        lay = PowerLayout.of(a)
        if scipy.linalg.null_space(lay.B).shape[1] == 2:
            watts, _ = _dense_minimum(lay, steady_wrench(a, np.zeros(6)), np.zeros(6))
            dense_gaps.append(hover.total_power_w / watts - 1.0)
        run = simulate(a, duration_s=args.seconds, target=(0, 0, 0, 0, 0, 0))
        if run.power_w is None:
            continue
        steady = run.t_s >= 0.75 * args.seconds
        sim_gaps.append(float(np.mean(run.power_w[steady])) / hover.total_power_w - 1.0)
    d = np.array(dense_gaps)
    s = np.array(sim_gaps)
    print(f"{len(randoms)} random layouts of tests/report_reference.py, hover held by the report:")
    print(
        f"  report against a dense search of the null space ({d.size} with 8 thrusters): within 1.6 % on "
        f"{int(np.sum(d <= 0.016))}, above on {int(np.sum(d > 0.016))} (largest {100 * d.max():+.1f} %), "
        f"below by more than 1 % on {int(np.sum(d < -0.01))}"
    )
    print(
        f"  the simulator hovering {args.seconds:g} s against the report ({s.size} runs): within 2 % on "
        f"{int(np.sum(np.abs(s) <= 0.02))}, more on {int(np.sum(s > 0.02))} (up to {100 * s.max():.1f} %), "
        f"less on {int(np.sum(s < -0.02))} (up to {-100 * s.min():.1f} %)"
    )


if __name__ == "__main__":
    main()
