"""Errors raised at the boundary of the design core, the one safe way to show a user's value in them, and
the one way every message says a number: in words at a stated precision with its unit, never a raw float
and never "-0.0" (``number_text``, ``quantity_text``, ``position_text``)."""

from __future__ import annotations

import reprlib

__all__ = ["DesignError", "number_text", "position_text", "quantity_text", "shown", "vector_text"]

#: An error message shows at most this many characters of a value the user gave.
SHOWN_CHARS = 80

_REPR = reprlib.Repr()
_REPR.maxstring = SHOWN_CHARS
_REPR.maxother = SHOWN_CHARS
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxlevel = 3


class DesignError(ValueError):
    """A design that cannot be used, with the field path and the problem in the message.

    The message always starts with the dotted field path (``thrusters[2].max_forward_n``) so a
    designer can find the offending line; ``field`` carries the same path for programs.
    """

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}" if field else problem)


def shown(value: object) -> str:
    """Return a short repr of ``value`` for an error message: never more than ~80 characters.

    A user's value can be enormous (a 10⁹-element list from a YAML alias bomb, a 10,000-character
    name); formatting it whole stalled the studio for 35 s. Containers show their first items and their
    length, long text is cut with "...".
    """
    text = _REPR.repr(value)
    if isinstance(value, (list, tuple, dict, set)) and len(value) > 6:
        text += f" ({len(value)} items)"
    return text if len(text) <= 2 * SHOWN_CHARS else text[: 2 * SHOWN_CHARS] + "..."


#: The typographic minus sign messages use (a box shows and takes the plain "-" too).
MINUS = "\u2212"


def number_text(value: float, decimals: int) -> str:
    """Return ``value`` rounded to ``decimals`` places with trailing zeros dropped, as a box shows it:
    ``0.12``, ``-0.5``, ``3`` — never ``-0`` (a value that rounds to zero is ``0``)."""
    text = f"{float(value):.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _fixed(value: float, decimals: int) -> str:
    text = f"{float(value):.{decimals}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")
    return text.replace("-", MINUS)


def quantity_text(value: float, unit: str, decimals: int = 1) -> str:
    """Return ``value`` (already in ``unit``) at ``decimals`` places with its unit: ``"−0.5 mm"``."""
    return f"{_fixed(value, decimals)} {unit}".rstrip()


def vector_text(values, unit: str, decimals: int = 1) -> str:
    """Return a vector (already in ``unit``) in words: ``"(1.20, 0.00, −0.50) m"``."""
    return "(" + ", ".join(_fixed(float(v), decimals) for v in values) + f") {unit}".rstrip()


def position_text(position_m, decimals: int = 1) -> str:
    """Return a body-frame point given in metres as millimetres in words: ``"(−0.5, 0.0, 10.0) mm"``."""
    return vector_text([float(v) * 1e3 for v in position_m], "mm", decimals)
