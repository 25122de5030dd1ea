"""The thrust limits an export writes: the analysis's (jets deducted, the default) or the catalog's bollard ones.

The analysis (``studio.vehicle.analysis.analyze``) cuts each thruster's forward and reverse limits by the
share of thrust its jet keeps where it meets the hull or another thruster (``studio.vehicle.jets``); its
envelope, N−1 check and simulator use those cut limits, so an export that a simulator or a controller
reads carries them too — ``Analysis.thrust_max_n`` and ``−Analysis.thrust_min_n``, read here and nowhere
recomputed. ``bollard=True`` gives the design's own limits before obstruction (``Analysis.bollard_*``,
the catalog's full-throttle thrust at the design's voltage), for a consumer that models the jets itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from studio.vehicle.analysis import Analysis

__all__ = ["ExportLimits", "LimitSource", "export_limits"]

FloatArray = NDArray[np.float64]
LimitSource = Literal["analysis", "bollard"]


def _frozen(values: object) -> FloatArray:
    a = np.array(values, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ExportLimits:
    """Per thruster, in the design's order: the forward and reverse (magnitude, ≥ 0) limits an export
    writes (N), and the share of its bollard thrust each keeps (1 where nothing obstructs the jet)."""

    source: LimitSource
    forward_n: FloatArray
    reverse_n: FloatArray
    forward_share: FloatArray
    """forward_n / the bollard forward limit (1 when that limit is 0 N)."""
    reverse_share: FloatArray

    def note(self) -> str:
        """Return one line for a file's comment saying which limits these are."""
        if self.source == "bollard":
            return (
                "thrust limits: the catalog's bollard limits, no jet obstruction deducted "
                "(the export's bollard-limits option)"
            )
        cut = [
            i for i in range(len(self.forward_n)) if min(self.forward_share[i], self.reverse_share[i]) < 1.0
        ]
        if not cut:
            return "thrust limits: the analysis's (no jet is obstructed, so they are the bollard limits)"
        return (
            "thrust limits: the analysis's, each bollard limit times the share of thrust its jet keeps "
            f"(cut on thruster{'s' if len(cut) > 1 else ''} {', '.join(str(i) for i in cut)})"
        )


def _share(limit: np.ndarray, bollard: np.ndarray) -> np.ndarray:
    return np.divide(limit, bollard, out=np.ones_like(limit), where=bollard > 0.0)


def export_limits(analysis: Analysis, *, bollard: bool = False) -> ExportLimits:
    """Return the limits every export of ``analysis`` writes: the analysis's own (jet shares included),
    or with ``bollard`` the design's limits before obstruction."""
    bollard_fwd = np.asarray(analysis.bollard_thrust_max_n, dtype=float)
    bollard_rev = -np.asarray(analysis.bollard_thrust_min_n, dtype=float)
    if bollard:
        forward, reverse = bollard_fwd, bollard_rev
    else:
        forward = np.asarray(analysis.thrust_max_n, dtype=float)
        reverse = -np.asarray(analysis.thrust_min_n, dtype=float)
    return ExportLimits(
        source="bollard" if bollard else "analysis",
        forward_n=_frozen(forward + 0.0),
        reverse_n=_frozen(reverse + 0.0),
        forward_share=_frozen(_share(forward, bollard_fwd)),
        reverse_share=_frozen(_share(reverse, bollard_rev)),
    )
