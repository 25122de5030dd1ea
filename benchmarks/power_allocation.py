"""Time ``allocate_least_power``, the least-power allocation every control step runs (issue 21).

Usage: python benchmarks/power_allocation.py [--repeat 2000]

Prints microseconds per call, the median of ``--repeat`` calls after a warm-up, for
- hover at rest (the heavy paper oval of issue 21: no branch starts with a step), cold and warm-started;
- station keeping against 0.4 m/s on the heavy ROV (the stepped branches' on/off search runs), cold and
  warm-started, the tables at the inflow built inside the timing as the simulator builds them each step;
and the simulator's wall time per step of a 60 s station-keeping run (``simulate``), for comparison.
The machine's other load moves the figures: the load average is printed with them. Compilation is
excluded (numba caches it on disk).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from studio.io.presets import load_preset
from studio.physics.power_allocation import (
    DEFAULT_MAX_OUTER,
    DEFAULT_REGULARIZATION,
    DEFAULT_TOLERANCE,
    allocate_least_power,
    inflow_tables,
    least_power_fwork_size,
    least_power_iwork_size,
    power_tables,
)
from studio.sim.model import SimModel
from studio.sim.simulate import simulate
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Battery, Electrical
from studio.vehicle.performance import PowerLayout, steady_wrench


def _heavy_oval():
    d = load_preset("paper-oval-hover")
    comps = tuple(c for c in d.mass.components if c.name != "battery")
    old = next(c for c in d.mass.components if c.name == "battery")
    battery = Battery(
        energy_wh=200.0, voltage_v=14.8, mass_kg=old.mass_kg, volume_m3=0.0, position_m=old.position_m
    )
    return analyze(
        dataclasses.replace(
            d,
            thrusters=tuple(dataclasses.replace(t, model="T200") for t in d.thrusters),
            mass=dataclasses.replace(d.mass, mass_kg=d.mass.mass_kg + 0.4, components=comps),
            electrical=Electrical(battery=battery),
        )
    )


def _time(a, nu: np.ndarray, repeat: int, warm: bool) -> tuple[float, int]:
    """(median µs per call, passes of the last call) for the steady wrench at ν_r, as the loop calls it."""
    lay = PowerLayout.of(a)
    arrays = SimModel.from_analysis(a).arrays
    B = np.ascontiguousarray(lay.B)
    n = B.shape[1]
    inv_l2 = 1.0 / lay.reference_length_m**2
    weights = np.array([1.0, 1.0, 1.0, inv_l2, inv_l2, inv_l2])
    f_min, f_max, va_f, _ = lay.limits_at(nu)
    tau = steady_wrench(a, nu)
    rest_n, rest_w, rest_full = arrays.power_command_n, arrays.power_w, arrays.power_full_n
    m = rest_n.shape[2] + 1
    tn, tw, full = np.empty((n, 2, m)), np.empty((n, 2, m)), np.empty((n, 2))
    f, split, state = np.zeros(n), np.zeros(2 * n), np.zeros(2 * n, dtype=np.int64)
    fwork = np.zeros(least_power_fwork_size(n))
    iwork = np.full(least_power_iwork_size(n), -1, dtype=np.int64)
    # The tables as the kernel takes them: read-only views of the arrays ``inflow_tables`` writes.
    tables = power_tables(tn, tw, full)
    times = []
    passes = 0
    for k in range(repeat + 1):
        if not warm:
            split[:] = 0.0
        t0 = time.perf_counter()
        inflow_tables(rest_n, rest_w, rest_full, arrays.inflow_gain, va_f, tn, tw, full)
        passes = allocate_least_power(
            B,
            weights,
            DEFAULT_REGULARIZATION,
            f_min,
            f_max,
            tau,
            tables,
            f,
            split,
            state,
            fwork,
            iwork,
            DEFAULT_MAX_OUTER,
            DEFAULT_TOLERANCE,
            0.0,
            True,
        )
        if k:
            times.append(time.perf_counter() - t0)
    return 1e6 * float(np.median(times)), passes


def main() -> None:
    parser = argparse.ArgumentParser(description="Time allocate_least_power.")
    parser.add_argument("--repeat", type=int, default=2000)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    oval = _heavy_oval()
    rov = analyze(load_preset("vectored-8-heavy-rov"))
    current = np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.0])
    for label, a, nu in (("hover, heavy oval", oval, np.zeros(6)), ("0.4 m/s, heavy ROV", rov, current)):
        for warm in (False, True):
            us, passes = _time(a, nu, args.repeat, warm)
            print(f"{label:20s} {'warm' if warm else 'cold'}: {us:7.1f} µs per call ({passes} passes)")
    run = simulate(rov, duration_s=1.0, target=(0, 0, 0, 0, 0, 0), current_ned_m_s=(-0.4, 0.0, 0.0))
    t0 = time.perf_counter()
    run = simulate(rov, duration_s=60.0, target=(0, 0, 0, 0, 0, 0), current_ned_m_s=(-0.4, 0.0, 0.0))
    wall = time.perf_counter() - t0
    steps = run.t_s.size - 1
    print(f"simulate, heavy ROV, 60 s against 0.4 m/s: {1e6 * wall / steps:.1f} µs per step ({steps} steps)")


if __name__ == "__main__":
    main()
