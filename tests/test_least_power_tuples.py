"""The closed loop's least-power stages, taking the model, allocator and workspace named tuples, run every
preset's least-power loop bit for bit as the positional kernel they replaced (issue 24 item 4).

The old kernel is main's at a38cba9, frozen in ``tests/frozen_closed_loop.py`` and compiled in this process
beside the new one: a recorded run would not do, since least power decides discretely (a repeated problem
skipped on exact equality, traces cut past a threshold, a held choice dropped past a share) and the
round-off of one compile against another moves its runs by percents within two seconds
(``tests/kernel_reference.py``), whereas both kernels here call the same compiled allocators, controller and
integrator with the same arguments. Each run goes step by step for a while (every step's carried state
compared, and the held choice's counter read) and then in one chunk, in a current (so the inflow tables,
the trace cut and the hold all act), tracking a pose and holding attitude under a stepped wrench.
"""

from __future__ import annotations

import numpy as np
import pytest

from studio.io.presets import preset_names
from studio.sim.closed_loop import LoopRunner, command
from studio.sim.control import MODE_HOLD_ATTITUDE, MODE_POSE, quaternion_from_rpy
from tests.frozen_loop_compare import run_beside_frozen

CURRENT_NED_M_S = np.array([0.0, 0.4, 0.0])
DT = 0.01
#: Steps run one at a time, then steps run as one chunk.
SINGLE_STEPS = 250
CHUNK_STEPS = 250
CASES = ("pose", "hold")


@pytest.fixture(scope="module")
def runs():
    """Each preset whose thrusters all have curves, with its analysis and model in the current."""
    from studio.io.presets import load_preset
    from studio.sim.model import SimModel
    from studio.vehicle.analysis import analyze

    out = {}
    for name in preset_names():
        analysis = analyze(load_preset(name))
        model = SimModel.from_analysis(analysis)
        if model.has_power:
            out[name] = (analysis, model.with_current(CURRENT_NED_M_S))
    return out


def test_the_presets_with_curves_are_most_of_them(runs):
    assert len(runs) >= 6, sorted(runs)


def _command(case: str, max_wrench: np.ndarray):
    if case == "pose":
        return command(MODE_POSE, None, np.array([1.0, -0.3, 0.2]), quaternion_from_rpy(0.0, 0.0, 1.2))
    # Forces stepping through a quarter of the layout's capacity, each DoF on its own 3 s period.
    k = np.arange(SINGLE_STEPS + CHUNK_STEPS)[:, None]
    capacity = np.abs(max_wrench).min(axis=1)
    wrench = capacity / 4.0 * np.sign(np.sin(2.0 * np.pi * DT * k / 3.0 + np.arange(6.0)))
    wrench[:, 3:] = 0.0
    return command(MODE_HOLD_ATTITUDE, wrench, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("name", preset_names())
def test_least_power_loop_runs_bit_for_bit_as_the_positional_kernel(runs, name, case):
    if name not in runs:
        pytest.skip(f"{name}: a thruster without a curve allocates by least norm")
    analysis, model = runs[name]
    runner = LoopRunner(model, analysis.max_wrench, dt=DT, allocation="least-power")
    assert runner.allocation == "least-power"
    held = searched = made = 0

    def count(chunk, steps: int, at: str) -> None:
        nonlocal held, searched, made
        assert chunk.status == 0, at
        if steps == 1:
            # The steps the last search's choice has been held (NaN: no search yet).
            counter = runner.workspace.searched_for[-1]
            held += counter > 0.0
            searched += counter == 0.0
            made += np.abs(chunk.residual_si).max() <= 1e-6 * np.abs(chunk.tau_cmd_si).max()

    run_beside_frozen(
        runner,
        _command(case, analysis.max_wrench),
        [1] * SINGLE_STEPS + [CHUNK_STEPS],
        scheduled=case == "hold",
        where=f"{name}/{case}",
        after=count,
    )
    # The search ran, and so did the held choice's reweighting where it can: the pose settles, and a
    # settled wrench is held unless the layout cannot make it (simple-3-rov's three thrusters, every DoF
    # asked for), whereas the stepped forces keep the vehicle's inflow moving past ``_HOLD_INFLOW``.
    assert searched > 0
    if case == "pose" and made > 0:
        assert held > 0, (held, searched, made)
