"""Every numba kernel of the package compiles in one type variant across what the studio runs (issue 23).

A kernel compiled lazily is compiled once per combination of argument types it meets: a read-only array
where another caller passes a writable one, a constant (``Literal[int](0)``) where another passes a
variable. Each variant is a whole compile of the kernel and of every kernel it calls, and on a cold cache
they made the simulator's warm-up compile too big for the live run to start (issue 23: 97 s of CPU, the
power allocator's kernels in 2–5 variants each). ``tests.kernel_variants`` runs what the studio runs — the
warm-up's ``exercise`` (the closed loop through every drive, its allocators) and ``analyze`` with the power
report of every preset — and lists the signatures of every kernel the ``_COMPILED`` modules define,
including those of kernels only other kernels call (it types every variant it finds again; its doc).

It runs in a child process on the session's numba cache (warm after the first run, so it loads rather
than compiles): in this process another test may call a kernel with other argument types on purpose (a
kernel test passing read-only inputs to a lazily compiled kernel), which would add a variant legitimately
and make the count depend on the order the tests run in.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_kernel_has_one_type_variant_after_the_warm_up_and_every_presets_power_report() -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run(
        [sys.executable, "-m", "tests.kernel_variants"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    signatures: dict[str, list[str]] = json.loads(done.stdout.splitlines()[-1])
    # The run reached the simulator, its allocators, the report's least-power allocation and the kernels
    # only other kernels call.
    for kernel in (
        "studio.sim.closed_loop.run_closed_loop",
        "studio.sim.allocator.allocate_prepared",
        "studio.sim.integrator.rk4_step",
        "studio.physics.power_allocation.allocate_least_power",
        "studio.physics.power_allocation.branch_power",
        "studio.physics.box_qp.solve_box_qp",
    ):
        assert signatures[kernel], f"{kernel} has no signature: the run did not reach it"
    several = {name: sigs for name, sigs in signatures.items() if len(sigs) > 1}
    assert not several, "kernels compiled in more than one type variant:\n" + "\n".join(
        f"{name}:\n    " + "\n    ".join(sigs) for name, sigs in sorted(several.items())
    )
