"""Thruster layout optimisation: place N thrusters on the hull for the objective a designer states."""

from studio.optimize.problem import (
    DirectionSet,
    KeepOut,
    LayoutProblem,
    Objective,
    SearchSettings,
    ThrusterGroup,
    problem_from_dict,
)
from studio.optimize.search import LayoutCandidate, OptimizationResult, optimize_layout, prepare

__all__ = [
    "DirectionSet",
    "KeepOut",
    "LayoutCandidate",
    "LayoutProblem",
    "Objective",
    "OptimizationResult",
    "SearchSettings",
    "ThrusterGroup",
    "optimize_layout",
    "prepare",
    "problem_from_dict",
]
