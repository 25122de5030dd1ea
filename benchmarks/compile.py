"""Measure the numba compile a cold cache costs, and how many type variants each kernel compiles in (issue 23).

Usage: python benchmarks/compile.py [--imports 5] [--groups [GROUP ...]] [--root CHECKOUT] [--top 8]

Prints, each on a fresh ``NUMBA_CACHE_DIR`` in a child process of its own:
- the studio's own cold start: ``analyze(load_preset())`` and its power report (``Analysis.performance``),
  the CPU and wall time of the whole child (interpreter start and imports included);
- the simulator's warm-up compile, ``python -m studio.ui.warmup`` as the studio starts it (its CPU and
  wall time, and the CPU it reports itself);
- everything the studio runs (the warm-up exercise on the default preset, ``analyze`` and the power report
  of every preset), its CPU and wall time, and the kernels it compiled with the number of type variants
  (signatures) of each, those with more than one listed with their signatures (a fresh cache, as a kernel
  loaded from the cache does not show the variants of the kernels it calls);
and, on the warm-up's cache, the time to import the modules that define kernels (the least of ``--imports``
runs), which kernels compiled eagerly for declared signatures would lengthen. Figures move with the machine's
other load: the load average is printed before and after. Nothing is asserted
(``tests/test_kernel_variants.py`` checks the variants).

With ``--groups`` it prints instead the cold compile of each group of kernels (``GROUPS``: the batch preview
motion-only and with energy, the open loop, the warm-up's exercise, the frozen closed loop that
``tests/test_least_power_tuples.py`` compiles), each in a child of its own on a fresh cache after the
analysis of every preset (whose compile is not counted): the CPU the group's first call took, of it the
share in LLVM (numba's ``llvm_lock``), and the kernels that took most, each by its own compile (the CPU of
the kernels it called, compiled while it was typed, is theirs). ``--root`` compiles another checkout's
``studio`` (an older commit's worktree), to compare what grew.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np
from numba.core.event import Event, Listener

from benchmarks._common import load_average

ROOT = Path(__file__).resolve().parent.parent
#: The modules whose import loads (or, on a cold cache, compiles) kernels with eager signatures.
IMPORTS = ("studio.vehicle.analysis", "studio.vehicle.performance", "studio.sim.closed_loop")
#: The kernel groups ``--groups`` compiles, each alone on a fresh cache: name → what its first call runs.
GROUPS = {
    "batch-motion": "preview_batch of every preset, energy=False",
    "batch-energy": "preview_batch of every preset, with the thrusters' energy",
    "open-loop": "run_open_loop of the default preset",
    "warm-up": "the simulator warm-up's exercise (studio.ui.warmup.exercise), the closed loop's every drive",
    "frozen": "tests/frozen_closed_loop.run_closed_loop, least power, after the studio's own loop compiled",
}


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(command: list[str], cache: str, root: Path = ROOT) -> tuple[float, float, str]:
    """Run ``command`` with ``NUMBA_CACHE_DIR=cache`` in ``root`` (a checkout) and with it first on the path;
    return its CPU time (s), wall time (s) and standard output. Raises CalledProcessError if it fails."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(root), PYTHONUNBUFFERED="1")
    cpu0, wall0 = _children_cpu_s(), time.perf_counter()
    done = subprocess.run(command, cwd=root, env=env, capture_output=True, text=True, check=False)
    wall, cpu = time.perf_counter() - wall0, _children_cpu_s() - cpu0
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        raise subprocess.CalledProcessError(done.returncode, command)
    return cpu, wall, done.stdout


def _child_start() -> None:
    """The studio's own cold start: the default preset analysed, with its power report."""
    from studio.io.presets import load_preset
    from studio.vehicle.analysis import analyze

    _ = analyze(load_preset()).performance


def _child_variants() -> None:
    """Run what the studio runs, then print every kernel's signatures as JSON (name → list of str)."""
    from studio.io.presets import load_preset, preset_names
    from studio.ui.warmup import exercise
    from studio.vehicle.analysis import analyze
    from tests.kernel_variants import compiled_dispatchers

    exercise(analyze(load_preset()))
    for name in preset_names():
        _ = analyze(load_preset(name)).performance
    found = {name: [str(s) for s in d.signatures] for name, d in compiled_dispatchers().items()}
    print(json.dumps(found))


def _child_imports() -> None:
    """Print the wall time (s) of importing ``IMPORTS`` in this fresh process."""
    import importlib

    import studio  # the package's own import (the stale-cache check) is not the kernels' share

    del studio
    t0 = time.perf_counter()
    for name in IMPORTS:
        importlib.import_module(name)
    print(time.perf_counter() - t0)


class _CompileCpu(Listener):
    """A numba event listener: the CPU each dispatcher's compile took by itself (less the compiles it
    started, of the kernels it calls) and of that the CPU in LLVM (``numba:llvm_lock``)."""

    def __init__(self) -> None:
        self.own: dict[str, float] = {}
        self.llvm: dict[str, float] = {}
        self._stack: list[list] = []  # [name, start CPU, CPU of nested compiles]
        self._llvm_start = 0.0

    def on_start(self, event: Event) -> None:
        now = time.process_time()
        if event.kind == "numba:llvm_lock":
            self._llvm_start = now
            return
        d = event.data["dispatcher"]
        self._stack.append([f"{d.py_func.__module__}.{d.py_func.__qualname__}", now, 0.0])

    def on_end(self, event: Event) -> None:
        now = time.process_time()
        if event.kind == "numba:llvm_lock":
            if self._stack:
                name = self._stack[-1][0]
                self.llvm[name] = self.llvm.get(name, 0.0) + now - self._llvm_start
            return
        name, start, nested = self._stack.pop()
        self.own[name] = self.own.get(name, 0.0) + now - start - nested
        if self._stack:
            self._stack[-1][2] += now - start


def _child_group(group: str) -> None:
    """Compile ``group`` (``GROUPS``) after analysing every preset; print one line of JSON: its CPU, its
    LLVM CPU and each dispatcher's own compile CPU."""
    # The checkout to compile is the child's working folder (``--root``), ahead of this script's own.
    sys.path.insert(0, os.getcwd())
    from numba.core import event

    from studio.io.presets import load_preset, preset_names
    from studio.sim.model import SimModel
    from studio.vehicle.analysis import analyze

    analyses = [analyze(load_preset(name)) for name in preset_names()]
    models = [SimModel.from_analysis(a) for a in analyses]
    wrench = np.array([1.5, 0.0, 0.0, 0.0, 0.0, 0.2])
    if group == "frozen":
        from studio.sim.closed_loop import LoopRunner, command, new_trace
        from studio.sim.control import MODE_POSE, quaternion_from_rpy
        from tests import frozen_closed_loop as old

        model = models[0].with_current(np.array([0.0, 0.4, 0.0]))
        runner = LoopRunner(model, analyses[0].max_wrench, dt=0.01, allocation="least-power")
        pose = command(MODE_POSE, None, np.array([1.0, 0.0, 0.0]), quaternion_from_rpy(0.0, 0.0, 1.2))
        runner.run(1, pose)

        def first() -> None:
            old.run_closed_loop(
                runner.x.copy(),
                0.01,
                pose,
                model.arrays,
                runner.controller,
                runner.allocator,
                old.new_workspace(model.n_thrusters),
                new_trace(1, model.n_thrusters),
            )
    elif group == "warm-up":
        from studio.ui.warmup import exercise

        def first() -> None:
            exercise(analyses[0])
    elif group == "open-loop":
        from studio.sim.integrator import initial_state, run_open_loop

        n = models[0].n_thrusters

        def first() -> None:
            states = np.empty((11, 13 + n))
            f_cmd = np.full((1, n), 1.0)
            run_open_loop(initial_state(n), f_cmd, np.zeros((1, 6)), 0.01, models[0].arrays, states)
    else:
        from studio.sim.batch import preview_batch

        def first() -> None:
            preview_batch(models, wrench, duration_s=0.1, energy=group == "batch-energy")

    listener = _CompileCpu()
    event.register("numba:compile", listener)
    event.register("numba:llvm_lock", listener)
    cpu0 = time.process_time()
    first()
    cpu = time.process_time() - cpu0
    print(json.dumps({"cpu": cpu, "llvm": sum(listener.llvm.values()), "own": listener.own}))


def _groups(me: list[str], names: list[str], root: Path, top: int) -> None:
    """Print each group's cold compile (``_child_group``), alone on a fresh cache, for ``root``'s studio."""
    print(f"cold compile per kernel group, studio of {root}; before: {load_average()}")
    for name in names:
        with tempfile.TemporaryDirectory() as cache:
            _, wall, out = _run([*me, "--child", "group", "--group", name], cache, root)
        found = json.loads(out.splitlines()[-1])
        print(
            f"{name:13s} {found['cpu']:6.1f} s CPU (LLVM {found['llvm']:5.1f} s), {wall:5.1f} s wall "
            f"for the child; {GROUPS[name]}"
        )
        for kernel, cpu in sorted(found["own"].items(), key=lambda item: -item[1])[:top]:
            print(f"      {cpu:6.1f} s  {kernel}")
    print(f"after: {load_average()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--imports", type=int, default=5, help="warm-cache import timings, the least shown")
    parser.add_argument(
        "--groups",
        nargs="*",
        choices=tuple(GROUPS),
        help="only the cold compile of these kernel groups (all when none is named), each on a fresh cache",
    )
    parser.add_argument("--root", type=Path, default=ROOT, help="the checkout whose studio --groups compiles")
    parser.add_argument("--top", type=int, default=8, help="kernels listed per group")
    parser.add_argument("--child", choices=("start", "variants", "imports", "group"), help=argparse.SUPPRESS)
    parser.add_argument("--group", choices=tuple(GROUPS), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child == "group":
        _child_group(args.group)
        return
    if args.child is not None:
        {"start": _child_start, "variants": _child_variants, "imports": _child_imports}[args.child]()
        return
    me = [sys.executable, str(Path(__file__).resolve())]
    if args.groups is not None:
        _groups(me, args.groups or list(GROUPS), args.root.resolve(), args.top)
        return
    print(f"before: {load_average()}")
    with (
        tempfile.TemporaryDirectory() as start_cache,
        tempfile.TemporaryDirectory() as warm_cache,
        tempfile.TemporaryDirectory() as all_cache,
    ):
        cpu, wall, _ = _run([*me, "--child", "start"], start_cache)
        print(f"studio cold start (analyze + power report, fresh cache): {cpu:.1f} s CPU, {wall:.1f} s wall")
        cpu, wall, out = _run([sys.executable, "-m", "studio.ui.warmup"], warm_cache)
        said = next((line.split()[1] for line in out.splitlines() if line.startswith("cpu ")), "?")
        print(
            f"simulator warm-up child (python -m studio.ui.warmup, fresh cache): {cpu:.1f} s CPU "
            f"({said} s by its own count), {wall:.1f} s wall"
        )
        print(f"after the compiles: {load_average()}")
        cpu, wall, out = _run([*me, "--child", "variants"], all_cache)
        variants: dict[str, list[str]] = json.loads(out.splitlines()[-1])
        print(
            "everything the studio runs (the warm-up exercise, analyze + power report of every preset, "
            f"fresh cache): {cpu:.1f} s CPU, {wall:.1f} s wall"
        )
        compiled = {name: sigs for name, sigs in variants.items() if sigs}
        several = {name: sigs for name, sigs in compiled.items() if len(sigs) > 1}
        print(
            f"kernels compiled: {len(compiled)} of {len(variants)}, "
            f"{sum(map(len, compiled.values()))} variants in all; with more than one variant: {len(several)}"
        )
        for name, sigs in sorted(compiled.items(), key=lambda item: (-len(item[1]), item[0])):
            print(f"  {len(sigs)}  {name}")
            if len(sigs) > 1:
                for sig in sigs:
                    print(f"        {sig}")
        timings = [float(_run([*me, "--child", "imports"], warm_cache)[2]) for _ in range(args.imports)]
        print(
            f"import of {', '.join(IMPORTS)} on the warm cache: {min(timings) * 1000:.0f} ms "
            f"(least of {len(timings)}; median {sorted(timings)[len(timings) // 2] * 1000:.0f} ms)"
        )
    print(f"after: {load_average()}")


if __name__ == "__main__":
    main()
