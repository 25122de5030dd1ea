"""The endurance figure the verdict and the Analysis report both show (one truth), or the field it needs.

Endurance is the battery's usable energy over the hovering thrusters' electrical power plus the hotel load,
t = E / (P_thrusters + P_hotel), from ``studio.vehicle.performance.power_case`` — the hover case of the
power report, the same function and inputs (``Analysis.performance.hover`` when that report is already
computed). Without a battery, or with a thruster that has no power curve, there is no figure and the
result names the missing field instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from studio.vehicle.analysis import Analysis
from studio.vehicle.performance import PowerCase, power_case, thruster_curves

__all__ = ["EnduranceFigure", "endurance_figure"]


@dataclass(frozen=True)
class EnduranceFigure:
    """Hover endurance (h) with its inputs, or ``missing``: the design fields the figure needs."""

    hours: float | None
    """None when a field is missing; inf when nothing draws power."""
    thruster_power_w: float | None
    hotel_load_w: float
    energy_wh: float | None
    held: bool
    """Whether the thrusters hold hover (neutral trim); when not, the figure is for the closest wrench."""
    missing: str | None

    def text(self) -> str:
        """Say the figure in words: "3.2 h hovering (95 Wh over 24.1 W of thrusters + 5 W hotel)"."""
        if self.missing is not None or self.hours is None:
            return f"no figure: needs {self.missing}"
        if math.isinf(self.hours):
            return f"unbounded: nothing draws power ({self.energy_wh:g} Wh battery)"
        held = "" if self.held else " (the thrusters cannot hold hover: figure for the closest wrench)"
        return (
            f"{self.hours:.2f} h hovering ({self.energy_wh:g} Wh over {self.thruster_power_w:.3g} W of "
            f"thrusters + {self.hotel_load_w:g} W hotel){held}"
        )


def _hover(a: Analysis) -> PowerCase:
    if "performance" in a.__dict__:  # the power report is computed: take its hover case, the same figure
        return a.performance.hover
    return power_case(a, "hover", "hover", 0.0)


def endurance_figure(a: Analysis) -> EnduranceFigure:
    """Return the hover endurance of ``a`` or the field it needs (module docstring)."""
    e = a.design.electrical
    if e.battery is None:
        return EnduranceFigure(
            None,
            None,
            e.hotel_load_w,
            None,
            True,
            "a battery (electrical.battery: energy_wh, voltage_v, mass_kg, volume_m3)",
        )
    curves, _ = thruster_curves(a)
    lacking = [t.name for t, c in zip(a.design.thrusters, curves) if c is None]
    if lacking:
        return EnduranceFigure(
            None,
            None,
            e.hotel_load_w,
            e.battery.energy_wh,
            True,
            "a catalog model with a power curve (thrusters[].model) for " + ", ".join(lacking),
        )
    case = _hover(a)
    return EnduranceFigure(
        case.endurance_h,
        case.total_power_w,
        e.hotel_load_w,
        e.battery.energy_wh,
        case.held,
        None if case.endurance_h is not None else "a power figure for every thruster",
    )
