"""Thruster curves: bollard thrust, electrical power and shaft speed against ESC command and supply voltage.

A :class:`ThrusterCurve` holds a manufacturer's table (for the T200, Blue Robotics' *T200 Public Performance
Data 10–20 V*, September 2019): at each tabulated supply voltage, thrust (N, signed: reverse < 0), electrical
power (W) and shaft speed (rev/s) at each ESC command (µs). ``at_voltage`` interpolates the table linearly in
voltage at each command — the command is what the ESC is given, so rows at equal command are the ones to
blend — and returns a :class:`VoltageCurve`, which answers what a thruster at that voltage can do: its
full-throttle thrusts, its dead band, and the power and shaft speed of any thrust it makes.

Thrust against command is not quite monotonic in measured data (the T200's 14 V forward branch peaks at
1896 µs, 4.527 kgf, and reads 4.524 kgf at 1900 µs). Each branch is therefore reduced to its rising envelope:
walking out from neutral, a point is kept only when its thrust exceeds every thrust before it. Each thrust then
maps to the first (lowest) command that reaches it, and the full-throttle thrust is the branch's largest
(which is how the data sheet quotes it: 2.92 kgf reverse at 12 V is the 1104 µs point; 1100 µs reads 2.90).
Between the dead band's edge and zero, power and shaft speed are interpolated linearly to zero: the ESC
makes no steady thrust there (the source drops everything below 300 rev/min to zero), so a mean thrust that
small is a thruster switching between off and its smallest steady thrust.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.errors import DesignError

__all__ = ["KGF_N", "ThrusterCurve", "VoltageCurve"]

FloatArray = NDArray[np.float64]
#: Standard gravity: 1 kgf in N (ISO 80000-4).
KGF_N = 9.80665


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def _rising(order: np.ndarray, thrust: np.ndarray) -> np.ndarray:
    """Return the indices, in ``order``, of the points whose |thrust| exceeds every one before them."""
    keep = []
    best = 0.0
    for i in order:
        if abs(thrust[i]) > best:
            keep.append(i)
            best = abs(thrust[i])
    return np.array(keep, dtype=np.intp)


@dataclass(frozen=True, eq=False)
class VoltageCurve:
    """One thruster model at one supply voltage: what it can do and what it costs.

    Attributes
    ----------
    voltage_v : float
        Supply voltage, V.
    command_us, thrust_n, power_w, shaft_speed_rps : (K,) float
        The (interpolated) table: ESC command, signed bollard thrust, electrical power, shaft speed.
    forward_thrust_n, forward_power_w, forward_speed_rps, forward_command_us : (m,) float
        The forward branch's rising envelope, from zero thrust (at the dead band's edge) to full throttle.
    reverse_thrust_n, reverse_power_w, reverse_speed_rps, reverse_command_us : (m,) float
        The same for reverse thrust, thrust as a magnitude (≥ 0).
    """

    voltage_v: float
    neutral_us: float
    command_us: FloatArray
    thrust_n: FloatArray
    power_w: FloatArray
    shaft_speed_rps: FloatArray
    forward_thrust_n: FloatArray
    forward_power_w: FloatArray
    forward_speed_rps: FloatArray
    forward_command_us: FloatArray
    reverse_thrust_n: FloatArray
    reverse_power_w: FloatArray
    reverse_speed_rps: FloatArray
    reverse_command_us: FloatArray

    @classmethod
    def from_table(
        cls,
        voltage_v: float,
        command_us: FloatArray,
        thrust_n: FloatArray,
        power_w: FloatArray,
        shaft_speed_rps: FloatArray,
        neutral_us: float = 1500.0,
    ) -> VoltageCurve:
        """Build the curve from one voltage's table (commands increasing, reverse thrust < 0)."""
        command = np.asarray(command_us, dtype=float)
        thrust = np.asarray(thrust_n, dtype=float)
        power = np.asarray(power_w, dtype=float)
        speed = np.asarray(shaft_speed_rps, dtype=float)
        up = np.flatnonzero(command >= neutral_us)
        down = np.flatnonzero(command <= neutral_us)[::-1]
        branches = []
        for order, sign in ((up, 1.0), (down, -1.0)):
            kept = _rising(order[sign * thrust[order] > 0.0], thrust)
            if kept.size == 0:
                raise DesignError(
                    "thrust",
                    f"the table at {voltage_v:g} V has no {'forward' if sign > 0 else 'reverse'} thrust",
                )
            # The dead band's edge: the last command before the first thrust, at zero thrust, power and speed.
            first = kept[0]
            edge = float(command[first] - sign * (command[1] - command[0]))
            branches.append(
                (
                    np.concatenate([[0.0], np.abs(thrust[kept])]),
                    np.concatenate([[0.0], power[kept]]),
                    np.concatenate([[0.0], speed[kept]]),
                    np.concatenate([[edge], command[kept]]),
                )
            )
        (ft, fp, fs, fc), (rt, rp, rs, rc) = branches
        return cls(
            voltage_v=float(voltage_v),
            neutral_us=float(neutral_us),
            command_us=_frozen(command),
            thrust_n=_frozen(thrust),
            power_w=_frozen(power),
            shaft_speed_rps=_frozen(speed),
            forward_thrust_n=_frozen(ft),
            forward_power_w=_frozen(fp),
            forward_speed_rps=_frozen(fs),
            forward_command_us=_frozen(fc),
            reverse_thrust_n=_frozen(rt),
            reverse_power_w=_frozen(rp),
            reverse_speed_rps=_frozen(rs),
            reverse_command_us=_frozen(rc),
        )

    @functools.cached_property
    def content_key(self) -> tuple:
        """Every number of the curve (each table's bytes, the voltage and neutral), for memos kept by content:
        two curves with equal keys give equal bits in every computation made from them."""
        key: list[object] = []
        for field in fields(self):
            value = getattr(self, field.name)
            key.append(value.tobytes() if isinstance(value, np.ndarray) else float(value))
        return tuple(key)

    @property
    def max_forward_n(self) -> float:
        """Full-throttle forward bollard thrust, N."""
        return float(self.forward_thrust_n[-1])

    @property
    def max_reverse_n(self) -> float:
        """Full-throttle reverse bollard thrust (magnitude), N."""
        return float(self.reverse_thrust_n[-1])

    @property
    def min_forward_n(self) -> float:
        """Smallest steady forward thrust, N: below it the ESC's dead band gives none."""
        return float(self.forward_thrust_n[1])

    @property
    def min_reverse_n(self) -> float:
        """Smallest steady reverse thrust (magnitude), N."""
        return float(self.reverse_thrust_n[1])

    @property
    def dead_band_us(self) -> tuple[float, float]:
        """The dead band: the first and last command (µs) of the run about neutral that makes no thrust."""
        return float(self.reverse_command_us[0]), float(self.forward_command_us[0])

    @property
    def max_power_w(self) -> float:
        """Largest electrical power on either branch, W."""
        return float(max(self.forward_power_w.max(), self.reverse_power_w.max()))

    @property
    def full_throttle_speed_rps(self) -> tuple[float, float]:
        """Shaft speed at full forward and full reverse thrust, rev/s."""
        return float(self.forward_speed_rps[-1]), float(self.reverse_speed_rps[-1])

    def _branch(self, thrust_n: ArrayLike, forward: FloatArray, reverse: FloatArray) -> FloatArray:
        """Interpolate a branch quantity at each signed thrust (clipped to the branch's full throttle)."""
        f = np.asarray(thrust_n, dtype=float)
        mag = np.abs(f)
        return np.where(
            f >= 0.0,
            np.interp(mag, self.forward_thrust_n, forward),
            np.interp(mag, self.reverse_thrust_n, reverse),
        )

    def power_for_thrust(self, thrust_n: ArrayLike) -> FloatArray:
        """Return the electrical power (W) of each signed bollard thrust (N); beyond full throttle, full power."""
        return self._branch(thrust_n, self.forward_power_w, self.reverse_power_w)

    def current_for_thrust(self, thrust_n: ArrayLike) -> FloatArray:
        """Return the supply current (A) of each signed bollard thrust (N): power / voltage."""
        return self.power_for_thrust(thrust_n) / self.voltage_v

    def speed_for_thrust(self, thrust_n: ArrayLike) -> FloatArray:
        """Return the shaft speed (rev/s, ≥ 0) at each signed bollard thrust (N)."""
        return self._branch(thrust_n, self.forward_speed_rps, self.reverse_speed_rps)

    def command_for_thrust(self, thrust_n: ArrayLike) -> FloatArray:
        """Return the lowest ESC command (µs) that makes each signed bollard thrust; neutral for zero."""
        f = np.asarray(thrust_n, dtype=float)
        out = self._branch(f, self.forward_command_us, self.reverse_command_us)
        return np.where(f == 0.0, self.neutral_us, out)


@dataclass(frozen=True, eq=False)
class ThrusterCurve:
    """A thruster model's table at several supply voltages (see the module docstring).

    Attributes
    ----------
    name : str
        The model, e.g. ``T200``.
    voltages_v : (V,) float
        Tabulated supply voltages, increasing.
    command_us : (K,) float
        ESC commands, increasing, shared by every voltage.
    thrust_n, power_w, shaft_speed_rps : (V, K) float
        Signed bollard thrust, electrical power and shaft speed.
    source : str
        Where the table comes from, and what in it is measured and what modelled.
    """

    name: str
    voltages_v: FloatArray
    command_us: FloatArray
    thrust_n: FloatArray
    power_w: FloatArray
    shaft_speed_rps: FloatArray
    source: str
    neutral_us: float = 1500.0

    def __post_init__(self) -> None:
        v = np.asarray(self.voltages_v, dtype=float)
        c = np.asarray(self.command_us, dtype=float)
        shape = (v.size, c.size)
        for name in ("thrust_n", "power_w", "shaft_speed_rps"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != shape:
                raise DesignError(name, f"must have shape {shape} (voltages × commands), got {arr.shape}")
            object.__setattr__(self, name, _frozen(arr))
        if v.size < 1 or np.any(np.diff(v) <= 0.0):
            raise DesignError("voltages_v", f"must be increasing, got {v.tolist()}")
        if c.size < 3 or np.any(np.diff(c) <= 0.0):
            raise DesignError("command_us", "must be increasing")
        object.__setattr__(self, "voltages_v", _frozen(v))
        object.__setattr__(self, "command_us", _frozen(c))

    @property
    def voltage_range_v(self) -> tuple[float, float]:
        """The lowest and highest tabulated voltage, V."""
        return float(self.voltages_v[0]), float(self.voltages_v[-1])

    def at_voltage(self, voltage_v: float) -> VoltageCurve:
        """Return the curve at ``voltage_v``, linear in voltage at each command between the two nearest rows.

        Raises DesignError (field ``supply_voltage_v``) outside the tabulated range: the table is not
        extrapolated.
        """
        lo, hi = self.voltage_range_v
        if not (isinstance(voltage_v, (int, float)) and math.isfinite(voltage_v)):
            raise DesignError("supply_voltage_v", f"must be a number in V, got {voltage_v!r}")
        if not lo - 1e-9 <= voltage_v <= hi + 1e-9:
            raise DesignError(
                "supply_voltage_v",
                f"{voltage_v:g} V is outside the {self.name} table ({lo:g}–{hi:g} V); it is not extrapolated",
            )
        k = int(
            np.clip(
                np.searchsorted(self.voltages_v, voltage_v, side="right") - 1, 0, self.voltages_v.size - 2
            )
        )
        if self.voltages_v.size == 1:
            w, k = 0.0, 0
            rows = (self.thrust_n[0], self.power_w[0], self.shaft_speed_rps[0])
        else:
            v0, v1 = self.voltages_v[k], self.voltages_v[k + 1]
            w = float(np.clip((voltage_v - v0) / (v1 - v0), 0.0, 1.0))
            rows = tuple(
                (1.0 - w) * a[k] + w * a[k + 1] for a in (self.thrust_n, self.power_w, self.shaft_speed_rps)
            )
        return VoltageCurve.from_table(float(voltage_v), self.command_us, *rows, neutral_us=self.neutral_us)
