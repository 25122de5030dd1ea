"""Thruster catalog: models by name, with their measured curves, limits, masses and sizes.

Each curve-backed model reads its table from the package's data files (``studio/data/thrusters/*.csv``, read
with ``importlib.resources``; each file's header names its source and says what in it is measured and what
modelled):

- ``t200.csv`` — Blue Robotics, *T200 Public Performance Data 10–20 V* (September 2019): measured thrust,
  current, power and shaft speed against ESC command at 10, 12, 14, 16, 18 and 20 V, copied unchanged.
- ``t100.csv`` — the T100's data-sheet figures (2.36 kgf forward, 1.85 kgf reverse, 135 W at 12 V), with the
  shape against command and voltage taken from the T200's table: a model (``tools/make_t100_curve.py``).

``T200`` and ``T100`` follow the design's supply voltage (``Design.electrical``; the nominal voltage when the
design names none); ``T200-16V``, ``T200-12V`` and ``T100-12V`` are the same thrusters at a stated voltage.
Limits are full-throttle bollard thrust from the curve at the voltage (the largest thrust on each branch, as
the data sheets quote it). Masses and displacements are the data sheets' (344 g in air, 156 g in water for the
T200; 295 g and 135 g for the T100, i.e. 0.188 L and 0.160 L displaced); propeller and nozzle sizes too (76 mm
propeller, 100 mm nozzle, 113 mm and 102 mm long). The time constant is not on the data sheets: an estimate of
the spin-up (≈ 0.1 s for these sizes).

Advance speed (``studio.physics.propeller``): Blue Robotics publishes no inflow data, so the zero-thrust
advance ratio J₀ = 0.9 is assumed — of the order that ducted propellers of pitch ratio near one reach (the
Wageningen Ka series in nozzle 19A; Kuiper 1992, *The Wageningen Propeller Series*) — and stated as assumed.
"""

from __future__ import annotations

import functools
import importlib.resources
from dataclasses import dataclass

import numpy as np

from studio.physics.thruster_curve import KGF_N, ThrusterCurve, VoltageCurve

__all__ = ["CATALOG", "KGF_N", "ThrusterModel", "curve", "lookup", "model_voltage", "voltage_curve"]

#: Assumed zero-thrust advance ratio of the Blue Robotics propellers (see the module docstring).
ASSUMED_J0 = 0.9


@dataclass(frozen=True)
class ThrusterModel:
    """A thruster model: its limits (at ``voltage_v``), mass, size and where its figures come from.

    Forces in N, mass in kg, volume in m³, lengths in m. ``curve`` names the data file (``t200``) of a
    curve-backed model; ``pinned_voltage`` says whether the model runs at ``voltage_v`` always (``T200-12V``)
    or follows the design's supply, ``voltage_v`` then being its nominal voltage.
    """

    name: str
    max_forward_n: float
    max_reverse_n: float
    time_constant_s: float
    mass_kg: float
    volume_m3: float
    source: str
    curve: str | None = None
    voltage_v: float | None = None
    pinned_voltage: bool = True
    propeller_diameter_m: float = 0.076
    nozzle_diameter_m: float = 0.100
    length_m: float = 0.113
    zero_thrust_advance_ratio: float = ASSUMED_J0


def _read_table(stem: str) -> tuple[np.ndarray, str]:
    """Return the rows (voltage, command, rpm, current, power, thrust_kgf) of data file ``stem`` and its header."""
    text = (
        importlib.resources.files("studio")
        .joinpath("data")
        .joinpath("thrusters")
        .joinpath(f"{stem}.csv")
        .read_text(encoding="utf-8")
    )
    lines = text.splitlines()
    header = [line[1:].strip() for line in lines if line.startswith("#")]
    body = [line for line in lines if line and not line.startswith("#")]
    if body[0].split(",") != ["voltage_v", "command_us", "rpm", "current_a", "power_w", "thrust_kgf"]:
        raise ValueError(f"thruster data file {stem}.csv has unexpected columns {body[0]!r}")
    rows = np.array([[float(v) for v in line.split(",")] for line in body[1:]])
    return rows, " ".join(header)


def curve(name: str) -> ThrusterCurve:
    """Return the measured (or modelled) curve of model ``name`` (``T200-12V``) or data file (``t200``)."""
    stem = CATALOG[name].curve if name in CATALOG else name
    if stem is None:
        raise KeyError(f"thruster model {name!r} has no curve")
    return _curve_file(stem)


@functools.cache
def _curve_file(stem: str) -> ThrusterCurve:
    rows, source = _read_table(stem)
    voltages = np.unique(rows[:, 0])
    commands = np.unique(rows[:, 1])
    grid = np.full((voltages.size, commands.size, 3), np.nan)
    vi = np.searchsorted(voltages, rows[:, 0])
    ci = np.searchsorted(commands, rows[:, 1])
    # Power from the power column; thrust from kgf; shaft speed from rev/min (see the file's header).
    grid[vi, ci] = np.column_stack([rows[:, 5] * KGF_N, rows[:, 4], rows[:, 2] / 60.0])
    if np.isnan(grid).any():
        raise ValueError(f"thruster data file {stem}.csv does not cover every command at every voltage")
    return ThrusterCurve(
        name=stem.upper(),
        voltages_v=voltages,
        command_us=commands,
        thrust_n=grid[:, :, 0],
        power_w=grid[:, :, 1],
        shaft_speed_rps=grid[:, :, 2],
        source=source,
    )


@functools.lru_cache(maxsize=256)
def voltage_curve(name: str, voltage_v: float) -> VoltageCurve:
    """Return model ``name``'s curve at ``voltage_v`` (cached: the analysis asks on every call)."""
    return curve(name).at_voltage(voltage_v)


def model_voltage(model: ThrusterModel, supply_voltage_v: float | None) -> float | None:
    """Return the voltage model ``model`` runs at: its own if pinned, else the supply's, else its nominal."""
    if model.curve is None:
        return None
    if model.pinned_voltage or supply_voltage_v is None:
        return model.voltage_v
    return supply_voltage_v


_T200_MASS = "344 g in air, 156 g in water (0.188 L displaced); 76 mm propeller, 100 mm nozzle, 113 mm long"
_T100_MASS = "295 g in air, 135 g in water (0.160 L displaced); 76 mm propeller, 100 mm nozzle, 102 mm long"


def _entry(
    name: str,
    stem: str,
    voltage: float,
    pinned: bool,
    time_constant: float,
    mass: float,
    volume: float,
    length: float,
    note: str,
) -> ThrusterModel:
    c = _curve_file(stem).at_voltage(voltage)
    where = f"at {voltage:g} V" if pinned else f"following the supply voltage (nominal {voltage:g} V)"
    return ThrusterModel(
        name=name,
        max_forward_n=c.max_forward_n,
        max_reverse_n=c.max_reverse_n,
        time_constant_s=time_constant,
        mass_kg=mass,
        volume_m3=volume,
        source=f"{note}, {where}: {c.max_forward_n / KGF_N:.2f} kgf forward, {c.max_reverse_n / KGF_N:.2f} kgf "
        f"reverse at full throttle",
        curve=stem,
        voltage_v=voltage,
        pinned_voltage=pinned,
        length_m=length,
    )


_T200_NOTE = f"Blue Robotics T200, T200 Public Performance Data 10-20 V (Sept 2019); {_T200_MASS}"
_T100_NOTE = f"Blue Robotics T100 data sheet, curve modelled from the T200's (see t100.csv); {_T100_MASS}"

CATALOG: dict[str, ThrusterModel] = {
    m.name: m
    for m in (
        _entry("T200", "t200", 16.0, False, 0.1, 0.344, 0.000188, 0.113, _T200_NOTE),
        _entry("T200-16V", "t200", 16.0, True, 0.1, 0.344, 0.000188, 0.113, _T200_NOTE),
        _entry("T200-12V", "t200", 12.0, True, 0.1, 0.344, 0.000188, 0.113, _T200_NOTE),
        _entry("T100", "t100", 12.0, False, 0.08, 0.295, 0.000160, 0.102, _T100_NOTE),
        _entry("T100-12V", "t100", 12.0, True, 0.08, 0.295, 0.000160, 0.102, _T100_NOTE),
    )
}


def lookup(name: str) -> ThrusterModel:
    """Return the catalog entry ``name``; KeyError lists the known models."""
    try:
        return CATALOG[name]
    except KeyError:
        raise KeyError(
            f"unknown thruster model {name!r}; known models: {', '.join(sorted(CATALOG))}"
        ) from None
