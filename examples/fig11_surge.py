"""The source paper's Fig. 11: 1.5 N of surge thrust against a 0.4 m/s opposing current.

Usage: python examples/fig11_surge.py [--thrust-n 1.5] [--current-m-s -0.4] [--duration-s 30]

The paper's oval hover vehicle (preset paper-oval-hover) pushes 1.5 N forward into a current of 0.4 m/s
that flows against it (NED x = −0.4 m/s). The paper finds it settles at +0.18 m/s over ground, i.e. 0.58 m/s
through the water, where the surge drag d_l·u_r + d_q·u_r² equals the thrust (its Eq. 11). This script
runs the case three ways and prints each steady speed over ground:

- the full 6-DoF model (``studio.sim.simulate``) with the attitude held, the thrusters' bounded allocation,
  lag and current all in, averaged over the last second;
- the paper's own 1-DoF surge model (``studio.sim.SurgeModel``), integrated by RK4;
- the closed form of the 1-DoF steady state (``steady_surge_speed``).

The CLI runs the same 6-DoF case: ``auv-studio simulate --preset paper-oval-hover --duration 30
--wrench 1.5,0,0,0,0,0 --hold-attitude --current -0.4,0,0``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from studio.io.presets import load_preset
from studio.sim.simulate import simulate
from studio.sim.surge_1dof import SurgeModel, steady_surge_speed
from studio.vehicle.analysis import analyze

#: The paper's figure: steady speed over ground, m/s.
PAPER_FIG_11_M_S = 0.18


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--thrust-n", type=float, default=1.5, help="surge thrust, N (default 1.5)")
    parser.add_argument(
        "--current-m-s", type=float, default=-0.4, help="current along NED x, m/s (default −0.4: opposing)"
    )
    parser.add_argument("--duration-s", type=float, default=30.0, help="simulated time, s (default 30)")
    args = parser.parse_args(argv)

    a = analyze(load_preset("paper-oval-hover"))
    run = simulate(
        a,
        duration_s=args.duration_s,
        wrench=[args.thrust_n, 0.0, 0.0, 0.0, 0.0, 0.0],
        hold_attitude=True,
        current_ned_m_s=(args.current_m_s, 0.0, 0.0),
    )
    last_second = run.t_s >= run.t_s[-1] - 1.0
    full_u = float(np.mean(run.velocity_body[last_second, 0]))
    surge = SurgeModel.from_analysis(a)
    _, one_dof_u, one_dof_x = surge.simulate(
        thrust_n=args.thrust_n, current_m_s=args.current_m_s, duration_s=args.duration_s
    )
    steady = steady_surge_speed(surge, args.thrust_n, args.current_m_s)

    print(f"vehicle: {a.design.name}, {args.thrust_n:g} N surge against a {args.current_m_s:+g} m/s current")
    print(f"6-DoF model, attitude held: {full_u:+.4f} m/s over ground after {args.duration_s:g} s")
    print(
        f"paper's 1-DoF model (RK4): {float(one_dof_u[-1]):+.4f} m/s over ground after {args.duration_s:g} s"
    )
    print(f"1-DoF steady state (closed form): {steady:+.4f} m/s over ground")
    print(f"through the water: {steady - args.current_m_s:+.4f} m/s")
    print(
        f"distance made good: 6-DoF {float(run.position_m[-1, 0]):+.3f} m, 1-DoF {float(one_dof_x[-1]):+.3f} m"
    )
    print(f"paper's Fig. 11: {PAPER_FIG_11_M_S:+.2f} m/s")
    print(f"warnings: {len(run.warnings)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
