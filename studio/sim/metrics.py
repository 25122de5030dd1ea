"""Step-response metrics: rise time, overshoot, settling time, steady state (Ogata, *Modern Control
Engineering*, §5.3 definitions: 10–90 % rise, peak overshoot, 2 % settling band)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["SETTLING_BAND", "StepMetrics", "step_metrics", "step_metrics_of"]

SETTLING_BAND = 0.02
#: The steady state is the mean over this last part of the run (s).
STEADY_WINDOW_S = 1.0


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one DoF's response to a step from ``start`` to ``target`` (SI units, rad for angles).

    For a DoF that was not stepped (target = start) only ``max_deviation`` and the steady state are
    meaningful: how well the controller held it while the others moved.
    """

    start: float
    target: float
    rise_time_s: float | None
    overshoot_percent: float | None
    settling_time_s: float | None
    steady_state: float
    steady_state_error: float
    max_deviation: float

    def to_dict(self) -> dict[str, float | None]:
        """JSON-ready."""
        return {name: getattr(self, name) for name in _FIELD_NAMES}


_FIELD_NAMES = tuple(f.name for f in fields(StepMetrics))


def step_metrics(
    t: np.ndarray, y: np.ndarray, *, start: float, target: float, band: float = SETTLING_BAND
) -> StepMetrics:
    """Return the step metrics of the response ``y(t)``."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    window = max(1, int(round(STEADY_WINDOW_S / dt)))
    steady = float(y[-window:].mean())
    step = target - start
    max_dev = float(np.abs(y - target).max()) if abs(step) < 1e-12 else float(np.abs(y - start).max())
    if abs(step) < 1e-12:
        return StepMetrics(
            start, target, None, None, None, steady, steady - target, float(np.abs(y - target).max())
        )
    progress = (y - start) / step  # 0 at the start, 1 at the target
    rise = None
    above10 = np.flatnonzero(progress >= 0.1)
    above90 = np.flatnonzero(progress >= 0.9)
    if above10.size and above90.size:
        rise = float(t[above90[0]] - t[above10[0]])
    overshoot = float(max(progress.max() - 1.0, 0.0) * 100.0)
    outside = np.flatnonzero(np.abs(progress - 1.0) > band)
    if outside.size == 0:
        settling: float | None = 0.0
    elif outside[-1] == progress.size - 1:
        settling = None  # never settled within the run
    else:
        settling = float(t[outside[-1] + 1] - t[0])
    if not math.isfinite(overshoot):
        overshoot = None
    return StepMetrics(start, target, rise, overshoot, settling, steady, steady - target, max_dev)


def step_metrics_of(
    t: np.ndarray,
    y: np.ndarray,
    *,
    starts: Sequence[float],
    targets: Sequence[float],
    band: float = SETTLING_BAND,
) -> list[StepMetrics]:
    """Return ``step_metrics`` of each column of ``y`` (K, m), from ``starts[i]`` to ``targets[i]``: the
    same numbers, bit for bit, from a dozen numpy calls on the whole array instead of a dozen per column.

    The columns are made the rows of a contiguous (m, K) array first: numpy reduces a contiguous row in
    one inner loop, summing it pairwise as it sums one column alone (a mean over axis 0 of (K, m) adds
    the rows one after another instead, which rounds otherwise), and the rows' reductions are faster."""
    t = np.asarray(t, dtype=float)
    rows = np.ascontiguousarray(np.asarray(y, dtype=float).T)
    k_count = rows.shape[1]
    start = np.asarray(starts, dtype=float)
    target = np.asarray(targets, dtype=float)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    window = max(1, int(round(STEADY_WINDOW_S / dt)))
    steady = rows[:, -window:].mean(axis=1).tolist()
    step = target - start
    moving = ~(np.abs(step) < 1e-12)
    deviation = np.abs(rows - np.where(moving, start, target)[:, None]).max(axis=1).tolist()
    out = [
        StepMetrics(s0, s1, None, None, None, ss, ss - s1, dev)
        for s0, s1, ss, dev in zip(start.tolist(), target.tolist(), steady, deviation)
    ]
    which = np.flatnonzero(moving)
    if not which.size:
        return out
    # The stepped DoFs only: their progress, 0 at the start and 1 at the target.
    progress = (rows[which] - start[which, None]) / step[which, None]
    above10, above90 = progress >= 0.1, progress >= 0.9
    first10, first90 = above10.argmax(axis=1).tolist(), above90.argmax(axis=1).tolist()
    peak = progress.max(axis=1).tolist()
    outside = np.abs(progress - 1.0) > band
    last_out = (k_count - 1 - outside[:, ::-1].argmax(axis=1)).tolist()
    for m, i in enumerate(which.tolist()):
        # argmax finds the first True, or 0 when there is none: look whether that one is True.
        rise = None
        if above10[m, first10[m]] and above90[m, first90[m]]:
            rise = float(t[first90[m]] - t[first10[m]])
        overshoot: float | None = float(max(peak[m] - 1.0, 0.0) * 100.0)
        if not outside[m, last_out[m]]:
            settling: float | None = 0.0
        elif last_out[m] == k_count - 1:
            settling = None  # never settled within the run
        else:
            settling = float(t[last_out[m] + 1] - t[0])
        if overshoot is not None and not math.isfinite(overshoot):
            overshoot = None
        held = out[i]
        out[i] = StepMetrics(
            held.start,
            held.target,
            rise,
            overshoot,
            settling,
            held.steady_state,
            held.steady_state_error,
            held.max_deviation,
        )
    return out
