"""The simulator's kernels reproduce the trajectories recorded before they took named tuples (issue 24).

``tests/kernel_reference.py`` recorded them on main at 50facd6 (the kernels then took 28 positional
arguments); the same cases are replayed here and compared field by field, each difference taken against
the field's own scale (its largest magnitude over the run, at least 1) so that a residual of 1e-16 N
against 0 is not a relative error of 1.

Tolerances, measured rather than hoped for: the unchanged code compiled twice (once into this worktree's
numba cache, once into main's, for differently typed arguments) gives the equations of motion, the
open-loop runs, the batch and the ideal-thrust loop within 1e-14 of each other — ``fastmath`` lets LLVM
reassociate sums differently per compile — so they are held to 1e-12. The bounded allocator's active set
turns such round-off, near a bound, into 2e-9 within two seconds of attitude hold (same measurement), so
the closed loop with bounded least-norm allocation is held to 1e-8; a real change of the physics or of
the loop moves any of these by orders of magnitude more.
"""

from __future__ import annotations

import numpy as np
import pytest

from studio.io.presets import preset_names
from tests import kernel_reference as ref

REFERENCE = np.load(ref.PATH)
#: The case kinds that take no discrete decision on the way, and those that do (module doc).
SMOOTH_TOLERANCE = 1e-12
ALLOCATED_TOLERANCE = 1e-8


def _scaled_difference(got: np.ndarray, want: np.ndarray) -> float:
    """max |got − want| over the field's scale (per column for 2-D fields), at least 1."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape
    scale = (
        np.maximum(np.abs(want).max(axis=0), 1.0) if want.ndim >= 2 else max(float(np.abs(want).max()), 1.0)
    )
    return float(np.max(np.abs(got - want) / scale, initial=0.0))


def _check(prefix: str, got: dict[str, np.ndarray], tolerance: float) -> None:
    for field, value in got.items():
        want = REFERENCE[f"{prefix}/{field}"]
        if want.dtype.kind in "iub":
            assert np.array_equal(value, want), f"{prefix}/{field}: {value} != {want}"
        else:
            worst = _scaled_difference(value, want)
            assert worst <= tolerance, f"{prefix}/{field} moved by {worst:.3g} of its scale (> {tolerance:g})"


@pytest.fixture(scope="module")
def presets():
    """Each preset's analysis and simulation model, built once."""
    from studio.io.presets import load_preset
    from studio.sim.model import SimModel
    from studio.vehicle.analysis import analyze

    out = {}
    for name in preset_names():
        analysis = analyze(load_preset(name))
        out[name] = (analysis, SimModel.from_analysis(analysis))
    return out


def test_reference_covers_every_preset():
    names = {key.split("/")[0] for key in REFERENCE.files} - {"batch"}
    assert names == set(preset_names())


@pytest.mark.parametrize("name", preset_names())
def test_equations_of_motion_and_open_loop_match_the_reference(presets, name):
    _, model = presets[name]
    _check(f"{name}/derivative", ref.derivative_cases(model, np.random.default_rng(24)), SMOOTH_TOLERANCE)
    _check(f"{name}/open-loop", ref.open_loop_case(model), SMOOTH_TOLERANCE)


@pytest.mark.parametrize("case", ref.CLOSED_LOOP_CASES, ids=[c[0] for c in ref.CLOSED_LOOP_CASES])
@pytest.mark.parametrize("name", preset_names())
def test_closed_loop_matches_the_reference(presets, name, case):
    label, mode, allocation, ideal = case
    analysis, model = presets[name]
    got = ref.closed_loop_case(analysis, model, mode, allocation, ideal)
    # Ideal thrust and the scheduled open-loop wrench never meet a bound (module doc).
    smooth = ideal or label.startswith("open")
    _check(f"{name}/{label}", got, SMOOTH_TOLERANCE if smooth else ALLOCATED_TOLERANCE)


def test_batch_preview_matches_the_reference(presets):
    from studio.sim.batch import preview_batch

    models = [presets[name][1] for name in preset_names()]
    batch = preview_batch(models, ref.PREVIEW_WRENCH, duration_s=ref.STEPS * ref.DT, dt=ref.DT)
    _check(
        "batch",
        {
            "final_states": batch.final_states,
            "steps_done": batch.steps_done,
            "thrust_commands": batch.thrust_commands,
            "energy_wh": batch.energy_wh,
        },
        SMOOTH_TOLERANCE,
    )


def test_a_motion_only_batch_moves_exactly_as_one_with_energy(presets):
    """The energy feeds nothing back, so leaving its lookups out changes no state, bit for bit."""
    from studio.sim.batch import preview_batch

    models = [presets[name][1] for name in preset_names()]
    with_energy = preview_batch(models, ref.PREVIEW_WRENCH, duration_s=ref.STEPS * ref.DT, dt=ref.DT)
    motion = preview_batch(models, ref.PREVIEW_WRENCH, duration_s=ref.STEPS * ref.DT, dt=ref.DT, energy=False)
    assert np.array_equal(motion.final_states, with_energy.final_states)
    assert np.array_equal(motion.steps_done, with_energy.steps_done)
    assert np.isnan(motion.energy_wh).all() and (with_energy.energy_wh > 0.0).all()
