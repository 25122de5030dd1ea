"""The open loop and the batch preview step with ``integrator.rk4_step``, the kernel the closed loop calls
(issue 24): their loops must make, bit for bit, the trajectories and the energy of ``rk4_step`` called once
a step — the command rows, the held wrench and the energy's sum are the loops' own — and their check of
each step's result must stop a run at a NaN, an infinity or a runaway. (Stop 30 inlined the step into
these loops; with full ``fastmath`` in a calling kernel LLVM folded that check away and a run from a NaN
state went on for all its steps, which the last test would catch again.)

Exact equality, not a tolerance: the same compiled kernel makes every step.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import ArrayLike

from studio.io.presets import load_preset, preset_names
from studio.sim.batch import _run_batch, _stack, preview_batch
from studio.sim.dynamics import STATE_BASE, ModelArrays
from studio.sim.integrator import initial_state, new_step_work, rk4_step, run_open_loop
from studio.sim.model import SimModel
from studio.vehicle.analysis import analyze

STEPS = 150
DT = 0.01
CURRENT_NED_M_S = np.array([0.05, 0.3, 0.0])
WRENCH = np.array([3.0, 0.4, 0.5, 0.1, -0.1, 0.4])


def _readonly(value: ArrayLike) -> np.ndarray:
    out = np.ascontiguousarray(value, dtype=float)
    out.setflags(write=False)
    return out


def _with_fins_fade_and_both_planes(arrays: ModelArrays) -> ModelArrays:
    """The preset's arrays with what no preset has: a linear-damping fade, the lift table in both planes
    and two fixed fins, so that every branch of the equations of motion runs."""
    return arrays._replace(
        d_fade_s_m=3.0,
        lift_both_planes=True,
        fin_position_m=_readonly([[-0.3, 0.0, 0.08], [-0.3, 0.08, 0.0]]),
        fin_normal=_readonly([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
        fin_gain_kg_m=_readonly([3.0, 2.5]),
    )


@pytest.fixture(scope="module")
def models() -> dict[str, SimModel]:
    return {name: SimModel.from_analysis(analyze(load_preset(name))) for name in preset_names()}


def _cases(models: dict[str, SimModel]):
    """(label, arrays, n) for every preset, still water and in a current, and the default preset with fins."""
    for name, model in models.items():
        yield f"{name}/still", model.arrays, model.n_thrusters
        yield f"{name}/current", model.with_current(CURRENT_NED_M_S).arrays, model.n_thrusters
    model = models[preset_names()[0]]
    yield "fins-fade-both-planes", _with_fins_fade_and_both_planes(model.arrays), model.n_thrusters


def _stepped(x0, f_cmd, tau, arrays, with_energy: bool):
    """``rk4_step`` called once a step: the states (STEPS + 1, 13 + N) and the energy summed step by step."""
    return _stepped_for(STEPS, x0, f_cmd, tau, arrays, with_energy)


def _stepped_for(steps: int, x0, f_cmd, tau, arrays, with_energy: bool = False):
    """``_stepped`` for ``steps`` steps."""
    work = new_step_work(x0.shape[0])
    if not with_energy:
        work = work._replace(power_point=np.zeros(0, dtype=np.int64))
    states = np.empty((steps + 1, x0.shape[0]))
    states[0] = x0
    used = 0.0
    for k in range(steps):
        row_f = f_cmd[k if f_cmd.shape[0] > 1 else 0]
        row_t = tau[k if tau.shape[0] > 1 else 0]
        used += rk4_step(states[k], row_f, row_t, DT, arrays, states[k + 1], work)[1]
    return states, used


def test_the_open_loop_makes_rk4_steps_trajectories_bit_for_bit(models) -> None:
    for label, arrays, n in _cases(models):
        span = np.maximum(arrays.f_max_n, -arrays.f_min_n)
        k = np.arange(STEPS)[:, None]
        # Commands that swing past both bounds (the lag and the saturation run) and a wrench that changes.
        f_cmd = np.ascontiguousarray(1.3 * span * np.sin(0.07 * k + np.arange(n)))
        tau = np.ascontiguousarray(2.0 * np.sin(0.03 * k + np.arange(6)))
        x0 = initial_state(n, velocity=(0.3, 0.0, 0.1, 0.0, 0.05, 0.0))
        states = np.empty((STEPS + 1, STATE_BASE + n))
        assert run_open_loop(x0, f_cmd, tau, DT, arrays, states) == STEPS, label
        want, _ = _stepped(x0, f_cmd, tau, arrays, with_energy=False)
        assert np.array_equal(states, want), f"{label}: moved by {np.abs(states - want).max():.3g}"


@pytest.mark.parametrize("energy", [False, True], ids=["motion", "energy"])
def test_the_batch_makes_rk4_steps_trajectories_and_energy_bit_for_bit(models, energy: bool) -> None:
    layouts = list(models.values())
    batch = preview_batch(layouts, WRENCH, duration_s=STEPS * DT, dt=DT, energy=energy)
    stack = _stack(layouts)
    assert (batch.steps_done == STEPS).all()
    for i, name in enumerate(models):
        # Layout i as the batch integrates it: its row of the padded stacks.
        row = ModelArrays(*(np.asarray(field)[i] for field in stack))
        x0 = initial_state(batch.final_states.shape[1] - STATE_BASE)
        states, used = _stepped(x0, batch.thrust_commands[i : i + 1], np.zeros((1, 6)), row, energy)
        assert np.array_equal(batch.final_states[i], states[-1]), name
        if energy:
            assert batch.energy_wh[i] == used / 3600.0, name
        else:
            assert np.isnan(batch.energy_wh[i])


def test_every_loop_steps_through_one_compiled_variant_of_rk4_step(models) -> None:
    """Whatever arrays the open loop is given — a read-only command, as the allocator returns it, or a
    strided one — it and the batch call the one variant of ``rk4_step`` the closed loop calls: each other
    variant was a compile of the whole step (80 s of CPU when the loops inlined it), and a read-only
    command from a test's allocation compiled one in every suite run."""
    from tests.kernel_variants import _type_again  # pyright: ignore[reportPrivateUsage]

    model = models[preset_names()[0]]
    n = model.n_thrusters
    plain = np.full((3, n), 0.5)
    readonly = plain.copy()
    readonly.setflags(write=False)
    strided = np.full((3, 2 * n), 0.5)[:, ::2]
    tau_readonly = np.zeros((1, 6))
    tau_readonly.setflags(write=False)
    for f_cmd, tau in ((plain, np.zeros((1, 6))), (readonly, tau_readonly), (strided, np.zeros((3, 6)))):
        states = np.empty((4, STATE_BASE + n))
        assert run_open_loop(initial_state(n), f_cmd, tau, DT, model.arrays, states) == 3
        # Stepped from here with writable copies, the variant the loops call.
        want, _ = _stepped_for(3, initial_state(n), np.array(f_cmd), np.array(tau), model.arrays)
        assert np.array_equal(states, want)
    for energy in (False, True):
        preview_batch(list(models.values())[:2], WRENCH, duration_s=3 * DT, dt=DT, energy=energy)
    # Loaded from the cache, a kernel does not show the variants of the kernels it calls: type each again.
    for dispatcher in (run_open_loop, _run_batch):
        assert dispatcher.signatures
        for signature in dispatcher.signatures:
            _type_again(dispatcher, tuple(signature))
    assert len(rk4_step.signatures) == 1, "\n".join(map(str, rk4_step.signatures))


@pytest.mark.parametrize("bad", [np.nan, np.inf, 2.0e3], ids=["nan", "inf", "runaway"])
def test_a_run_from_a_state_that_is_not_sane_stops_at_its_first_step(models, bad: float) -> None:
    model = models[preset_names()[0]]
    n = model.n_thrusters
    x0 = initial_state(n)
    x0[7] = bad
    f_cmd = np.full((1, n), 1.0)
    states = np.empty((STEPS + 1, STATE_BASE + n))
    assert run_open_loop(x0, f_cmd, np.zeros((1, 6)), DT, model.arrays, states) == 0
    for with_energy in (False, True):
        final, done, used = np.empty((1, STATE_BASE + n)), np.full(1, -1), np.full(1, np.nan)
        _run_batch(x0[None], f_cmd, DT, STEPS, _stack([model]), final, done, used, with_energy)
        assert done[0] == 0 and used[0] == 0.0
        # The run reports the last sane state: here the start.
        assert np.array_equal(final[0], x0, equal_nan=True)
