"""Open-loop preview of many layouts at once: one compiled loop over stacked models.

For sweeps, optimisers and the comparison table: each layout gets the same commanded body wrench,
allocated once with the bounded allocator (a constant wrench gives constant thrust commands), then
integrated open loop. Layouts with fewer thrusters (fins, table angles) are padded with thrusters that
can give no thrust (fins of no area, a flat table segment), so every model stacks into the same arrays
and the whole batch runs in one numba call, each layout's ``ModelArrays`` a view into the stacks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from studio.sim.allocator import (
    DEFAULT_MAX_REFINEMENTS,
    AllocationWork,
    allocate_wrench,
    default_max_iterations,
)
from studio.sim.dynamics import ModelArrays
from studio.sim.integrator import StepWork, initial_state, rk4_step, state_is_sane
from studio.sim.model import SimModel

__all__ = ["BatchResult", "preview_batch"]


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per layout: the final state (13 + N_max,), the steps completed, the thrust commands used (each as
    the thrust it makes at rest: the wrench is allocated once, at rest, and the commands held, so thrust
    falls with the inflow as the vehicle speeds up), and the thrusters' energy over the steps done (Wh;
    meaningful where every thruster has a curve, ``SimModel.has_power``; NaN when the batch was run without
    it)."""

    final_states: np.ndarray
    steps_done: np.ndarray
    thrust_commands: np.ndarray
    n_steps: int
    energy_wh: np.ndarray

    @property
    def diverged(self) -> np.ndarray:
        """(L,) True where the run stopped early (NaN or a runaway state)."""
        return self.steps_done < self.n_steps


@njit(cache=True)
def _run_batch(x0s, f_cmds, dt, n_steps, stack, final, done, energy, with_energy):
    """Integrate each layout i of ``stack`` (``ModelArrays`` whose every field has a leading layout axis);
    without ``with_energy`` the power lookups are left out (``rk4_step``) and ``energy`` stays 0."""
    n_layouts = x0s.shape[0]
    width = x0s.shape[1]
    work = StepWork(
        np.empty(width),
        np.empty(width),
        np.empty(width),
        np.empty(width),
        np.empty(width),
        np.empty(width),
        np.zeros(width if with_energy else 0, dtype=np.int64),
    )
    zero = np.zeros(6)
    x = np.empty(width)
    y = np.empty(width)
    for i in range(n_layouts):
        model = ModelArrays(
            stack.m_rb_si[i],
            stack.m_a_si[i],
            stack.m_inv_si[i],
            stack.d_lin_si[i],
            stack.d_quad_si[i],
            stack.d_fade_s_m[i],
            stack.weight_n[i],
            stack.buoyancy_n[i],
            stack.r_g_m[i],
            stack.r_b_m[i],
            stack.drag_centres_m[i],
            stack.current_ned_m_s[i],
            stack.half_rho_area_kg_m[i],
            stack.lift_both_planes[i],
            stack.lift_alpha_rad[i],
            stack.lift_cl[i],
            stack.lift_centre_m[i],
            stack.munk_delta_kg[i],
            stack.fin_position_m[i],
            stack.fin_normal[i],
            stack.fin_gain_kg_m[i],
            stack.b_si[i],
            stack.f_min_n[i],
            stack.f_max_n[i],
            stack.inv_lag_1_s[i],
            stack.inflow_gain[i],
            stack.power_command_n[i],
            stack.power_w[i],
            stack.power_slope_w_n[i],
            stack.power_cell_index[i],
            stack.power_cells_per_n[i],
            stack.power_full_n[i],
        )
        x[:] = x0s[i]
        f_cmd = f_cmds[i]
        k = 0
        used = 0.0
        while k < n_steps:
            de = rk4_step(x, f_cmd, zero, dt, model, y, work)[1]
            if not state_is_sane(y):
                break
            used += de
            x[:] = y
            k += 1
        final[i] = x
        done[i] = k
        energy[i] = used


_PADDED = {
    "b_si",
    "f_min_n",
    "f_max_n",
    "inv_lag_1_s",
    "inflow_gain",
    "power_command_n",
    "power_w",
    "power_slope_w_n",
    "power_cell_index",
    "power_cells_per_n",
    "power_full_n",
    "fin_position_m",
    "fin_normal",
    "fin_gain_kg_m",
}


def _stack(models: list[SimModel]) -> ModelArrays:
    """Stack the models' arrays along a new first axis, padding thrusters, fins and table angles."""
    n_max = max(m.n_thrusters for m in models)
    n_fins = max(m.arrays.fin_gain_kg_m.size for m in models)
    arrays = [m.arrays for m in models]
    fields = {}
    for name in ModelArrays._fields:
        column = [getattr(a, name) for a in arrays]
        if name in _PADDED or name in ("lift_alpha_rad", "lift_cl"):
            continue
        # Same shape in every model: one stack. Scalars (weights, flags) become (L,) arrays.
        fields[name] = np.stack(column) if isinstance(column[0], np.ndarray) else np.array(column)
    count = len(models)
    b = np.zeros((count, 6, n_max))
    f_min, f_max, inv_lag = np.zeros((count, n_max)), np.zeros((count, n_max)), np.ones((count, n_max))
    fin_r, fin_n, fin_k = (
        np.zeros((count, n_fins, 3)),
        np.zeros((count, n_fins, 3)),
        np.zeros((count, n_fins)),
    )
    n_alpha = max(a.lift_alpha_rad.size for a in arrays)
    alpha, cl = np.zeros((count, n_alpha)), np.zeros((count, n_alpha))
    # Padding thrusters lose nothing to inflow and draw nothing; every power table is padded past its
    # full throttle with its last power (the command still rising, slope 0), as ``SimModel`` pads its own.
    n_points = max(a.power_command_n.shape[2] for a in arrays)
    cells = arrays[0].power_cell_index.shape[2]
    gain = np.zeros((count, n_max, 2))
    power_n = np.broadcast_to(np.arange(n_points, dtype=float), (count, n_max, 2, n_points)).copy()
    power_w, power_slope = np.zeros((count, n_max, 2, n_points)), np.zeros((count, n_max, 2, n_points))
    power_index = np.zeros((count, n_max, 2, cells), dtype=np.int32)
    cells_per_n, power_full = np.zeros((count, n_max, 2)), np.zeros((count, n_max, 2))
    for i, a in enumerate(arrays):
        n, f, k = a.b_si.shape[1], a.fin_gain_kg_m.size, a.lift_alpha_rad.size
        b[i, :, :n] = a.b_si
        f_min[i, :n], f_max[i, :n], inv_lag[i, :n] = a.f_min_n, a.f_max_n, a.inv_lag_1_s
        gain[i, :n] = a.inflow_gain
        m = a.power_command_n.shape[2]
        power_n[i, :n, :, :m], power_w[i, :n, :, :m] = a.power_command_n, a.power_w
        power_slope[i, :n, :, :m] = a.power_slope_w_n
        power_n[i, :n, :, m:] = a.power_command_n[:, :, -1:] + 1e-9 * np.arange(1, n_points - m + 1)
        power_w[i, :n, :, m:] = a.power_w[:, :, -1:]
        power_index[i, :n], cells_per_n[i, :n] = a.power_cell_index, a.power_cells_per_n
        power_full[i, :n] = a.power_full_n
        fin_r[i, :f], fin_n[i, :f], fin_k[i, :f] = a.fin_position_m, a.fin_normal, a.fin_gain_kg_m
        # Pad the lift table by repeating its last angle (a flat segment changes nothing); padding
        # thrusters give no thrust with a harmless lag, padding fins have no area.
        alpha[i, :k], cl[i, :k] = a.lift_alpha_rad, a.lift_cl
        alpha[i, k:] = a.lift_alpha_rad[-1] + 1e-9 * np.arange(1, n_alpha - k + 1)
        cl[i, k:] = a.lift_cl[-1]
    fields.update(
        b_si=b,
        f_min_n=f_min,
        f_max_n=f_max,
        inv_lag_1_s=inv_lag,
        inflow_gain=gain,
        power_command_n=power_n,
        power_w=power_w,
        power_slope_w_n=power_slope,
        power_cell_index=power_index,
        power_cells_per_n=cells_per_n,
        power_full_n=power_full,
        fin_position_m=fin_r,
        fin_normal=fin_n,
        fin_gain_kg_m=fin_k,
        lift_alpha_rad=alpha,
        lift_cl=cl,
    )
    for arr in fields.values():
        arr.setflags(write=False)  # read-only like a single model's, so the kernels compile once
    return ModelArrays(**fields)


@njit(cache=True)
def _allocate_all(b, f_min, f_max, n_thrusters, inv_length2, wrench, max_iter, max_refine, out):
    """Allocate ``wrench`` for every layout with the bounded allocator's kernel (``allocate_wrench``, what
    ``BoundedAllocator.allocate`` runs, without its per-call validation and result object); layout i uses
    its own ``n_thrusters[i]`` columns. Return −1, or the first layout whose box QP failed."""
    weights = np.ones(6)
    for i in range(b.shape[0]):
        n = n_thrusters[i]
        for k in range(3, 6):
            weights[k] = inv_length2[i]
        f = np.zeros(n)
        work = AllocationWork(
            np.zeros(n, dtype=np.int64), np.zeros(2 * n * n + 10 * n), np.full(2 * n + 1, -1, dtype=np.int64)
        )
        it = allocate_wrench(
            np.ascontiguousarray(b[i, :, :n]),
            np.ascontiguousarray(f_min[i, :n]),
            np.ascontiguousarray(f_max[i, :n]),
            weights,
            1e-6,
            wrench,
            f,
            work,
            max_iter[i],
            max_refine,
        )
        if it < 0:
            return i
        out[i, :n] = f
    return -1


def preview_batch(
    models: list[SimModel], wrench: np.ndarray, *, duration_s: float, dt: float = 0.01, energy: bool = True
) -> BatchResult:
    """Run every model open loop for ``duration_s`` under the same body ``wrench`` (6,); with ``energy``
    False the thrusters' energy is not integrated (``BatchResult.energy_wh`` is NaN), for a caller that
    reads only the motion."""
    n_max = max(m.n_thrusters for m in models)
    count = len(models)
    stack = _stack(models)
    f_cmds = np.zeros((count, n_max))
    x0s = np.zeros((count, 13 + n_max))
    wrench = np.ascontiguousarray(wrench, dtype=float)
    x0s[:] = initial_state(n_max)
    failed = _allocate_all(
        np.asarray(stack.b_si),
        np.asarray(stack.f_min_n),
        np.asarray(stack.f_max_n),
        np.array([m.n_thrusters for m in models], dtype=np.int64),
        np.array([1.0 / (m.reference_length_m * m.reference_length_m) for m in models]),
        wrench,
        np.array([default_max_iterations(m.n_thrusters) for m in models], dtype=np.int64),
        DEFAULT_MAX_REFINEMENTS,
        f_cmds,
    )
    if failed >= 0:
        raise RuntimeError(f"box QP failed for layout {failed}; H is SPD by construction, so this is a bug")
    final = np.empty_like(x0s)
    done = np.zeros(count, dtype=np.int64)
    used = np.zeros(count)
    n_steps = int(round(duration_s / dt))
    _run_batch(x0s, f_cmds, dt, n_steps, stack, final, done, used, bool(energy))
    return BatchResult(final, done, f_cmds, n_steps, used / 3600.0 if energy else np.full(count, np.nan))
