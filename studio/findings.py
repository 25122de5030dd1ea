"""Findings: what an analysis or a run found that a designer must know, as data rather than prose.

Every warning the studio gives (a lost DoF, a vehicle that sinks, a thruster that saturates, a run that
diverged) is a :class:`Finding` with a stable ``code``, a ``severity``, the sentence a designer reads and
the numbers behind it. Callers — the CLI, compare, the studio — filter and colour on ``code`` and
``severity``, never by matching words in ``text``, so a reworded sentence cannot silently change what
they show. ``str(finding)`` is its text.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

__all__ = ["CODES", "Finding", "FindingCode", "Severity", "codes_of", "of_code"]

Severity = Literal["error", "warning", "info"]
"""``error``: the layout or run is broken (a DoF lost, a run that diverged); ``warning``: it works but
costs the designer something (not neutral, thrust off the drag line, saturation); ``info``: worth
knowing, nothing wrong."""

FindingCode = Literal[
    # Analysis of a design.
    "dof-lost",
    "dofs-coupled",
    "not-neutral",
    "cg-not-below-cb",
    "ill-conditioned",
    "thrust-off-drag-line",
    "single-point-of-failure",
    "thruster-adds-nothing",
    "jet-hits-hull",
    "jet-hits-thruster",
    "thruster-off-its-voltage",
    "added-mass-estimate",
    "component-outside-hull",
    "components-overlap",
    # Power and endurance (studio.vehicle.performance).
    "cannot-hold-station",
    "cannot-stay-level",
    # A simulated run.
    "run-diverged",
    "allocation-failed",
    "stall",
    "saturated",
    "wrench-short",
    "target-not-settled",
    "departure-hydrodynamic",
    "departure-static",
    "departure-authority",
    "open-loop-unstable",
    "plane-not-held",
    "plane-mode-unreached",
    "power-beyond-full-throttle",
]
CODES: tuple[str, ...] = get_args(FindingCode)
_SEVERITIES: tuple[str, ...] = get_args(Severity)
# Looked up on every finding made (a drag's analysis makes a dozen): a set, not a scan of the tuple.
_CODE_SET = frozenset(CODES)
_SEVERITY_SET = frozenset(_SEVERITIES)


@dataclass(frozen=True)
class Finding:
    """One thing found, in words and numbers.

    Attributes
    ----------
    code : FindingCode
        What kind of finding it is; stable across wording changes.
    severity : Severity
        How much it matters (see :data:`Severity`).
    text : str
        The sentence shown to the designer, with its numbers and units.
    numbers : mapping of str to float
        The figures in ``text`` by name, unit in the name (``net_buoyancy_n``), for programs.
    subject : str or None
        The DoF or thruster it is about (``pitch``, ``h-front-starboard``), when there is one.
    """

    code: FindingCode
    severity: Severity
    text: str
    numbers: Mapping[str, float] = field(default_factory=dict)
    subject: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.code, str) or self.code not in _CODE_SET:
            raise ValueError(f"finding code must be one of {', '.join(CODES)}, got {self.code!r}")
        if not isinstance(self.severity, str) or self.severity not in _SEVERITY_SET:
            raise ValueError(
                f"finding severity must be one of {', '.join(_SEVERITIES)}, got {self.severity!r}"
            )
        if not isinstance(self.text, str) or not self.text:
            raise ValueError("finding text must be a non-empty sentence")
        # A read-only copy of plain floats: the numbers cannot be changed through the caller's dict.
        object.__setattr__(
            self, "numbers", _FrozenNumbers({k: float(v) for k, v in dict(self.numbers).items()})
        )

    def __str__(self) -> str:
        return self.text

    def to_dict(self) -> dict[str, Any]:
        """Return the finding as JSON-ready data (non-finite numbers as None)."""
        return {
            "code": self.code,
            "severity": self.severity,
            "text": self.text,
            "subject": self.subject,
            "numbers": {k: (v if math.isfinite(v) else None) for k, v in self.numbers.items()},
        }


class _FrozenNumbers(dict):
    """A dict that refuses changes after it is built (hashable findings stay equal to themselves)."""

    def _refuse(self, *_args: object, **_kwargs: object) -> None:
        raise TypeError("a finding's numbers are read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _refuse  # type: ignore[assignment]

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted(self.items())))


def of_code(findings: Iterable[Finding], *codes: str) -> tuple[Finding, ...]:
    """Return the findings whose code is one of ``codes``, in order."""
    unknown = set(codes) - set(CODES)
    if unknown:
        raise ValueError(f"unknown finding codes {sorted(unknown)}; known: {', '.join(CODES)}")
    return tuple(f for f in findings if f.code in codes)


def codes_of(findings: Iterable[Finding]) -> set[str]:
    """Return the set of codes among ``findings``."""
    return {f.code for f in findings}
