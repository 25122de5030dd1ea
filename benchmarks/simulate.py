"""Time the 6-DoF simulator: the live loop, open-loop previews, and a batch of layouts.

Usage: python benchmarks/simulate.py [--repeat 20] [--allocation least-norm] [--closed-loop-only | --no-batch | --previews-only]

Prints seconds per simulated 10 s (dt 0.01 s, 8 thrusters) and the × real time, each beside its target
(issue 24), for
- the closed loop: pose tracking with the gain-scheduled controller and the bounded allocator every step,
  through ``simulate()`` with its result assembly, departure watch and stability summary (target ≥ 5000×),
  with each allocation (least power, the default, and least norm), and the compiled loop alone
  (``LoopRunner.run``) beside it, and their difference, the result assembly's share;
- the live studio's own chunked loop (``LiveSimulation.advance`` in 1/30 s frames), for comparison;
- an open-loop preview: a constant wrench allocated once, then integrated (target ≥ 20000×);
and the wall time of a batch of 1000 layouts × 10 s open loop, motion only and with the thrusters' energy
(target ≤ 0.5 s, ≥ 20000×), all on one core. Each figure is the median of ``--repeat`` runs; the
machine's other load moves them, so the load average is printed before and after, and the CPU time of
the process beside the wall time. Compilation is excluded (numba caches it on disk; the first call of a
fresh checkout pays it once).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks._common import load_average
from studio.io.presets import load_preset
from studio.physics.power_allocation import Allocation
from studio.sim.batch import preview_batch
from studio.sim.closed_loop import LoopRunner, command
from studio.sim.control import MODE_POSE, quaternion_from_rpy
from studio.sim.integrator import initial_state, run_open_loop
from studio.sim.model import SimModel
from studio.sim.simulate import simulate
from studio.vehicle.analysis import analyze


def _best(fn, repeat: int) -> tuple[float, float]:
    """(median wall time, median CPU time) of ``fn`` over ``repeat`` calls, after one warm-up call."""
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu))


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--layouts", type=int, default=1000)
    parser.add_argument(
        "--allocation",
        choices=("both", "least-power", "least-norm"),
        default="both",
        help="time the closed loop with this allocation only (default both)",
    )
    parser.add_argument(
        "--closed-loop-only",
        action="store_true",
        help="skip the live loop, the open-loop preview and the batch",
    )
    parser.add_argument(
        "--no-batch",
        action="store_true",
        help="skip the open-loop preview and the batch (the closed loops and the live loop only)",
    )
    parser.add_argument(
        "--previews-only",
        action="store_true",
        help="only the open-loop preview and the batch (no closed loop to compile on a fresh cache)",
    )
    args = parser.parse_args()
    analysis = analyze(load_preset())
    model = SimModel.from_analysis(analysis)
    n = model.n_thrusters

    print(f"before: {load_average()}")
    allocations: tuple[Allocation, ...] = ("least-power", "least-norm")
    if args.allocation != "both":
        allocations = (args.allocation,)
    if args.previews_only:
        allocations = ()
    for allocation in allocations:
        live, live_cpu = _best(
            functools.partial(
                simulate,
                analysis,
                duration_s=10.0,
                target=(1.0, 0.0, 0.0, 0.0, 0.0, 1.57),
                current_ned_m_s=(0.0, 0.4, 0.0),
                model=model,
                allocation=allocation,
            ),
            args.repeat,
        )
        print(
            f"closed loop, {allocation} (pose tracking + allocation every step, {n} thrusters, simulate()): "
            f"{live * 1e3:7.2f} ms per 10 s = {10.0 / live:6.0f}× real time (CPU {10.0 / live_cpu:6.0f}×; "
            f"target ≥ 5000×)"
        )
        runner = LoopRunner(
            model.with_current(np.array([0.0, 0.4, 0.0])), analysis.max_wrench, dt=0.01, allocation=allocation
        )
        pose = command(MODE_POSE, None, np.array([1.0, 0.0, 0.0]), quaternion_from_rpy(0.0, 0.0, 1.57))

        def loop_alone(runner=runner, pose=pose) -> None:
            runner.set_state(initial_state(n), t_s=0.0, energy_j=0.0)
            runner.workspace.integral[:] = 0.0
            runner.run(1000, pose)

        kernel, kernel_cpu = _best(loop_alone, args.repeat)
        print(
            f"  of which the compiled loop (LoopRunner.run):                  {kernel * 1e3:7.2f} ms per 10 s "
            f"= {10.0 / kernel:6.0f}× real time (CPU {10.0 / kernel_cpu:6.0f}×)"
        )
        share = live - kernel
        if share >= 0.0:
            print(
                f"  and the result assembly (simulate() less the loop, medians):   {share * 1e3:7.2f} ms per 10 s"
            )
        else:
            # The loop alone ran slower than simulate(): its runner carries the allocator's warm start (the
            # last split, the on-search flag) from one run's end into the next run's start, where simulate()
            # starts each run afresh (a likely cause, not measured), so the two medians cannot
            # split the time. Said in words rather than printed as a negative share.
            print(
                "  and the result assembly (simulate() less the loop, medians):   not resolved here: the loop "
                f"alone took {-share * 1e3:.2f} ms longer than simulate()"
            )
    if args.closed_loop_only:
        print(f"after:  {load_average()}")
        return

    from studio.ui.live import LiveSimulation

    def studio_loop() -> None:
        sim = LiveSimulation(analysis)
        sim.set_current(np.array([0.0, 0.4, 0.0]))
        sim.track(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.57]))
        for _ in range(300):
            sim.advance(1.0 / 30.0)

    if not args.previews_only:
        chunked, chunked_cpu = _best(studio_loop, max(3, args.repeat // 4))
        print(
            f"live studio loop (LiveSimulation.advance, 1/30 s frames):     {chunked * 1e3:7.2f} ms per 10 s "
            f"= {10.0 / chunked:8.0f}× real time (CPU {10.0 / chunked_cpu:6.0f}×)"
        )
    if args.no_batch:
        print(f"after:  {load_average()}")
        return

    from studio.sim.allocator import BoundedAllocator

    f_cmd = (
        BoundedAllocator.from_layout(
            model.b, model.f_min, model.f_max, reference_length_m=model.reference_length_m
        )
        .allocate(np.array([1.5, 0, 0, 0, 0, 0]))
        .thrust_n.reshape(1, -1)
    )
    states = np.empty((1001, 13 + n))
    x0 = initial_state(n)
    preview, preview_cpu = _best(
        lambda: run_open_loop(x0, f_cmd, np.zeros((1, 6)), 0.01, model.arrays, states), args.repeat
    )
    print(
        f"open-loop preview (constant wrench, allocated once):        {preview * 1e3:7.2f} ms per 10 s "
        f"= {10.0 / preview:8.0f}× real time (CPU {10.0 / preview_cpu:6.0f}×; target ≥ 20000×)"
    )

    rng = np.random.default_rng(0)
    base = load_preset()
    models = []
    for _ in range(args.layouts):
        thrusters = tuple(
            dataclasses.replace(t, position_m=tuple(np.add(t.position_m, rng.uniform(-0.01, 0.01, 3))))
            for t in base.thrusters
        )
        models.append(SimModel.from_analysis(analyze(dataclasses.replace(base, thrusters=thrusters))))
    for energy in (False, True):
        preview_batch(models[:2], np.array([1.5, 0, 0, 0, 0, 0]), duration_s=0.1, energy=energy)  # compile
        batches = []
        for _ in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            result = preview_batch(models, np.array([1.5, 0, 0, 0, 0, 0]), duration_s=10.0, energy=energy)
            batches.append((time.perf_counter() - t0, time.process_time() - c0))
        batch, batch_cpu = min(batches)
        what = "with the thrusters' energy" if energy else "motion only (energy=False)"
        print(
            f"batch of {args.layouts} layouts × 10 s open loop, {what}: {batch:6.3f} s wall, {batch_cpu:6.3f} s "
            f"CPU ({args.layouts * 10.0 / batch:6.0f}× real time, CPU {args.layouts * 10.0 / batch_cpu:6.0f}×; "
            f"{int((result.steps_done == 1000).sum())} completed; target ≤ 0.5 s, ≥ 20000×)"
        )
    print(f"after:  {load_average()}")


if __name__ == "__main__":
    main()
