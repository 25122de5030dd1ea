"""The figures of one analysed design variant, in CSV order, and the ones a sweep ranks its variants by."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from studio.physics.allocation import DOF_NAMES
from studio.vehicle.analysis import NEUTRAL_TOLERANCE, Analysis

__all__ = ["KEY_METRICS", "METRIC_COLUMNS", "KeyMetric", "variant_metrics"]

_FORCE_UNIT = ("n", "n", "n", "nm", "nm", "nm")
#: The figures of one variant, in CSV order (units in the names: n = N, nm = N·m, m, kg, m3 = m³).
METRIC_COLUMNS: tuple[str, ...] = (
    "thrusters",
    "rank",
    "lost_dofs",
    "condition_number",
    "sigma_min",
    *(
        f"capacity_{dof}_{sign}_{_FORCE_UNIT[k]}"
        for k, dof in enumerate(DOF_NAMES)
        for sign in ("pos", "neg")
    ),
    "worst_force_capacity_n",
    "worst_moment_capacity_nm",
    "net_buoyancy_n",
    "neutral",
    "bg_m",
    *(f"thrust_drag_offset_{dof}_m" for dof in DOF_NAMES[:3]),
    "worst_n_minus_one_ratio",
    "mass_kg",
    "displaced_volume_m3",
    "jet_hits",
    "jet_thrust_lost_n",
    "hover_power_w",
    "station_keeping_power_w",
)


@dataclass(frozen=True)
class KeyMetric:
    """A figure the summary and the report rank variants by: higher or lower is better (of |value| if
    ``absolute``)."""

    column: str
    label: str
    unit: str
    better: Literal["higher", "lower"]
    absolute: bool = False

    @property
    def criterion(self) -> str:
        """Return which value is best, in words."""
        if self.absolute:
            return "nearest 0"
        return "highest" if self.better == "higher" else "lowest"

    def key(self, value: Any) -> float | None:
        """Return the number to rank ``value`` by (larger is better), or None if it cannot be ranked."""
        if value is None or isinstance(value, (bool, str)) or not math.isfinite(value):
            return None
        v = abs(value) if self.absolute else float(value)
        # Figures equal to round-off (a capacity the swept field does not touch) tie, and the earlier
        # variant wins, rather than whichever the last bit favours.
        v = float(f"{v:.10g}")
        return v if self.better == "higher" else -v


KEY_METRICS: tuple[KeyMetric, ...] = (
    KeyMetric("worst_force_capacity_n", "worst force capacity", "N", "higher"),
    KeyMetric("worst_moment_capacity_nm", "worst moment capacity", "N·m", "higher"),
    KeyMetric("sigma_min", "σ_min (scaled)", "", "higher"),
    KeyMetric("condition_number", "condition number", "", "lower"),
    KeyMetric("worst_n_minus_one_ratio", "worst N−1 capacity ratio", "", "higher"),
    KeyMetric("net_buoyancy_n", "net buoyancy B − W", "N", "lower", absolute=True),
    KeyMetric("bg_m", "BG (CG below CB)", "m", "higher"),
    KeyMetric("jet_thrust_lost_n", "thrust lost to jets", "N", "lower"),
)


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def variant_metrics(a: Analysis) -> dict[str, Any]:
    """Return the figures of one analysed design, keyed by METRIC_COLUMNS (plain Python values).

    ``sigma_min`` is the smallest of the six singular values of the moment-scaled B (0 with fewer than six
    thrusters); capacities are the envelope's signed extremes (``*_neg_*`` ≤ 0); the worst capacities are
    the smallest magnitude over both signs of the three forces and the three moments;
    ``worst_n_minus_one_ratio`` is the smallest remaining-capacity fraction over single thruster failures
    (None when it is undefined); a thrust–drag offset is None when that force cannot be made.
    """
    alloc = a.allocation
    sv = alloc.singular_values
    w = a.max_wrench
    hs = a.hydrostatics
    row: dict[str, Any] = {
        "thrusters": len(a.design.thrusters),
        "rank": int(alloc.rank),
        "lost_dofs": " ".join(alloc.uncontrollable_dofs),
        "condition_number": float(alloc.condition_number),
        "sigma_min": float(sv[-1]) if sv.size == 6 else 0.0,
    }
    for k, dof in enumerate(DOF_NAMES):
        row[f"capacity_{dof}_pos_{_FORCE_UNIT[k]}"] = float(w[k, 1])
        row[f"capacity_{dof}_neg_{_FORCE_UNIT[k]}"] = float(w[k, 0])
    row["worst_force_capacity_n"] = float(min(min(w[k, 1], -w[k, 0]) for k in range(3)))
    row["worst_moment_capacity_nm"] = float(min(min(w[k, 1], -w[k, 0]) for k in range(3, 6)))
    row["net_buoyancy_n"] = float(hs.net_buoyancy_n)
    row["neutral"] = bool(abs(hs.net_buoyancy_n) <= NEUTRAL_TOLERANCE * hs.weight_n)
    row["bg_m"] = float(hs.metacentric_height_m)
    for k, dof in enumerate(DOF_NAMES[:3]):
        row[f"thrust_drag_offset_{dof}_m"] = _finite_or_none(a.alignment[k].offset_distance_m)
    ratios = [loss.worst_capacity_ratio for loss in a.n_minus_one if math.isfinite(loss.worst_capacity_ratio)]
    row["worst_n_minus_one_ratio"] = float(min(ratios)) if ratios else None
    row["mass_kg"] = float(a.mass.mass_kg)
    row["displaced_volume_m3"] = float(a.displaced_volume_m3)
    row.update(_jet_and_power_metrics(a))
    return row


def _jet_and_power_metrics(a: Analysis) -> dict[str, Any]:
    """Jets that meet the hull or a thruster, the thrust they cost (forward and reverse limits summed, N),
    and the power (W) to hover and to hold station against the design's first analysis current (None
    without curves for every thruster, or when station cannot be held)."""
    from studio.vehicle.performance import power_case

    lost = float(
        (a.bollard_thrust_max_n - a.thrust_max_n).sum() + (a.thrust_min_n - a.bollard_thrust_min_n).sum()
    )
    hover = power_case(a, "hover", "hover", 0.0)
    currents = a.design.analysis.currents_m_s
    station = power_case(a, "station keeping", "station-keeping", currents[0]) if currents else None
    return {
        "jet_hits": len(a.jets.hits),
        "jet_thrust_lost_n": lost,
        "hover_power_w": hover.total_power_w if hover.held else None,
        "station_keeping_power_w": (station.total_power_w if station is not None and station.held else None),
    }
