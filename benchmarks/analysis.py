"""Time the analysis of a layout as the studio runs it: in full, per drag event, a drag's preview, the power report.

Usage: python benchmarks/analysis.py [--repeat 300] [--only report] [--reports 15]

Every figure is printed beside its target (issue 24), with the machine's load average before and after:
on the shared 2-core machine a load above 2 means other work took turns on the cores, and the figures
are then upper bounds (the minimum is printed too, as the least disturbed run, and the median of the
thread's CPU time, which does not count the turns other processes took).

The same code's figures move by up to 2x from one run to the next on this virtual machine, quiet or
loaded, in thread CPU time as much as in wall time (the host's other guests share its cores and caches):
the N = 8 drag measured 1.47-3.11 ms CPU median across runs of one tree within ten minutes, and the per-call
minimum moved far less (1.35-1.50 ms). So each run also times a fixed reference work (pure Python and
small numpy calls, thread CPU, best of 5) at start and end, printed beside the fastest this machine has
shown for it: a reference work well above that says the run was slowed; one near it does not prove the
run between was not (the slow spells come and go within a run). Compare old and new by alternating runs,
and by their minima as well as their medians.

Run it from the worktree root with ``PYTHONPATH=.`` to time that tree's ``studio`` (the script's own
directory comes first on ``sys.path``, so the installed, editable one is imported otherwise).

- **full analysis**, N = 4, 6, 8, 12 thrusters on the paper's hull: every content-keyed memo emptied before
  each call (``clear_caches``), the hull model kept (it is built once per hull, as in the studio).
- **drag analysis**: thruster 0 moves to a position not seen before on every call, the memos warm from the
  previous call, as in a drag: the unmoved thrusters' jet casts are reused, everything that depends on B
  is computed (B changed).
- **release**: the layout of the last preview analysed again (the drag's release, an undo, a new tab): all
  of the thrust block comes from the memo.
- **drag of a component**: one of the preset's components moves (mass, CG, inertia and trim change; B and
  the thrust limits do not, so the thrust block comes from the memo).
- **drag preview** (paper preset, 8 thrusters): what the server computes per gizmo event — slide the
  thruster onto the hull (``studio.geometry.surface.slide``, the stand-off measured each time, and measured
  once at the drag's start as ``slide(offset_m=…)`` allows and the studio does: ``studio.ui.studio_drags``),
  the design edit, the analysis and the verdict's HTML; then the slide alone, both ways.
- **power report** of the paper preset (``Analysis.performance``, on first use): with every memo emptied,
  after a drag (thruster 0 moved, memos warm) and for a layout seen before (a release, an undo, a new tab);
  the least-power solves it makes, and its parts after a drag (hover, each current, the speeds, the thrust
  left, the three top-speed searches and how many speeds each tests). ``--only report`` times it alone, to
  alternate an old and a new tree quickly (``PYTHONPATH=<tree> python benchmarks/analysis.py --only report``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from collections.abc import Sequence

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from studio.geometry.surface import HullSurface, slide
from studio.io.presets import load_preset
from studio.ui.panels.verdict import verdict_html
from studio.vehicle import analysis as analysis_module
from studio.vehicle import edits
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design, Thruster

# The same script measures the studio before its content memos (issue 24), where every call is a full one.
clear_caches = getattr(analysis_module, "clear_caches", lambda: None)


#: The fastest thread-CPU times of ``reference_work`` seen on this machine (ms: Python, numpy), 2026-12-24
#: (stop 32: 6.8 / 28.5 at load 4-5, below the 10.8 / 41.6 seen before it).
FASTEST_REFERENCE_MS = (6.8, 28.5)


def reference_work() -> tuple[float, float]:
    """Return the best of 5 thread-CPU times (ms) of a fixed pure-Python loop and a fixed loop of small
    numpy calls (the mix the analysis is made of): the machine's speed at the time of the run."""

    def python_loop() -> int:
        total = 0
        for i in range(200_000):
            total += i * i
        return total

    def numpy_loop() -> None:
        a, b = np.ones(6), np.ones((6, 8))
        for _ in range(20_000):
            np.maximum(b.T @ a, 0.0)

    best = [math.inf, math.inf]
    for _ in range(5):
        for k, work in enumerate((python_loop, numpy_loop)):
            start = time.thread_time()
            work()
            best[k] = min(best[k], time.thread_time() - start)
    return best[0] * 1e3, best[1] * 1e3


def machine_line(when: str) -> str:
    """The load average and the reference work's times at ``when`` (start, end), beside the fastest seen."""
    load = os.getloadavg()
    py_ms, np_ms = reference_work()
    fast_py, fast_np = FASTEST_REFERENCE_MS
    return (
        f"load average (1, 5, 15 min) at {when}: {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f}; {os.cpu_count()} cores; "
        f"reference work {py_ms:.1f} ms Python, {np_ms:.1f} ms numpy (fastest seen {fast_py:g} / {fast_np:g}: "
        f"x{py_ms / fast_py:.2f} / x{np_ms / fast_np:.2f})"
    )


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


def nudged(design: Design, k: int) -> Design:
    """``design`` with thruster 0 moved by k µm along x (a position no earlier call saw)."""
    t0 = design.thrusters[0]
    moved = dataclasses.replace(t0, position_m=(t0.position_m[0] + 1e-6 * (k + 1), *t0.position_m[1:]))
    return dataclasses.replace(design, thrusters=(moved, *design.thrusters[1:]))


def component_moved(design: Design, k: int) -> Design:
    """``design`` with its first component moved by k µm along x (mass and CG change, B does not)."""
    c = design.mass.components[0]
    moved = dataclasses.replace(c, position_m=(c.position_m[0] + 1e-6 * (k + 1), *c.position_m[1:]))
    spec = dataclasses.replace(design.mass, components=(moved, *design.mass.components[1:]))
    return dataclasses.replace(design, mass=spec)


class Timing(float):
    """Wall-clock seconds of one call, with the thread's CPU seconds beside them (``cpu``): under load the
    wall clock counts the turns other processes took on the core, the thread's CPU time does not (caches
    shared with them still slow it a little)."""

    cpu: float


def line(label: str, times: Sequence[float], target: str) -> None:
    ms = np.asarray(times) * 1e3
    cpu = np.asarray([getattr(t, "cpu", math.nan) for t in times]) * 1e3
    print(
        f"  {label:<44s} {np.median(ms):7.3f} ms median, {np.percentile(ms, 90):7.3f} p90, "
        f"{ms.min():7.3f} min; CPU {np.median(cpu):7.3f} median   target {target}"
    )


def timed(call, before=None) -> Timing:
    """Return the wall-clock time of ``call()``, its thread CPU time in ``.cpu``."""
    if before is not None:
        before()
    start_cpu = time.thread_time()
    start = time.perf_counter()
    call()
    out = Timing(time.perf_counter() - start)
    out.cpu = time.thread_time() - start_cpu
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--repeat", type=int, default=300)
    parser.add_argument(
        "--only", choices=("report",), help="time the power report alone (old and new alternated quickly)"
    )
    parser.add_argument("--reports", type=int, help="power reports per figure (default: repeat / 20, >= 5)")
    args = parser.parse_args()
    repeat = args.repeat
    print(machine_line("start"))
    if args.only == "report":
        power_report(load_preset(), args.reports or max(repeat // 20, 5))
        print(machine_line("end"))
        return
    if not hasattr(analysis_module, "clear_caches"):
        print("this studio keeps no analysis by content: 'full', 'drag' and 'release' are all full analyses")
    base = load_preset()
    targets = {8: "<= 0.5 ms", 12: "<= 1 ms"}
    print(f"analysis per layout ({repeat} calls each)")
    for n in (4, 6, 8, 12):
        design = dataclasses.replace(base, thrusters=ring_layout(n))
        analyze(design)  # the hull model and numpy's paths
        layouts = [nudged(design, k) for k in range(2 * repeat)]
        full = [timed(lambda d=d: analyze(d), clear_caches) for d in layouts[:repeat]]
        drag = [timed(lambda d=d: analyze(d)) for d in layouts[repeat:]]
        last = layouts[-1]
        release = [timed(lambda d=last: analyze(d)) for _ in range(repeat)]
        carried = [component_moved(last, k) for k in range(repeat)]
        component = [timed(lambda d=d: analyze(d)) for d in carried]
        rank = analyze(last).allocation.rank
        line(f"N = {n:2d} full (memos emptied), rank {rank}", full, targets.get(n, "-"))
        line(f"N = {n:2d} drag (one thruster moved)", drag, targets.get(n, "-"))
        line(f"N = {n:2d} release (layout seen before)", release, "-")
        line(f"N = {n:2d} drag of a component (B unchanged)", component, "-")

    a0 = analyze(base)
    surface = HullSurface(a0.hull.mesh)
    t = base.thrusters[0]
    start_p, start_d = np.array(t.position_m), np.array(t.direction)
    offset = surface.offset_of(start_p)
    rng = np.random.default_rng(0)
    targets_m = [start_p + rng.normal(0.0, 0.01, 3) for _ in range(repeat)]

    def preview(p: np.ndarray, offset_m: float | None) -> None:
        position, direction = slide(surface, start_p, start_d, p, mode="free", offset_m=offset_m)
        moved, _ = edits.move_thruster(base, t.name, position, direction, mirror=False)
        verdict_html(analyze(moved))

    for p in targets_m[:10]:
        preview(p, None)
    print(f"drag preview of {base.name} ({len(base.thrusters)} thrusters: slide + edit + analysis + verdict)")
    line(
        "stand-off measured per event",
        [timed(lambda p=p: preview(p, None)) for p in targets_m],
        "<= 3 ms",
    )
    line(
        "stand-off measured at the drag's start (studio)",
        [timed(lambda p=p: preview(p, offset)) for p in targets_m],
        "<= 3 ms",
    )
    line(
        "of which the slide alone (per event)",
        [timed(lambda p=p: slide(surface, start_p, start_d, p, mode="free")) for p in targets_m],
        "-",
    )
    line(
        "of which the slide alone (stand-off given)",
        [
            timed(lambda p=p: slide(surface, start_p, start_d, p, mode="free", offset_m=offset))
            for p in targets_m
        ],
        "-",
    )

    power_report(base, args.reports or max(repeat // 20, 5))
    print(machine_line("end"))


def power_report(base: Design, reports: int) -> None:
    """Time the power report of ``base``: memos emptied, after a drag, the layout seen before."""
    _ = analyze(base).performance  # compile and warm
    times = []
    for _ in range(reports):
        clear_caches()
        fresh = analyze(base)
        times.append(timed(lambda fresh=fresh: fresh.performance))
    print("power report (hover, 3 currents, 3 speeds, thrust left, top speeds)")
    line(f"{base.name}, memos emptied", times, "<= 3 ms")
    # After a drag: thruster 0 moved 0.1 mm further on each call, the memos warm from the previous layout
    # (the unmoved thrusters' power-table branches are reused; B changed, so every case is held afresh).
    dragged = [analyze(nudged(base, 100 * k + 100)) for k in range(len(times))]
    line(f"{base.name}, after a drag", [timed(lambda a=a: a.performance) for a in dragged], "<= 3 ms")
    # What the least-power allocator (``studio.physics.power_allocation.least_power``) costs of that: its
    # calls counted and timed (thread CPU) through the name the report calls, on further dragged layouts.
    from studio.vehicle import performance as performance_module

    solves: list[float] = []
    least_power = performance_module.least_power

    def counted(*args, **kwargs):
        start = time.thread_time()
        out = least_power(*args, **kwargs)
        solves.append(time.thread_time() - start)
        return out

    performance_module.least_power = counted
    try:
        more = [analyze(nudged(base, 100 * k + 50)) for k in range(len(times))]
        reports = [timed(lambda a=a: a.performance) for a in more]
    finally:
        performance_module.least_power = least_power
    if solves:
        per_report = len(solves) / len(reports)
        print(
            f"  of which least_power: {per_report:.0f} calls per report, {np.median(solves) * 1e6:.0f} us median "
            f"per call, {sum(solves) / len(reports) * 1e3:.1f} ms of the {np.median(reports) * 1e3:.1f} ms median "
            "report (the allocator's own floor: studio.physics.power_allocation)"
        )
    print("  per part after a drag (CPU median; the currents' and speeds' equal flows are held once):")
    parts, tests = report_parts(base, len(times))
    for label, cpu in parts.items():
        print(f"    {label:<42s} {np.median(cpu) * 1e3:7.3f} ms CPU median, {min(cpu) * 1e3:7.3f} min")
    print(f"    (each top-speed search tests {tests:.1f} speeds)")
    seen = [analyze(base) for _ in range(len(times))]  # a release, an undo, a new tab: the layout seen before
    _ = seen[0].performance
    line(f"{base.name}, layout seen before", [timed(lambda a=a: a.performance) for a in seen[1:]], "-")


def report_parts(base: Design, reports: int) -> tuple[dict[str, list[float]], float]:
    """Thread-CPU seconds of each part of the report after a drag, in the report's order: hover, the
    currents, the speeds, the thrust left, the top speeds; and how many speeds each top-speed search tests."""
    from studio.vehicle import performance as pm

    parts: dict[str, list[float]] = {}
    tests: list[float] = []

    def part(label: str, call, *args) -> None:
        start = time.thread_time()
        call(*args)
        parts.setdefault(label, []).append(time.thread_time() - start)

    wrenches = 0
    steady = pm.steady_wrench

    def counted(*args):
        nonlocal wrenches
        wrenches += 1
        return steady(*args)

    def cases(
        a: Analysis, lay: pm.PowerLayout, memo: dict, kind: pm.CaseKind, speeds: Sequence[float]
    ) -> None:
        for u in speeds:
            pm.power_case(a, kind, kind, u, _layout=lay, _memo=memo)

    def thrust_left(lay: pm.PowerLayout, speeds: Sequence[float]) -> None:
        for u in speeds:
            f_min, f_max, _, _ = lay.limits_at(np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0]))
            pm._surge_capacity(lay.B, f_min, f_max, lay.reference_length_m)

    def top_speeds(a: Analysis, lay: pm.PowerLayout) -> None:
        for axis in range(3):
            pm._search_top_speed(a, lay, axis)

    for k in range(reports):
        a = analyze(nudged(base, 100 * k + 70))
        lay = pm.PowerLayout.of(a)
        memo: dict = {}
        s = a.design.analysis
        part("hover", cases, a, lay, memo, "hover", (0.0,))
        for u in s.currents_m_s:
            part(f"current {u:g} m/s", cases, a, lay, memo, "station-keeping", (u,))
        part(
            f"speeds {', '.join(f'{u:g}' for u in s.speeds_m_s)} m/s",
            cases,
            a,
            lay,
            memo,
            "transit",
            s.speeds_m_s,
        )
        part("thrust left", thrust_left, lay, s.speeds_m_s)
        pm.steady_wrench = counted
        try:
            before = wrenches
            part("top speeds (3 searches)", top_speeds, a, lay)
        finally:
            pm.steady_wrench = steady
        tests.append((wrenches - before) / 3)
    return parts, float(np.mean(tests))


if __name__ == "__main__":
    main()
