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
from studio.vehicle.curve_table import CurveTable, curve_from_rows, parse_curve_csv

__all__ = [
    "CATALOG",
    "KGF_N",
    "ThrusterModel",
    "curve",
    "curve_at",
    "lookup",
    "model_voltage",
    "resolve",
    "user_model",
    "voltage_curve",
]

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
    table: ThrusterCurve | None = None
    """The curve itself: the data file's (``curve``) or, for a designer's curve, the design's table."""
    user: bool = False
    """A designer's curve (``Design.thruster_curves``): limits from it, mass and size the thruster's own."""


def _read_table(stem: str) -> tuple[np.ndarray, str]:
    """Return the rows (voltage, command, rpm, current, power, thrust_kgf) of data file ``stem`` and its header,
    read by the same strict reader as a designer's curve file (``studio.vehicle.curve_table``)."""
    text = (
        importlib.resources.files("studio")
        .joinpath("data")
        .joinpath("thrusters")
        .joinpath(f"{stem}.csv")
        .read_text(encoding="utf-8")
    )
    table = parse_curve_csv(text, name=stem.upper(), file_name=f"{stem}.csv")
    header = [line[1:].strip() for line in text.splitlines() if line.startswith("#")]
    return np.asarray(table.rows, dtype=float), " ".join(header)


def curve(name: str) -> ThrusterCurve:
    """Return the measured (or modelled) curve of model ``name`` (``T200-12V``) or data file (``t200``)."""
    stem = CATALOG[name].curve if name in CATALOG else name
    if stem is None:
        raise KeyError(f"thruster model {name!r} has no curve")
    return _curve_file(stem)


@functools.cache
def _curve_file(stem: str) -> ThrusterCurve:
    rows, source = _read_table(stem)
    return curve_from_rows(rows, name=stem.upper(), source=source)


@functools.lru_cache(maxsize=256)
def voltage_curve(name: str, voltage_v: float) -> VoltageCurve:
    """Return model ``name``'s curve at ``voltage_v`` (cached: the analysis asks on every call)."""
    return _table_at(curve(name), voltage_v)


@functools.lru_cache(maxsize=256)
def _table_at(table: ThrusterCurve, voltage_v: float) -> VoltageCurve:
    return table.at_voltage(voltage_v)


def curve_at(entry: ThrusterModel, voltage_v: float) -> VoltageCurve:
    """Return the curve of model ``entry`` (catalog or designer's) at ``voltage_v``; the one door every figure
    of a thruster's power, speed and limits goes through. KeyError when the model has no curve."""
    if entry.table is None:
        raise KeyError(f"thruster model {entry.name!r} has no curve")
    return _table_at(entry.table, float(voltage_v))


def user_model(table: CurveTable) -> ThrusterModel:
    """Return the model of a designer's curve: it follows the supply voltage (its nominal: the table's highest);
    its mass, displaced volume and time constant are the thruster's own (the table gives none)."""
    nominal = table.nominal_voltage_v
    at = _table_at(table.curve, nominal)
    return ThrusterModel(
        name=table.name,
        max_forward_n=at.max_forward_n,
        max_reverse_n=at.max_reverse_n,
        time_constant_s=0.1,
        mass_kg=0.0,
        volume_m3=0.0,
        source=f"the designer's curve {table.source or table.name}",
        voltage_v=nominal,
        pinned_voltage=False,
        table=table.curve,
        user=True,
    )


def resolve(name: str | None, curves: tuple[CurveTable, ...] = ()) -> ThrusterModel | None:
    """Return the model a thruster names: the design's own curve of that name (``Design.thruster_curves``),
    else the catalog's entry; None for no model or a name neither knows."""
    if name is None:
        return None
    for table in curves:
        if table.name == name:
            return user_model(table)
    return CATALOG.get(name)


def model_voltage(model: ThrusterModel, supply_voltage_v: float | None) -> float | None:
    """Return the voltage model ``model`` runs at: its own if pinned, else the supply's, else its nominal."""
    if model.table is None:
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
    table = _curve_file(stem)
    c = table.at_voltage(voltage)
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
        table=table,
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
