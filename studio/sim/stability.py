"""Open-loop stability at a cruising speed: eigenvalues of the linearised pitch and yaw planes.

The Munk moment, (Z_ẇ − X_u̇)·u·w in pitch and (X_u̇ − Y_v̇)·u·v in yaw, turns a streamlined hull
broadside to the flow: in yaw at any speed (nothing restores heading), in pitch above the speed where
it beats the metacentric restoring moment W·BG (Fossen 2021, §7.5 on straight-line stability). The
terms stay in the model; this indicator says whether the open-loop vehicle can hold a course.

The linearisation is taken numerically (central differences) from the same compiled equations of
motion the simulator integrates, about steady straight motion at speed U through still water with the
surge force that balances the drag, so it can never disagree with the simulation. It is the second
method that ``studio.physics.open_loop`` (the same planes in closed form, which the analysis and the
run summaries use) is tested against.
Pitch plane states (w, q, θ); yaw plane states (v, r) — heading ψ has no restoring term and only adds a
zero eigenvalue, so it is left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from studio.physics.open_loop import Verdict, mode_verdict, neutral_mode_words
from studio.physics.quaternion import quat_from_euler
from studio.sim.dynamics import state_derivative
from studio.sim.integrator import initial_state
from studio.sim.model import SimModel

__all__ = ["PlaneStability", "plane_stability"]

STEP = 1e-6


@dataclass(frozen=True)
class PlaneStability:
    """Eigenvalues (1/s) of the linearised pitch (w, q, θ) and yaw (v, r) planes at ``speed_m_s``."""

    speed_m_s: float
    pitch_eigenvalues: np.ndarray
    yaw_eigenvalues: np.ndarray

    @property
    def pitch_verdict(self) -> Verdict:
        """``stable``, ``neutral`` or ``unstable`` (``studio.physics.open_loop.mode_verdict``)."""
        return mode_verdict(self.pitch_eigenvalues)

    @property
    def yaw_verdict(self) -> Verdict:
        """``stable``, ``neutral`` or ``unstable`` (``studio.physics.open_loop.mode_verdict``)."""
        return mode_verdict(self.yaw_eigenvalues)

    @property
    def pitch_stable(self) -> bool:
        """Every pitch-plane mode decays (the eigenvalues in the open left half-plane, beyond neutral)."""
        return self.pitch_verdict == "stable"

    @property
    def yaw_stable(self) -> bool:
        """Every yaw-plane mode decays (the eigenvalues in the open left half-plane, beyond neutral)."""
        return self.yaw_verdict == "stable"

    def describe(self) -> list[str]:
        """Sentences for the designer, e.g. 'open-loop unstable in yaw at 1 m/s (time to double 0.8 s)'."""
        out = []
        for name, eig, verdict in (
            ("pitch", self.pitch_eigenvalues, self.pitch_verdict),
            ("yaw", self.yaw_eigenvalues, self.yaw_verdict),
        ):
            worst = float(np.real(eig).max())
            if verdict == "stable":
                out.append(
                    f"open-loop stable in {name} at {self.speed_m_s:g} m/s (slowest mode decays with "
                    f"time constant {1.0 / -worst:.2g} s)"
                )
            elif verdict == "neutral":
                out.append(
                    f"neutral in {name} at {self.speed_m_s:g} m/s: {neutral_mode_words(eig)}, so a "
                    "disturbance there neither grows nor decays"
                )
            else:
                out.append(
                    f"open-loop unstable in {name} at {self.speed_m_s:g} m/s (a disturbance doubles every "
                    f"{np.log(2.0) / worst:.2g} s): needs active {name} control"
                )
        return out


def _nu_dot(model: SimModel, x: np.ndarray, tau_ext: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    state_derivative(x, np.zeros(model.n_thrusters), tau_ext, model.arrays, out)
    return out[7:13]


def plane_stability(model: SimModel, speed_m_s: float) -> PlaneStability:
    """Return the pitch- and yaw-plane eigenvalues of ``model`` moving straight ahead at ``speed_m_s``."""
    still = model.with_current(np.zeros(3))
    u = float(speed_m_s)
    drag = still.d_lin[0] * u + still.d_quad[0] * abs(u) * u
    tau = np.array([drag, 0.0, 0.0, 0.0, 0.0, 0.0])
    base = initial_state(still.n_thrusters, velocity=(u, 0, 0, 0, 0, 0))

    def perturbed(kind: str, h: float) -> np.ndarray:
        x = base.copy()
        if kind == "theta":
            x[3:7] = quat_from_euler(0.0, h, 0.0)
        else:
            x[7 + {"v": 1, "w": 2, "q": 4, "r": 5}[kind]] += h
        return _nu_dot(still, x, tau)

    def jacobian(kinds: tuple[str, ...], rows: tuple[int, ...]) -> np.ndarray:
        cols = [(perturbed(k, STEP) - perturbed(k, -STEP))[list(rows)] / (2 * STEP) for k in kinds]
        return np.array(cols).T

    # Pitch plane: d/dt [w, q, θ] = [J_w,q,θ of (ẇ, q̇); θ̇ = q].
    a_pitch = np.zeros((3, 3))
    a_pitch[0:2, :] = jacobian(("w", "q", "theta"), (2, 4))
    a_pitch[2, 1] = 1.0
    a_yaw = jacobian(("v", "r"), (1, 5))
    return PlaneStability(u, np.linalg.eigvals(a_pitch), np.linalg.eigvals(a_yaw))
