"""The closed loop's controller stages, taking the command, model, controller and workspace named tuples,
run every preset bit for bit as the positional kernels they replaced (issue 24 item 4).

The old kernels are main's at b7f3001 (``_thrust_at``, ``scheduled_gains``, ``control_wrench``,
``update_integral``), frozen in
``tests/frozen_closed_loop.py`` and compiled in this process beside the new ones, for the reason that
file's test gives (``tests/test_least_power_tuples.py``: least power decides discretely, and one compile's
round-off against another's moves its runs). That test covers least power in a current, tracking a pose
and holding attitude; this one adds least norm, ideal thrust and the open loop (the scheduled wrench),
still water and a current, and compares every output and every carried field of the workspace after a
few single steps and after a chunk.
"""

from __future__ import annotations

import numpy as np
import pytest

from studio.io.presets import preset_names
from studio.physics.power_allocation import Allocation
from studio.sim.closed_loop import LoopRunner, command
from studio.sim.control import MODE_HOLD_ATTITUDE, MODE_OPEN_LOOP, MODE_POSE, quaternion_from_rpy
from tests.frozen_loop_compare import run_beside_frozen

DT = 0.01
#: Steps run one at a time, then steps run as one chunk.
SINGLE_STEPS = 20
CHUNK_STEPS = 300
CURRENT_NED_M_S = np.array([0.3, -0.2, 0.05])
CASES = ("pose", "hold", "open")
PARTS = [1] * SINGLE_STEPS + [CHUNK_STEPS]


@pytest.fixture(scope="module")
def analyses():
    """Each preset's analysis and its simulation model."""
    from studio.io.presets import load_preset
    from studio.sim.model import SimModel
    from studio.vehicle.analysis import analyze

    out = {}
    for name in preset_names():
        analysis = analyze(load_preset(name))
        out[name] = (analysis, SimModel.from_analysis(analysis))
    return out


def _command(case: str, max_wrench: np.ndarray):
    if case == "pose":
        return command(MODE_POSE, None, np.array([1.5, 0.4, -0.3]), quaternion_from_rpy(0.1, -0.1, 2.0))
    # Every DoF stepping through a third of the layout's capacity, each on its own period; the open loop
    # applies them all, attitude hold the forces (and these moments on top of its own).
    k = np.arange(SINGLE_STEPS + CHUNK_STEPS)[:, None]
    capacity = np.abs(max_wrench).min(axis=1)
    wrench = capacity / 3.0 * np.sign(np.sin(2.0 * np.pi * DT * k / (1.0 + np.arange(6.0)) + 0.5))
    if case == "hold":
        wrench[:, 3:] *= 0.1
        return command(MODE_HOLD_ATTITUDE, wrench, np.zeros(3), quaternion_from_rpy(0.0, 0.05, -0.4))
    return command(MODE_OPEN_LOOP, wrench, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))


@pytest.mark.parametrize("allocation", ["least-norm", "least-power"])
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("name", preset_names())
def test_the_loop_runs_bit_for_bit_as_the_positional_kernels(analyses, name, case, allocation: Allocation):
    analysis, model = analyses[name]
    # Least power in a current is test_least_power_tuples' (pose and hold); here in still water, and least
    # norm in a current (the inflow moves its bounds).
    water = model if allocation == "least-power" else model.with_current(CURRENT_NED_M_S)
    runner = LoopRunner(water, analysis.max_wrench, dt=DT, allocation=allocation)
    done = run_beside_frozen(
        runner,
        _command(case, analysis.max_wrench),
        PARTS,
        scheduled=case != "pose",
        where=f"{name}/{case}/{allocation}",
    )
    # The runs went somewhere: the vehicle moved, and only a diverging run may stop early.
    states = runner.x
    assert done > SINGLE_STEPS, done
    assert np.abs(states[:3]).max() > 1e-4 or np.abs(states[7:13]).max() > 1e-4


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("name", ["paper-oval-hover", "vectored-8-heavy-rov", "simple-3-rov"])
def test_the_ideal_actuator_runs_bit_for_bit_as_the_positional_kernels(analyses, name, case):
    analysis, model = analyses[name]
    runner = LoopRunner(model.with_current(CURRENT_NED_M_S), analysis.max_wrench, dt=DT, ideal_thrust=True)
    done = run_beside_frozen(
        runner,
        _command(case, analysis.max_wrench),
        PARTS,
        scheduled=case != "pose",
        where=f"{name}/{case}/ideal",
    )
    assert done > SINGLE_STEPS, done
