"""Edits of the vehicle's power: a thruster's catalog model, the supply voltage, the battery, the hotel load.

Pure functions: each takes a design and returns a new one (``dataclasses.replace``), raising
``DesignError`` naming the field and changing nothing when the edit cannot be made. The total mass
``mass.mass_kg`` is kept: a thruster model's or a battery's mass is carried inside it (the hull's uniform
share gives up what they take, ``studio.vehicle.analysis``), as for every point mass.

A catalog model that follows the supply (``T200``, ``T100``; ``studio.vehicle.catalog``) takes its limits from
its curve at the design's voltage, as the design file's loader fills them (``studio.io.design_yaml``): so
every edit that changes the voltage re-fills those thrusters' limits too.
"""

from __future__ import annotations

import dataclasses

from studio.errors import DesignError, shown
from studio.vehicle import catalog
from studio.vehicle.curve_table import CurveTable
from studio.vehicle.design import Battery, Design, Electrical, Thruster

__all__ = [
    "NO_MODEL",
    "add_thruster_curve",
    "remove_battery",
    "set_battery",
    "set_supply",
    "set_thruster_model",
]

#: What a thruster without a catalog model is called in the studio (its limits are as typed in the file).
NO_MODEL = "(none: limits as given)"


def _model(design: Design, name: str, field: str) -> catalog.ThrusterModel:
    entry = catalog.resolve(name, design.thruster_curves)
    if entry is None:
        known = [
            *sorted(catalog.CATALOG),
            *(f"{c.name} (this design's curve)" for c in design.thruster_curves),
        ]
        raise DesignError(field, f"unknown thruster model {name!r}; known models: {', '.join(known)}")
    return entry


def _limits_at(entry: catalog.ThrusterModel, voltage_v: float | None, field: str) -> tuple[float, float]:
    """Model ``entry``'s full-throttle (forward, reverse) thrust (N) at supply ``voltage_v`` (None: nominal)."""
    volts = catalog.model_voltage(entry, voltage_v)
    if entry.table is None or volts is None or volts == entry.voltage_v:
        return entry.max_forward_n, entry.max_reverse_n
    try:
        at = catalog.curve_at(entry, volts)
    except DesignError as err:
        raise DesignError(field, f"{entry.name} at {volts:g} V: {err.problem}") from None
    return at.max_forward_n, at.max_reverse_n


def _refilled(design: Design, electrical: Electrical, field: str) -> Design:
    """``design`` with ``electrical``, every supply-following catalog thruster's limits at its voltage."""
    thrusters = []
    for t in design.thrusters:
        entry = catalog.resolve(t.model, design.thruster_curves)
        if entry is not None and not entry.pinned_voltage:
            forward, reverse = _limits_at(entry, electrical.voltage_v, field)
            t = dataclasses.replace(t, max_forward_n=forward, max_reverse_n=reverse)
        thrusters.append(t)
    return dataclasses.replace(design, electrical=electrical, thrusters=tuple(thrusters))


def set_thruster_model(design: Design, name: str, model: str | None) -> Design:
    """Give thruster ``name`` catalog model ``model``: its limits (at the design's voltage), time constant,
    mass and displaced volume come from the catalog; None keeps the figures and drops the model (its power
    and endurance then cannot be figured). ``model`` may name one of the design's own curves: it sets the
    limits only (the thruster keeps its mass, volume and spin-up). A designer's curve no thruster names any
    more leaves the design."""
    try:
        i = design.thruster_names.index(name)
    except ValueError:
        raise DesignError("thruster", f"no thruster named {shown(name)}; it may have been deleted") from None
    t = design.thrusters[i]
    field = f"thrusters[{i}].model"
    if model is None:
        new: Thruster = dataclasses.replace(t, model=None)
    else:
        entry = _model(design, model, field)
        forward, reverse = _limits_at(entry, design.electrical.voltage_v, field)
        # A designer's curve gives thrust and power only: the thruster keeps its mass, volume and spin-up.
        body = (
            {}
            if entry.user
            else {
                "time_constant_s": entry.time_constant_s,
                "mass_kg": entry.mass_kg,
                "volume_m3": entry.volume_m3,
            }
        )
        new = dataclasses.replace(t, model=entry.name, max_forward_n=forward, max_reverse_n=reverse, **body)
    thrusters = list(design.thrusters)
    thrusters[i] = new
    return _without_unused_curves(dataclasses.replace(design, thrusters=tuple(thrusters)))


def add_thruster_curve(design: Design, table: CurveTable, names: tuple[str, ...]) -> Design:
    """Keep the designer's curve ``table`` in the design (replacing a curve of the same name) and make it the
    model of thrusters ``names``, their limits from it at the design's voltage (``set_thruster_model``).
    A curve no thruster names any more is dropped, so the design carries only what it uses."""
    kept = tuple(c for c in design.thruster_curves if c.name != table.name)
    try:
        d = dataclasses.replace(design, thruster_curves=(*kept, table))
    except DesignError as err:
        raise DesignError(
            f"thruster_curves.{err.field}" if err.field else "thruster_curves", err.problem
        ) from None
    for name in names:
        d = set_thruster_model(d, name, table.name)
    return _without_unused_curves(d)


def _without_unused_curves(design: Design) -> Design:
    used = {t.model for t in design.thrusters}
    kept = tuple(c for c in design.thruster_curves if c.name in used)
    return design if kept == design.thruster_curves else dataclasses.replace(design, thruster_curves=kept)


def set_supply(design: Design, *, supply_voltage_v: float | None, hotel_load_w: float) -> Design:
    """Set the supply voltage (V; None: none named, the battery's when there is one) and the hotel load (W)."""
    e = design.electrical
    battery = e.battery
    if supply_voltage_v is not None and battery is not None and supply_voltage_v != battery.voltage_v:
        raise DesignError(
            "electrical.supply_voltage_v",
            f"{supply_voltage_v:g} V conflicts with the battery's {battery.voltage_v:g} V: the thrusters run "
            "at the battery's voltage (change the battery's, or remove the battery)",
        )
    try:
        electrical = Electrical(supply_voltage_v=supply_voltage_v, battery=battery, hotel_load_w=hotel_load_w)
    except DesignError as err:
        raise DesignError(f"electrical.{err.field}", err.problem) from None
    return _refilled(design, electrical, "electrical.supply_voltage_v")


def set_battery(design: Design, battery: Battery) -> Design:
    """Fit ``battery`` (replacing any battery before it). A mass component of the same name (the point mass
    a design without a battery lumps it as) is the battery from now on: it leaves the components, so its
    mass is counted once. A supply voltage that differs from the battery's is dropped (the thrusters run at
    the battery's)."""
    e = design.electrical
    supply = e.supply_voltage_v if e.supply_voltage_v == battery.voltage_v else None
    electrical = Electrical(supply_voltage_v=supply, battery=battery, hotel_load_w=e.hotel_load_w)
    components = tuple(c for c in design.mass.components if c.name != battery.name)
    mass = dataclasses.replace(design.mass, components=components)
    return _refilled(dataclasses.replace(design, mass=mass), electrical, "electrical.battery.voltage_v")


def remove_battery(design: Design) -> Design:
    """Remove the battery (its mass goes back into the hull's uniform share; no endurance is figured)."""
    e = design.electrical
    if e.battery is None:
        raise DesignError("electrical.battery", "there is no battery to remove")
    electrical = Electrical(supply_voltage_v=e.supply_voltage_v, hotel_load_w=e.hotel_load_w)
    return _refilled(design, electrical, "electrical.supply_voltage_v")
