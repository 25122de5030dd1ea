"""Run a ``LoopRunner`` beside the frozen closed-loop kernel (``tests/frozen_closed_loop.py``) and compare.

Shared by ``tests/test_least_power_tuples.py`` and ``tests/test_loop_tuples.py``: each run goes some single
steps, then one chunk, and after each part every trace array and every carried field of the workspace (its
step counter aside) must be the same bits in both.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from studio.sim.closed_loop import Chunk, LoopRunner, Trace, new_trace
from tests import frozen_closed_loop as old

#: The frozen workspace's fields that the new one keeps in its ``allocation`` tuple, by their names there.
_ALLOCATION = {"alloc_state": "state", "fwork": "fwork", "iwork": "iwork"}


def same_carried(new_ws, old_ws, where: str) -> None:
    """Every field of the frozen kernel's workspace but ``step`` equals the new one's, NaNs included."""
    for field in old.Workspace._fields:
        if field == "step":
            continue
        # The bounded allocator's work is one tuple of the new workspace (``Workspace.allocation``).
        got = (
            getattr(new_ws.allocation, _ALLOCATION[field]) if field in _ALLOCATION else getattr(new_ws, field)
        )
        want = getattr(old_ws, field)
        assert np.array_equal(got, want, equal_nan=True), f"{where}: workspace.{field} differs"


def run_beside_frozen(
    runner: LoopRunner,
    cmd,
    parts: list[int],
    *,
    scheduled: bool,
    where: str,
    after: Callable[[Chunk, int, str], None] | None = None,
) -> int:
    """Run ``runner`` on ``cmd`` in ``parts`` (steps each) and the frozen kernel beside it from the same state,
    comparing after each part; return the steps done. A ``scheduled`` command's wrench schedule is handed on
    from the step reached, as the live studio hands each chunk its part. ``after(chunk, steps, at)`` runs
    after each part's comparison. A run that stops early ends the loop there."""
    n = runner.n_thrusters
    old_ws = old.new_workspace(n)
    x_old = runner.x.copy()
    k0 = 0
    for steps in parts:
        part = cmd._replace(wrench_si=np.ascontiguousarray(cmd.wrench_si[k0:])) if scheduled else cmd
        chunk = runner.run(steps, part)
        trace = new_trace(steps, n)
        done, status = old.run_closed_loop(
            x_old, runner.dt, part, runner.model.arrays, runner.controller, runner.allocator, old_ws, trace
        )
        at = f"{where} steps {k0}-{k0 + steps}"
        assert (chunk.done, chunk.status) == (done, status), at
        for field in Trace._fields:
            got = getattr(chunk, field)
            want = getattr(trace, field)[: got.shape[0]]
            assert np.array_equal(got, want), f"{at}: {field} differs"
        same_carried(runner.workspace, old_ws, at)
        if after is not None:
            after(chunk, steps, at)
        x_old = trace.states[done].copy()
        k0 += done
        if done < steps:
            break
    return k0
