"""Record the simulator kernels' trajectories, to hold a rewrite of the kernels to what they did before.

Usage: python -m tests.kernel_reference   (from the repository's root; writes tests/data/kernel_reference.npz)

Run on the code whose behaviour is the reference (it was first run on main at 50facd6, before the kernels
took their model, controller, allocator and workspace as named tuples, issue 24): for every preset it
records the equations of motion at seeded random states, an open-loop run with commands that lag and
saturate, the closed loop in every mode (pose tracking and attitude hold with least-norm allocation, ideal
thrust, a scheduled open-loop wrench) in a water current, and a batch preview of all
presets. Re-recorded on the same kernels when vectored-6-rov and vectored-8-heavy-rov were re-mounted (issue
21): the named-tuple rewrite had been reverted, so the kernels were still 50facd6's; a preset's change is a
new reference, a kernel's is what this holds. ``tests/test_kernel_reference.py`` replays the same runs and compares.

Least-power allocation is left out: it decides discretely (a repeated problem is skipped on exact equality,
traces are cut past a threshold, the reweighting stops at a tolerance), so the round-off of one compile
against another (fastmath lets LLVM reassociate, and the same source compiled for another signature does)
moves its runs by percents within two seconds — measured: the unchanged code, compiled twice, 7 % apart.
Its module (``studio.physics.power_allocation``) is another's to change, and ``tests/test_sim_power.py``
holds its physics; ``tests/test_least_power_tuples.py`` holds the loop's least-power path, bit for bit, to
the positional kernel it replaced, both compiled in one process.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from studio.io.presets import load_preset, preset_names
from studio.sim.batch import preview_batch
from studio.sim.closed_loop import LoopRunner, command
from studio.sim.control import MODE_HOLD_ATTITUDE, MODE_OPEN_LOOP, MODE_POSE, quaternion_from_rpy
from studio.sim.dynamics import STATE_BASE, state_derivative
from studio.sim.integrator import initial_state, run_open_loop
from studio.sim.model import SimModel
from studio.vehicle.analysis import analyze

PATH = Path(__file__).parent / "data" / "kernel_reference.npz"
#: Steps of each run, and every how many samples a run's rows are kept (a difference anywhere propagates).
STEPS = 200
EVERY = 10
DT = 0.01
CURRENT_NED_M_S = np.array([0.05, 0.3, 0.0])
#: (name, mode, allocation, ideal thrust) of each closed-loop case.
CLOSED_LOOP_CASES = (
    ("pose-norm", MODE_POSE, "least-norm", False),
    ("hold-norm", MODE_HOLD_ATTITUDE, "least-norm", False),
    ("open-norm", MODE_OPEN_LOOP, "least-norm", False),
    ("pose-ideal", MODE_POSE, "least-norm", True),
)
#: The batch preview's wrench: a surge, heave and yaw push every preset can make at least in part.
PREVIEW_WRENCH = np.array([3.0, 0.0, 0.5, 0.0, 0.0, 0.4])
TRACE_FIELDS = (
    "states",
    "f_cmd_n",
    "thrust_asked_n",
    "tau_cmd_si",
    "residual_si",
    "thrust_n",
    "power_w",
    "energy_j",
)


def wrench_schedule(max_wrench: np.ndarray) -> np.ndarray:
    """(STEPS, 6) a wrench that steps through a third of the layout's capacity in every DoF."""
    k = np.arange(STEPS)[:, None]
    capacity = np.abs(max_wrench).min(axis=1)
    phase = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    return np.ascontiguousarray(capacity / 3.0 * np.sign(np.sin(0.05 * k + phase)))


def derivative_cases(model: SimModel, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """ẋ and P at 16 random states, commands (some beyond the bounds) and external wrenches."""
    n = model.n_thrusters
    arrays = model.with_current(CURRENT_NED_M_S).arrays
    xs = rng.normal(size=(16, STATE_BASE + n))
    xs[:, 3:7] /= np.linalg.norm(xs[:, 3:7], axis=1, keepdims=True)
    xs[:, STATE_BASE:] *= 0.8 * np.maximum(model.f_max, -model.f_min)
    commands = rng.normal(size=(16, n)) * 1.5 * np.maximum(model.f_max, -model.f_min)
    taus = rng.normal(size=(16, 6))
    out = np.empty_like(xs)
    power = np.empty(16)
    for i in range(16):
        power[i] = state_derivative(xs[i], commands[i], taus[i], arrays, out[i])
    return {"x": xs, "command": commands, "tau": taus, "xdot": out, "power": power}


def open_loop_case(model: SimModel) -> dict[str, np.ndarray]:
    """``run_open_loop`` in a current with per-step commands that swing past both bounds."""
    n = model.n_thrusters
    arrays = model.with_current(CURRENT_NED_M_S).arrays
    k = np.arange(STEPS)[:, None]
    span = np.maximum(model.f_max, -model.f_min)
    f_cmd = np.ascontiguousarray(1.3 * span * np.sin(0.07 * k + np.arange(n)))
    tau = np.zeros((1, 6))
    states = np.empty((STEPS + 1, STATE_BASE + n))
    done = run_open_loop(initial_state(n), f_cmd, tau, DT, arrays, states)
    return {"states": states[::EVERY].copy(), "done": np.array(done)}


def closed_loop_case(analysis, model: SimModel, mode: int, allocation, ideal: bool) -> dict[str, np.ndarray]:
    """One ``LoopRunner.run`` of STEPS steps in the current; every trace field, every EVERY-th row."""
    runner = LoopRunner(
        model.with_current(CURRENT_NED_M_S),
        analysis.max_wrench,
        dt=DT,
        ideal_thrust=ideal,
        allocation=allocation,
    )
    wrench = wrench_schedule(analysis.max_wrench) if mode != MODE_POSE else None
    if mode == MODE_HOLD_ATTITUDE and wrench is not None:
        wrench[:, 3:6] = 0.0
    target_q = quaternion_from_rpy(0.1, -0.1, 0.8) if mode == MODE_POSE else np.array([1.0, 0.0, 0.0, 0.0])
    cmd = command(mode, wrench, np.array([0.6, -0.3, 0.2]), target_q)
    chunk = runner.run(STEPS, cmd)
    record = {
        "states": chunk.states,
        "f_cmd_n": chunk.f_cmd_n,
        "thrust_asked_n": chunk.thrust_asked_n,
        "tau_cmd_si": chunk.tau_cmd_si,
        "residual_si": chunk.residual_si,
        "thrust_n": chunk.thrust_n,
        "power_w": chunk.power_w,
        "energy_j": chunk.energy_j,
    }
    out = {name: np.asarray(record[name])[::EVERY].copy() for name in TRACE_FIELDS}
    out["done"] = np.array(chunk.done)
    out["status"] = np.array(chunk.status)
    out["integral"] = runner.workspace.integral.copy()
    return out


def record() -> dict[str, np.ndarray]:
    """Every case, keyed ``preset/case/field``."""
    data: dict[str, np.ndarray] = {}
    models = []
    for name in preset_names():
        analysis = analyze(load_preset(name))
        model = SimModel.from_analysis(analysis)
        models.append(model)
        rng = np.random.default_rng(24)
        for field, value in derivative_cases(model, rng).items():
            data[f"{name}/derivative/{field}"] = value
        for field, value in open_loop_case(model).items():
            data[f"{name}/open-loop/{field}"] = value
        for case, mode, allocation, ideal in CLOSED_LOOP_CASES:
            for field, value in closed_loop_case(analysis, model, mode, allocation, ideal).items():
                data[f"{name}/{case}/{field}"] = value
    batch = preview_batch(models, PREVIEW_WRENCH, duration_s=STEPS * DT, dt=DT)
    data["batch/final_states"] = batch.final_states
    data["batch/steps_done"] = batch.steps_done
    data["batch/thrust_commands"] = batch.thrust_commands
    data["batch/energy_wh"] = batch.energy_wh
    return data


def main() -> None:
    """Write the reference file."""
    data = record()
    np.savez_compressed(PATH, **data)  # pyright: ignore[reportArgumentType]
    print(f"wrote {PATH} ({PATH.stat().st_size / 1e3:.0f} kB, {len(data)} arrays)")


if __name__ == "__main__":
    main()
