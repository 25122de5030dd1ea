"""Record a digest of every number of the power report, to hold a faster report to the same bits.

Usage: python tests/report_reference.py   (from the root of the tree whose report is the reference; writes
tests/data/report_reference.json, or the path given as the first argument)

First run on main at fdafa33 (issue 24, report32: the report's Python around the least-power kernel made
cheaper, every number kept); recorded again when the report gained its level fields (``PowerCase.level``,
``Performance.level_limit``), whose old digests the new report gave with those fields left out. Recorded
again when the report took its further least-power starts at rest too (stop 34): the hover case of 92
of the random layouts fell (by up to 18 %), none rose, and every other digest was the same. For every
preset and for ``LAYOUTS`` random layouts (the presets' thrusters moved by up to 3 cm, some turned by ~10°,
copied or dropped to N = 6..12, ``random_design``) it records a SHA-256 of the report (``report_digest``: its JSON, every float by its shortest exact repr, and the bytes of
every array) with the least-power allocation and with least-norm. The JSON holds the digests only.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from studio.io.presets import load_preset, preset_names
from studio.vehicle.analysis import analyze, clear_caches
from studio.vehicle.design import Design
from studio.vehicle.performance import Performance, performance

PATH = Path(__file__).parent / "data" / "report_reference.json"
#: The machine the digests were recorded on (``machine``): the report's numbers pass through numpy's BLAS
#: (B f, the SVDs), whose kernels OpenBLAS picks by CPU, so another CPU may round them otherwise.
MACHINE_PATH = PATH.with_suffix(".machine")
#: Random layouts recorded (seeded: ``random_designs``).
LAYOUTS = 200
SEED = 32


def machine() -> str:
    """The CPU the digests hold for, as numba names it (triple, CPU name, features): OpenBLAS picks its
    kernels by CPU, so the same CPU gives the same bits."""
    from studio._numba_cache import _machine

    return _machine()


def report_digest(p: Performance) -> str:
    """SHA-256 of every number of the report: its JSON and the bytes of each array it holds."""
    h = hashlib.sha256(json.dumps(p.to_dict(), sort_keys=True, allow_nan=True).encode())
    for c in p.cases:
        for arr in (c.wrench, c.thrust_n, c.thrust_max_n, c.thrust_min_n, c.bollard_thrust_n, c.power_w):
            h.update(b"-" if arr is None else np.ascontiguousarray(arr).tobytes())
        h.update(repr((c.held, c.total_power_w, c.endurance_h, c.endurance_thrusters_only_h)).encode())
    for t in p.thrust_left:
        h.update(t.forward.tobytes() + t.reverse.tobytes())
        h.update(repr((t.surge_capacity_n, t.bollard_surge_capacity_n)).encode())
    h.update(repr(p.top_speeds_m_s).encode())
    return h.hexdigest()


def random_design(rng: np.random.Generator, bases: list[Design], k: int) -> Design:
    """A preset with its thrusters moved by up to 3 cm, some turned by up to ~10°, and thrusters copied
    (moved) or dropped to N = 6..12 (the copies' mass added to the vehicle's)."""
    base = bases[int(rng.integers(len(bases)))]
    n = int(rng.integers(6, 13))
    src = list(base.thrusters)
    picks = list(rng.permutation(len(src)))[: min(n, len(src))]
    while len(picks) < n:
        picks.append(int(rng.integers(len(src))))
    thrusters = []
    for i, p in enumerate(picks):
        t = src[p]
        pos = np.asarray(t.position_m) + rng.uniform(-0.03, 0.03, 3)
        d = np.asarray(t.direction) + (rng.normal(0.0, 0.1, 3) if rng.random() < 0.5 else 0.0)
        d = d / np.linalg.norm(d)
        thrusters.append(
            dataclasses.replace(
                t, name=f"t{i}-{k}", position_m=tuple(map(float, pos)), direction=tuple(map(float, d))
            )
        )
    extra = sum(t.mass_kg for t in thrusters) - sum(t.mass_kg for t in src)
    mass = dataclasses.replace(base.mass, mass_kg=base.mass.mass_kg + max(extra, 0.0))
    return dataclasses.replace(base, name=f"random-{k}", thrusters=tuple(thrusters), mass=mass)


def designs() -> list[Design]:
    """Every preset, then ``LAYOUTS`` random layouts of them (seed ``SEED``)."""
    bases = [load_preset(name) for name in preset_names()]
    rng = np.random.default_rng(SEED)
    return [*bases, *(random_design(rng, bases, k) for k in range(LAYOUTS))]


def digests(fresh: bool = False) -> dict[str, str]:
    """The digest of each design's report, least-power and least-norm (``fresh``: memos emptied before
    each design; otherwise they carry over, as in a session)."""
    out = {}
    for d in designs():
        if fresh:
            clear_caches()
        a = analyze(d)
        out[f"{d.name}/least-power"] = report_digest(a.performance)
        out[f"{d.name}/least-norm"] = report_digest(performance(a, "least-norm"))
    return out


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else PATH
    path.write_text(json.dumps(digests(), indent=0, sort_keys=True) + "\n")
    path.with_suffix(".machine").write_text(machine() + "\n")
    print(f"wrote {path}")
