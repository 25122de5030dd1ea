"""The simulation model of a design: the arrays the compiled equations of motion need.

Built once per layout from ``studio.vehicle.analysis.Analysis`` (the same numbers the studio shows), so the
simulator and the analysis can never disagree about mass, added mass, damping, fins or thrusters: the
fin, lift-centre and Munk numbers are read from the analysis' own linearised planes.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from dataclasses import dataclass

import numpy as np

from studio.physics.open_loop import LinearPlanes
from studio.physics.propeller import command_thrust, inflow_gain
from studio.sim.dynamics import ModelArrays
from studio.vehicle.analysis import Analysis
from studio.vehicle.performance import PowerLayout

__all__ = ["UNBOUNDED_N", "SimModel"]

#: Ideal thrust is unbounded; a finite stand-in for ±∞ keeps the fast-math kernels well defined.
UNBOUNDED_N = 1.0e300
#: Equal cells from zero to full throttle in each power curve's lookup index (about one measured point
#: per cell for the T200's 4 µs table).
POWER_CELLS = 128


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, order="C")
    a.setflags(write=False)
    return a


#: The cached properties of a ``SimModel`` that do not depend on the water current.
_STILL_WATER_CACHED = ("still_water_key", "_planes")


@dataclass(frozen=True, eq=False)
class SimModel:
    """Everything the dynamics need (``arrays``, the compiled kernels' input) and what describes it.

    SI units, body frame. Accessors (``m_rb``, ``d_lin``, ``b`` …) read the arrays.
    """

    thruster_names: tuple[str, ...]
    arrays: ModelArrays
    time_constant_s: np.ndarray
    """(N,) each thruster's lag (s), as designed (``arrays.inv_lag_1_s`` is 0 for an ideal actuator)."""
    reference_length_m: float
    stall_angle_rad: float | None
    lift_slope_per_rad: float
    """C_L'(0) of the lift table (0 without one), for the linearised planes."""
    ideal_thrust: bool = False
    """No lag and no saturation: the commanded wrench acts as commanded (see ``ideal``)."""
    has_power: bool = False
    """Every thruster has a curve, so the run's power and energy mean something (``arrays.power_w``)."""

    # -- accessors ----------------------------------------------------------------------------------
    @property
    def n_thrusters(self) -> int:
        """N."""
        return self.arrays.b_si.shape[1]

    @property
    def m_rb(self) -> np.ndarray:
        """(6, 6) rigid-body mass matrix about the body origin."""
        return self.arrays.m_rb_si

    @property
    def m_a(self) -> np.ndarray:
        """(6, 6) added mass about the body origin."""
        return self.arrays.m_a_si

    @property
    def m_inv(self) -> np.ndarray:
        """(6, 6) inverse of M_RB + M_A."""
        return self.arrays.m_inv_si

    @property
    def mass_matrix(self) -> np.ndarray:
        """(6, 6) M_RB + M_A."""
        return self.arrays.m_rb_si + self.arrays.m_a_si

    @property
    def d_lin(self) -> np.ndarray:
        """(6,) linear damping, positive: −[X_u, Y_v, Z_w, K_p, M_q, N_r]."""
        return self.arrays.d_lin_si

    @property
    def d_quad(self) -> np.ndarray:
        """(6,) quadratic damping, positive: −[X_u|u|, …]."""
        return self.arrays.d_quad_si

    @property
    def weight_n(self) -> float:
        """W (N)."""
        return self.arrays.weight_n

    @property
    def buoyancy_n(self) -> float:
        """B (N)."""
        return self.arrays.buoyancy_n

    @property
    def current_ned(self) -> np.ndarray:
        """(3,) water velocity, NED (m/s)."""
        return self.arrays.current_ned_m_s

    @property
    def b(self) -> np.ndarray:
        """(6, N) allocation matrix."""
        return self.arrays.b_si

    @property
    def f_min(self) -> np.ndarray:
        """(N,) −max reverse thrust at rest (N; jets included): the command's lower limit."""
        return self.arrays.f_min_n

    @property
    def f_max(self) -> np.ndarray:
        """(N,) max forward thrust at rest (N; jets included): the command's upper limit."""
        return self.arrays.f_max_n

    def advance_speeds(self, nu_r: np.ndarray) -> np.ndarray:
        """Return (K, N) each thruster's advance speed into forward thrust, b_jᵀν_r (m/s), for body velocities
        through the water ``nu_r`` (K, 6); reverse thrust's is the opposite."""
        return np.atleast_2d(np.asarray(nu_r, dtype=float)) @ np.asarray(self.arrays.b_si)

    def thrust_of(self, commands_n: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
        """Return (K, N) the signed thrust (N) commands (K, N) make at body velocities through the water
        ``nu_r`` (K, 6): ``propeller.command_thrust``, the arithmetic of the compiled dynamics."""
        c = np.atleast_2d(np.asarray(commands_n, dtype=float))
        va = self.advance_speeds(nu_r)
        g = np.asarray(self.arrays.inflow_gain)
        forward = c >= 0.0
        made = command_thrust(c, np.where(forward, va, -va), np.where(forward, g[:, 0], g[:, 1]))
        return np.where(forward, made, -made)

    def power_of(self, commands_n: np.ndarray) -> np.ndarray:
        """Return (K, N) each thruster's electrical power (W) at commands (K, N): its curve at the bollard
        thrust of the command (the compiled dynamics' P, thruster by thruster)."""
        c = np.atleast_2d(np.asarray(commands_n, dtype=float))
        a = self.arrays
        out = np.empty(c.shape)
        for j in range(c.shape[1]):
            for branch, rows in ((0, c[:, j] > 0.0), (1, c[:, j] < 0.0)):
                out[rows, j] = np.interp(
                    np.abs(c[rows, j]), a.power_command_n[j, branch], a.power_w[j, branch]
                )
        out[c == 0.0] = 0.0
        return out

    # -- construction -------------------------------------------------------------------------------
    @classmethod
    def from_analysis(cls, analysis: Analysis) -> SimModel:
        """Build the model of an analysed design (its water current included)."""
        d = analysis.design
        hs = analysis.hydrostatics
        planes = analysis.open_loop_planes
        table = analysis.lift_drag
        mass = analysis.mass.rigid_body_mass_matrix + analysis.added_mass
        fins = planes.fin_gain_kg_m.size
        gain, power, has_power = _thruster_arrays(analysis)
        arrays = ModelArrays(
            m_rb_si=_frozen(analysis.mass.rigid_body_mass_matrix),
            m_a_si=_frozen(analysis.added_mass),
            m_inv_si=_frozen(np.linalg.inv(mass)),
            d_lin_si=_frozen(-analysis.linear_damping),
            d_quad_si=_frozen(-analysis.quadratic_damping),
            d_fade_s_m=float(planes.d_fade_s_m),
            weight_n=float(hs.weight_n),
            buoyancy_n=float(hs.buoyancy_n),
            r_g_m=_frozen(analysis.mass.centre_of_gravity_m),
            r_b_m=_frozen(analysis.centre_of_buoyancy_m),
            drag_centres_m=_frozen(analysis.hull.drag_centres_m),
            current_ned_m_s=_frozen(np.array(d.water.current_ned_m_s)),
            # Lift from a table only when the design gives one (see dynamics); otherwise D(ν_r) alone.
            half_rho_area_kg_m=float(planes.half_rho_area_kg_m),
            lift_both_planes=bool(planes.lift_both_planes),
            lift_alpha_rad=_frozen(np.radians(table.alpha_deg)),
            lift_cl=_frozen(np.array(table.lift_coefficient)),
            lift_centre_m=_frozen(planes.lift_centre_m),
            munk_delta_kg=_frozen(planes.munk_delta_kg),
            fin_position_m=_frozen(planes.fin_position_m.reshape(fins, 3)),
            fin_normal=_frozen(planes.fin_normal.reshape(fins, 3)),
            fin_gain_kg_m=_frozen(planes.fin_gain_kg_m),
            b_si=_frozen(analysis.allocation_matrix),
            f_min_n=_frozen(analysis.thrust_min_n),
            f_max_n=_frozen(analysis.thrust_max_n),
            inv_lag_1_s=_frozen(1.0 / np.array([t.time_constant_s for t in d.thrusters])),
            inflow_gain=gain,
            **power,
        )
        return cls(
            thruster_names=d.thruster_names,
            arrays=arrays,
            time_constant_s=_frozen(np.array([t.time_constant_s for t in d.thrusters])),
            reference_length_m=analysis.reference_length_m,
            stall_angle_rad=None
            if analysis.stall_angle_deg is None
            else math.radians(analysis.stall_angle_deg),
            lift_slope_per_rad=float(planes.lift_slope_per_rad),
            has_power=has_power,
        )

    def _with(self, **changes) -> SimModel:
        return dataclasses.replace(self, arrays=self.arrays._replace(**changes))

    def with_current(self, current_ned_m_s: np.ndarray) -> SimModel:
        """Return the model in another water current (NED, m/s). What does not depend on the current — the
        still-water digest and the linearised planes — is found once, on this model, and shared, so that
        runs of one layout in many currents (each ``simulate`` with a current) do not find it again."""
        moved = self._with(current_ned_m_s=_frozen(np.asarray(current_ned_m_s, dtype=float)))
        for name in _STILL_WATER_CACHED:
            moved.__dict__[name] = getattr(self, name)
        return moved

    def ideal(self) -> SimModel:
        """Return the model with ideal thrust: no lag (1/T = 0, the loop writes the thrust into the state),
        no saturation (unbounded thrust) and no loss to inflow (g = 0), so the commanded wrench acts exactly
        as commanded. Power stays the curves' at each thrust (full throttle's beyond it)."""
        n = self.n_thrusters
        m = self._with(
            f_min_n=_frozen(np.full(n, -UNBOUNDED_N)),
            f_max_n=_frozen(np.full(n, UNBOUNDED_N)),
            inv_lag_1_s=_frozen(np.zeros(n)),
            inflow_gain=_frozen(np.zeros((n, 2))),
        )
        return dataclasses.replace(m, ideal_thrust=True)

    def without(
        self, *, damping: bool = False, restoring: bool = False, lift: bool = False, inflow: bool = False
    ) -> SimModel:
        """Return the model with some physics removed — for closed-form tests (energy, free rotation).
        ``lift`` removes the lift table's lift and the fins'; ``inflow`` the thrust lost to advance speed."""
        m = self
        if inflow:
            m = m._with(inflow_gain=_frozen(np.zeros_like(m.arrays.inflow_gain)))
        if damping:
            m = m._with(d_lin_si=_frozen(np.zeros(6)), d_quad_si=_frozen(np.zeros(6)))
        if restoring:
            m = m._with(buoyancy_n=m.weight_n, r_b_m=m.arrays.r_g_m)
        if lift:
            m = m._with(half_rho_area_kg_m=0.0, fin_gain_kg_m=_frozen(np.zeros_like(m.arrays.fin_gain_kg_m)))
        return m

    @functools.cached_property
    def still_water_key(self) -> str:
        """A digest of everything but the current: equal for models whose still-water physics and
        thrusters are equal (it keys the caches of the controller design and the stable speeds)."""
        digest = hashlib.sha1()
        for name, value in zip(self.arrays._fields, self.arrays):
            if name != "current_ned_m_s":
                digest.update(np.asarray(value, dtype=float).tobytes())
        digest.update(np.asarray(self.time_constant_s).tobytes())
        digest.update(b"ideal" if self.ideal_thrust else b"real")
        return digest.hexdigest()

    def linear_planes(self) -> LinearPlanes:
        """Return the linearised pitch and yaw planes of this model (``studio.physics.open_loop``)."""
        return self._planes

    @functools.cached_property
    def _planes(self) -> LinearPlanes:
        a = self.arrays
        return LinearPlanes(
            mass_matrix=self.mass_matrix,
            added_mass=np.asarray(a.m_a_si),
            d_lin=np.asarray(a.d_lin_si),
            d_quad=np.asarray(a.d_quad_si),
            d_fade_s_m=a.d_fade_s_m,
            drag_centres_m=np.asarray(a.drag_centres_m),
            weight_n=a.weight_n,
            buoyancy_n=a.buoyancy_n,
            r_g_m=np.asarray(a.r_g_m),
            r_b_m=np.asarray(a.r_b_m),
            half_rho_area_kg_m=a.half_rho_area_kg_m,
            lift_slope_per_rad=self.lift_slope_per_rad,
            lift_both_planes=a.lift_both_planes,
            lift_centre_m=np.asarray(a.lift_centre_m),
            munk_delta_kg=np.asarray(a.munk_delta_kg),
            fin_position_m=np.asarray(a.fin_position_m),
            fin_normal=np.asarray(a.fin_normal),
            fin_gain_kg_m=np.asarray(a.fin_gain_kg_m),
        )


def _thruster_arrays(analysis: Analysis) -> tuple[np.ndarray, dict[str, np.ndarray], bool]:
    """Return the thrusters' inflow gains (N, 2), their power tables (the ``power_*`` fields of
    ``ModelArrays``: the curves' points as commands, the bollard thrust times the jet share, with their
    power, slopes and lookup cells), and whether every thruster has a curve — from the power report's layout
    (``PowerLayout``: the jets, diameters, J₀ and curves of ``studio.vehicle.performance``)."""
    lay = PowerLayout.of(analysis)
    n = len(lay.curves)
    gain = np.zeros((n, 2))
    jets = np.column_stack([lay.jet_forward, lay.jet_reverse])
    branches: list[tuple[np.ndarray, np.ndarray]] = []
    for j, c in enumerate(lay.curves):
        if c is None:
            # No curve: thrust does not fall with inflow and costs nothing known (``has_power`` is False).
            branches += [(np.array([0.0, 1.0]), np.zeros(2))] * 2
            continue
        speeds = c.full_throttle_speed_rps
        for k, (t_max, table_n, table_w) in enumerate(
            (
                (c.max_forward_n, c.forward_thrust_n, c.forward_power_w),
                (c.max_reverse_n, c.reverse_thrust_n, c.reverse_power_w),
            )
        ):
            gain[j, k] = float(inflow_gain(t_max, speeds[k], lay.diameters[j], lay.j0[j], jets[j, k]))
            if jets[j, k] > 0.0:
                branches.append((jets[j, k] * np.asarray(table_n), np.asarray(table_w)))
            else:
                # A jet that leaves nothing: the command is held at 0, and costs nothing.
                branches.append((np.asarray(table_n), np.zeros(np.asarray(table_w).size)))
    # Pad every branch past full throttle (at least one point, so a lookup always has a point above it)
    # with its last power, the command still rising: a lookup there gives full throttle's power.
    m = max(t.size for t, _ in branches) + 1
    cmd, watts, slope = np.zeros((n, 2, m)), np.zeros((n, 2, m)), np.zeros((n, 2, m))
    index = np.zeros((n, 2, POWER_CELLS), dtype=np.int32)
    cells_per_n, full = np.zeros((n, 2)), np.zeros((n, 2))
    for i, (t, w) in enumerate(branches):
        j, k = divmod(i, 2)
        cmd[j, k, : t.size], watts[j, k, : t.size] = t, w
        cmd[j, k, t.size :] = t[-1] + 1e-9 * np.arange(1, m - t.size + 1)
        watts[j, k, t.size :] = w[-1]
        slope[j, k, : t.size - 1] = np.diff(w) / np.diff(t)
        # The cell index: for each of POWER_CELLS equal cells from 0 to full throttle, the last point at
        # or below the cell's start, so a lookup walks at most a point or two (``dynamics.thruster_power``).
        full[j, k] = t[-1]
        cells_per_n[j, k] = POWER_CELLS / t[-1]
        index[j, k] = np.searchsorted(t, np.arange(POWER_CELLS) * (t[-1] / POWER_CELLS), side="right") - 1
    index.setflags(write=False)
    power = {
        "power_command_n": _frozen(cmd),
        "power_w": _frozen(watts),
        "power_slope_w_n": _frozen(slope),
        "power_cell_index": index,
        "power_cells_per_n": _frozen(cells_per_n),
        "power_full_n": _frozen(full),
    }
    return _frozen(gain), power, all(c is not None for c in lay.curves)
