"""``fossen``: the vehicle as a PythonVehicleSimulator class (one Python file, numpy only).

PythonVehicleSimulator (Fossen's Python toolbox, ``cybergalactic/PythonVehicleSimulator``) runs a vehicle
in ``lib/mainLoop.py``'s ``simulate(N, sampleTime, vehicle)``: it starts from ``vehicle.nu`` and
``vehicle.u_actual``, sizes its log from ``vehicle.dimU``, picks the control law by
``vehicle.controlMode`` (``'stepInput'`` calls ``vehicle.stepInput(t)``; an unknown mode leaves
``u_control`` unset and the loop fails), then steps
``nu, u_actual = vehicle.dynamics(eta, nu, u_actual, u_control, sampleTime)`` and
``eta = attitudeEuler(eta, nu, sampleTime)``; ``printVehicleinfo`` beside it reads ``name``, ``L`` and
``controlDescription``. The written class has all of these: its control mode ``stepInput`` holds the
thrusters at the command given to its constructor (``u_control``, N per thruster; zero by default), stated
in ``controlDescription``; its ``dynamics`` takes one forward-Euler step, as PVS's vehicles do; and it adds
``derivatives`` (ν̇ and the thrusters' u̇) and ``eta_dot`` so that any integrator can run it. Its numbers are the studio's: M_RB and M_A about the
body origin, linear and quadratic damping at the hull's drag centres, W and B at the CG and CB, the
allocation matrix B (τ = B·u), the thrust limits (``limits``: the analysis's by default, jet shares
included), each thruster's first-order lag and the lift table.
Frames are Fossen's, the studio's own: NED earth, FRD body; η = [x y z φ θ ψ] (zyx Euler angles).
"""

from __future__ import annotations

import re

import numpy as np

from studio.io.exports.bundle import file_stem
from studio.io.exports.frames import clean
from studio.io.exports.limits import ExportLimits, export_limits
from studio.vehicle.analysis import Analysis

__all__ = ["class_name", "fossen_module", "module_name"]


def class_name(design_name: str) -> str:
    """Return a PEP 8 class name for the design (``paper-oval-hover`` → ``PaperOvalHover``)."""
    words = [w for w in re.split(r"[^A-Za-z0-9]+", design_name) if w]
    name = "".join(w[:1].upper() + w[1:] for w in words) or "Vehicle"
    return name if name[0].isalpha() else f"Vehicle{name}"


def module_name(design_name: str) -> str:
    """Return the file's module name: the design's file stem as a Python identifier."""
    name = re.sub(r"\W", "_", file_stem(design_name)).lower()
    return name if name[:1].isalpha() else f"vehicle_{name}"


def _array(values: object) -> str:
    """Return a numpy literal of ``values`` with every float in its exact shortest form."""
    arr = np.asarray(values, dtype=float)

    def fmt(a: np.ndarray) -> str:
        if a.ndim == 1:
            return "[" + ", ".join(repr(clean(v)) for v in a) + "]"
        return "[\n" + ",\n".join("            " + fmt(row) for row in a) + "\n        ]"

    return f"np.array({fmt(arr)})"


_TEMPLATE = '''"""{name}: a 6-DoF vehicle model written by AUV Studio, in PythonVehicleSimulator's style.

Usage, in PythonVehicleSimulator's own loop (lib/mainLoop.py; forward Euler at sampleTime):
    from python_vehicle_simulator.lib import simulate
    from {module} import {cls}
    vehicle = {cls}("stepInput", u_control=[...])   # thrust held on each thruster, N ({n} values)
    simTime, simData = simulate(N, sampleTime, vehicle)
or step it yourself (nu, u_actual = vehicle.dynamics(eta, nu, u_actual, u_control, sampleTime)), or run
any integrator on (eta, nu, u_actual) with vehicle.eta_dot and vehicle.derivatives.
Thrusters, in the order of u: {thruster_list}.
{limits_note}.

Frames: NED earth, FRD body (x forward, y starboard, z down), origin {origin!r}.
eta = [x y z (m), phi theta psi (rad, zyx)], nu = [u v w (m/s), p q r (rad/s)], SI units throughout.
Equations (Fossen 2021, Eq. 6.1): M_RB nu_dot + M_A nu_r_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r
+ g(eta) = B u (+ lift), nu_r = nu - nu_c; thrusters: u_dot = (sat(u_control) - u_actual) / T_n.
Not included: the water's free surface, thrust falling with inflow speed, propeller torque.
"""

from __future__ import annotations

import math

import numpy as np


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _coriolis(m, nu):
    """C(nu) nu for a symmetric 6x6 mass matrix (Fossen 2021, Thm 3.2): [w x a; v x a + w x c]."""
    ac = m @ nu
    return np.concatenate([_cross(nu[3:6], ac[0:3]), _cross(nu[0:3], ac[0:3]) + _cross(nu[3:6], ac[3:6])])


def rotation(phi, theta, psi):
    """R_b^n(Theta), body -> NED, zyx convention (Fossen 2021, Eq. 2.18)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
            [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
            [-sth, cth * sphi, cth * cphi],
        ]
    )


class {cls}:
    """{description}"""

    def __init__(self, controlSystem="stepInput", u_control=None):
        if controlSystem != "stepInput":
            raise ValueError(f"controlSystem must be 'stepInput' (hold the thrusters at u_control), got {{controlSystem!r}}")
        u_hold = np.zeros({n}) if u_control is None else np.array(u_control, dtype=float).reshape(-1)
        if u_hold.shape != ({n},) or not np.all(np.isfinite(u_hold)):
            raise ValueError(f"u_control must be {n} finite thrusts in N, one per thruster, got {{u_control!r}}")
        self.name = {name!r}
        self.L = {length!r}  # length of the hull along body x (m)
        self.controls = {controls!r}
        self.dimU = {n}
        self.controlMode = controlSystem
        self.u_hold = u_hold  # the thrust command stepInput holds (N), before the limits saturate it
        self.controlDescription = "Step input: thrusters held at u_control = " + np.array2string(
            u_hold, precision=4, separator=", "
        ) + " N"
        self.nu = np.zeros(6)
        self.u_actual = np.zeros({n})
        # Rigid-body and added mass about the body origin (kg, kg m, kg m^2).
        self.MRB = {mrb}
        self.MA = {ma}
        self.M = self.MRB + self.MA
        self.Minv = np.linalg.inv(self.M)
        # Damping, positive: -[X_u Y_v Z_w K_p M_q N_r] (N s/m, N m s) and -[X_u|u| ...] (kg/m, kg m^2).
        self.D_lin = {d_lin}
        self.D_quad = {d_quad}
        # Row k: where the drag for flow along body axis k acts (m).
        self.drag_centres = {drag}
        self.W = {weight!r}  # weight (N)
        self.B = {buoyancy!r}  # buoyancy (N)
        self.r_bg = {r_g}  # centre of gravity (m)
        self.r_bb = {r_b}  # centre of buoyancy (m)
        # Allocation matrix: tau = self.T @ u, column i = [d_i; r_i x d_i] (N per N, N m per N).
        self.T = {alloc}
        self.u_max = {u_max}  # forward thrust limit (N)
        self.u_min = {u_min}  # reverse thrust limit, negative (N)
        self.T_n = {t_n}  # thruster time constants (s)
        self.V_c = {current}  # water current in NED (m/s)
        # Lift in the vertical plane from a C_L(alpha) table on the hull; half_rho_A = 0 means none.
        self.half_rho_A = {half_rho_a!r}
        self.lift_alpha = {alpha}  # rad
        self.lift_CL = {cl}

    def eta_dot(self, eta, nu):
        """[p_dot; Theta_dot] = [R(Theta) v; T(Theta) w] (Fossen 2021, Eq. 2.53)."""
        phi, theta, psi = eta[3], eta[4], eta[5]
        cphi, sphi, cth, tth = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
        t = np.array([[1.0, sphi * tth, cphi * tth], [0.0, cphi, -sphi], [0.0, sphi / cth, cphi / cth]])
        return np.concatenate([rotation(phi, theta, psi) @ nu[0:3], t @ nu[3:6]])

    def restoring(self, eta):
        """g(eta): weight at r_bg, buoyancy at r_bb (Fossen 2021, Eq. 4.6)."""
        down = rotation(eta[3], eta[4], eta[5])[2]  # the NED down axis seen in the body
        f_g, f_b = self.W * down, -self.B * down
        return -np.concatenate([f_g + f_b, _cross(self.r_bg, f_g) + _cross(self.r_bb, f_b)])

    def _lift(self, u_r, w_r, fx, fz):
        """Top the damping's force normal to the flow up to the table's lift (X, Z), as AUV Studio does."""
        speed = math.hypot(u_r, w_r)
        if self.half_rho_A <= 0.0 or speed < 1e-9:
            return 0.0, 0.0
        alpha = math.atan2(w_r, abs(u_r))
        a, last = abs(alpha), self.lift_alpha[-1]
        if a >= last:
            cl = self.lift_CL[-1] * (0.5 * math.pi - a) / (0.5 * math.pi - last) if last < 0.5 * math.pi else self.lift_CL[-1]
        else:
            cl = float(np.interp(a, self.lift_alpha, self.lift_CL))
        cl = cl if alpha >= 0.0 else -cl
        s = 1.0 if u_r >= 0.0 else -1.0
        lx, lz = self.half_rho_A * speed * cl * s * w_r, -self.half_rho_A * speed * cl * abs(u_r)
        nx, nz = s * w_r / speed, -abs(u_r) / speed
        along = fx * nx + fz * nz
        return lx - along * nx, lz - along * nz

    def derivatives(self, eta, nu, u_actual, u_control):
        """Return (nu_dot, u_actual_dot) for thrust command u_control (N)."""
        v_c = rotation(eta[3], eta[4], eta[5]).T @ self.V_c
        nu_r = np.concatenate([nu[0:3] - v_c, nu[3:6]])
        w = nu[3:6]
        tau = self.T @ u_actual - _coriolis(self.MRB, nu) - _coriolis(self.MA, nu_r) - self.restoring(eta)
        forces = np.zeros(3)
        for k in range(3):
            c = self.drag_centres[k]
            speed = (nu_r[0:3] + _cross(w, c))[k]
            f = np.zeros(3)
            f[k] = -(self.D_lin[k] + self.D_quad[k] * abs(speed)) * speed
            forces[k] = f[k]
            tau[0:3] += f
            tau[3:6] += _cross(c, f)
        tau[3:6] -= (self.D_lin[3:6] + self.D_quad[3:6] * np.abs(w)) * w
        lx, lz = self._lift(nu_r[0], nu_r[2], forces[0], forces[2])
        lift = np.array([lx, 0.0, lz])
        tau[0:3] += lift
        tau[3:6] += _cross(self.drag_centres[0], lift)
        # + M_A nu_c_dot, nu_c_dot = [-w x v_c; 0] for a current fixed in NED (Fossen 2021, 10.3).
        tau += self.MA @ np.concatenate([-_cross(w, v_c), np.zeros(3)])
        u_sat = np.minimum(np.maximum(u_control, self.u_min), self.u_max)
        return self.Minv @ tau, (u_sat - u_actual) / self.T_n

    def dynamics(self, eta, nu, u_actual, u_control, sampleTime):
        """One forward-Euler step of nu and u_actual (PythonVehicleSimulator's contract)."""
        nu_dot, u_dot = self.derivatives(eta, nu, u_actual, u_control)
        return nu + sampleTime * nu_dot, u_actual + sampleTime * u_dot

    def stepInput(self, t):
        """The command of control mode 'stepInput': u_control from the constructor, held for all t (N)."""
        return self.u_hold.copy()
'''


def fossen_module(analysis: Analysis, *, limits: ExportLimits | None = None) -> bytes:
    """Return the Python source of the vehicle class (see the module docstring); ``u_max``/``u_min`` are
    ``limits`` (default: the analysis's, ``export_limits``)."""
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    table = analysis.lift_drag
    ref_area = table.reference_area_m2 or analysis.hull.reference_area_m2
    hs = analysis.hydrostatics
    text = _TEMPLATE.format(
        name=design.name,
        module=module_name(design.name),
        cls=class_name(design.name),
        origin=design.body_origin,
        description=(design.description or design.name).replace('"""', "'''"),
        controls=[f"{t.name} thrust (N)" for t in design.thrusters],
        thruster_list=", ".join(f"{i}: {t.name}" for i, t in enumerate(design.thrusters)),
        limits_note=lim.note()[:1].upper() + lim.note()[1:],
        length=clean(float(analysis.hull.extents_m[0])),
        n=len(design.thrusters),
        mrb=_array(analysis.mass.rigid_body_mass_matrix),
        ma=_array(analysis.added_mass),
        d_lin=_array(-np.asarray(analysis.linear_damping)),
        d_quad=_array(-np.asarray(analysis.quadratic_damping)),
        drag=_array(analysis.hull.drag_centres_m),
        weight=clean(hs.weight_n),
        buoyancy=clean(hs.buoyancy_n),
        r_g=_array(analysis.mass.centre_of_gravity_m),
        r_b=_array(analysis.centre_of_buoyancy_m),
        alloc=_array(analysis.allocation_matrix),
        u_max=_array(lim.forward_n),
        u_min=_array(-np.asarray(lim.reverse_n)),
        t_n=_array([t.time_constant_s for t in design.thrusters]),
        current=_array(design.water.current_ned_m_s),
        half_rho_a=clean(0.5 * design.water.density_kg_m3 * ref_area if analysis.lift_drag_given else 0.0),
        alpha=_array(np.radians(table.alpha_deg)),
        cl=_array(table.lift_coefficient),
    )
    return text.encode("utf-8")
