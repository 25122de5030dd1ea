"""Errors raised at the boundary of the design core."""

from __future__ import annotations


class DesignError(ValueError):
    """A design that cannot be used, with the field path and the problem in the message.

    The message always starts with the dotted field path (``thrusters[2].max_forward_n``) so a
    designer can find the offending line; ``field`` carries the same path for programs.
    """

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}" if field else problem)
