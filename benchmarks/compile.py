"""Measure the numba compile a cold cache costs, and how many type variants each kernel compiles in (issue 23).

Usage: python benchmarks/compile.py [--imports 5]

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
runs), which kernels compiled eagerly for declared signatures would lengthen. Figures move with the machine's other load: the load average is printed before
and after. Nothing is asserted (``tests/test_kernel_variants.py`` checks the variants).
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

from benchmarks._common import load_average

ROOT = Path(__file__).resolve().parent.parent
#: The modules whose import loads (or, on a cold cache, compiles) kernels with eager signatures.
IMPORTS = ("studio.vehicle.analysis", "studio.vehicle.performance", "studio.sim.closed_loop")


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(command: list[str], cache: str) -> tuple[float, float, str]:
    """Run ``command`` with ``NUMBA_CACHE_DIR=cache`` and this checkout first on the path; return its CPU
    time (s), wall time (s) and standard output. Raises CalledProcessError if it fails."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    cpu0, wall0 = _children_cpu_s(), time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--imports", type=int, default=5, help="warm-cache import timings, the least shown")
    parser.add_argument("--child", choices=("start", "variants", "imports"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        {"start": _child_start, "variants": _child_variants, "imports": _child_imports}[args.child]()
        return
    me = [sys.executable, str(Path(__file__).resolve())]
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
