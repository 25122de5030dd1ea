"""One reader for the mappings of every file the studio reads: designs, sweep specs, optimisation problems.

A :class:`MappingReader` wraps one parsed YAML mapping and the dotted path that leads to it
(``thrusters[2]``). Its getters check the value's type, unit and range and raise ``DesignError`` naming
the full field path (``thrusters[2].position_m: must be a list of 3 numbers in m, got 'abc'``); values a
user gave are shown through :func:`studio.errors.shown`, so a huge one never floods the message.
:meth:`MappingReader.finish` refuses the keys nobody read (typos, fields of another schema).

Conventions shared by all three file kinds:

- an optional key that is absent or ``null`` takes its default; a required one is "missing (required)";
- numbers are ints or floats, finite; text that starts with a number ("15 kg") is refused with a hint to
  drop the unit, because YAML reads it as text;
- whole numbers are ints (``4.0`` is not a count); true/false are YAML booleans only.

The module-level converters (:func:`as_number`, :func:`as_whole`, :func:`as_vector`, :func:`as_flag`)
do the same checks for a value that is not in a mapping (a list item, a dataclass field).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Sequence
from enum import Enum
from typing import Any, Final, Literal, TypeVar, overload

import numpy as np

from studio.errors import DesignError, shown

__all__ = [
    "MISSING",
    "MappingReader",
    "as_flag",
    "as_number",
    "as_vector",
    "as_whole",
    "described",
    "is_number",
    "join_path",
    "kind",
]


class _Missing(Enum):
    """The marker of a required key (no default): a one-member enum, so type checkers can narrow on it."""

    MISSING = "MISSING"


MISSING: Final = _Missing.MISSING

D = TypeVar("D")
S = TypeVar("S", bound=str)

_KINDS: dict[type, str] = {
    dict: "a mapping",
    list: "a list",
    tuple: "a list",
    str: "text",
    bool: "true/false",
    type(None): "nothing",
}


def kind(value: object) -> str:
    """Return what ``value`` is in a user's words: "a mapping", "a list", "text", "true/false", "nothing"."""
    return _KINDS.get(type(value), type(value).__name__)


def described(value: object) -> str:
    """Return ``value`` as an error message shows it: what it is and a bounded repr ("text 'abc'").

    true/false and nothing are written as YAML spells them; numbers need no kind before them.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "nothing"
    if is_number(value):
        return shown(value)
    return f"{kind(value)} {shown(value)}"


def is_number(value: object) -> bool:
    """Return True for an int or float (numpy's too), never for a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def join_path(path: str, key: str | int) -> str:
    """Return the field path of ``key`` under ``path``: ``a.b``, ``a[2]``, or ``key`` at the top."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _bound_words(
    low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str | None
) -> str:
    after = f" {unit}" if unit else ""
    if low is not None and high is not None and not low_open and not high_open:
        return f"within {low:g} … {high:g}{after}"
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '≥'} {low:g}{after}")
    if high is not None:
        parts.append(f"{'<' if high_open else '≤'} {high:g}{after}")
    return " and ".join(parts)


def _check_range(
    value: float,
    path: str,
    unit: str | None,
    low: float | None,
    high: float | None,
    low_open: bool,
    high_open: bool,
    prefix: str = "",
    given: object = None,
) -> None:
    too_low = low is not None and (value <= low if low_open else value < low)
    too_high = high is not None and (value >= high if high_open else value > high)
    if too_low or too_high:
        words = _bound_words(low, high, low_open, high_open, unit)
        raise DesignError(path, f"must be {prefix}{words}, got {shown(value if given is None else given)}")


def as_number(
    value: object,
    path: str,
    unit: str | None = None,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a finite float in ``unit``, within the given bounds; DesignError naming ``path``.

    ``unit`` appears in the message ("must be a number in kg"); without one the message asks for "a
    finite number". ``low``/``high`` are inclusive unless ``low_open``/``high_open``.
    """
    wanted = f"number in {unit}" if unit else "finite number"
    if isinstance(value, str):
        head = value.strip().split()[0] if value.strip() else ""
        try:
            float(head)
        except ValueError:
            raise DesignError(path, f"must be a {wanted}, got text {shown(value)}") from None
        raise DesignError(
            path,
            f"must be a plain {wanted}, got {shown(value)}: write the value{f' in {unit}' if unit else ''} "
            "without a unit (YAML reads it as text)",
        )
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise DesignError(path, f"must be a {wanted}, got {described(value)}")
    try:
        number = float(value)
    except OverflowError:
        raise DesignError(
            path, f"is too large a number{f' for {unit}' if unit else ''} (beyond 1.8e308)"
        ) from None
    if not math.isfinite(number):
        raise DesignError(path, f"must be a finite number{f' in {unit}' if unit else ''}, got {shown(value)}")
    _check_range(number, path, unit, low, high, low_open, high_open, given=value)
    return number


def as_whole(value: object, path: str, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int within [low, high]; a float (even 4.0) or a bool is refused."""
    bounds = _bound_words(low, high, False, False, None)
    wanted = f"a whole number {bounds}" if bounds else "a whole number"
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        raise DesignError(path, f"must be {wanted}, got {described(value)}")
    number = int(value)
    _check_range(number, path, None, low, high, False, False, prefix="a whole number ")
    return number


def as_flag(value: object, path: str) -> bool:
    """Return ``value`` if it is true or false; "yes", 1 and the like are refused."""
    if not isinstance(value, bool):
        raise DesignError(path, f"must be true or false, got {described(value)}")
    return value


def as_vector(value: object, path: str, n: int, unit: str | None = None) -> tuple[float, ...]:
    """Return ``value`` as ``n`` finite floats; each bad item is named by its index (``position_m[1]``)."""
    # A numpy array is no Sequence, yet a caller building a dataclass may pass a 1-D one.
    items = value.tolist() if isinstance(value, np.ndarray) and value.ndim == 1 else value
    if not isinstance(items, Sequence) or isinstance(items, (str, bytes)) or len(items) != n:
        in_unit = f" in {unit}" if unit else ""
        raise DesignError(path, f"must be a list of {n} numbers{in_unit}, got {shown(value)}")
    return tuple(as_number(v, f"{path}[{i}]", unit) for i, v in enumerate(items))


class MappingReader:
    """A mapping being read: typed getters that name the field, and an unknown-key check.

    ``path`` is the field path of the mapping itself ("" at the top of a file). Every getter marks its
    key as read; :meth:`finish` then refuses what was not read.
    """

    def __init__(self, data: object, path: str = "") -> None:
        if not isinstance(data, dict):
            raise DesignError(path, f"must be a mapping of keys to values, got {kind(data)}")
        self.data: dict[Any, Any] = data
        self.path = path
        self.used: set[str] = set()

    def field(self, key: str | int) -> str:
        """Return the field path of ``key`` in this mapping."""
        return join_path(self.path, key)

    def has(self, key: str) -> bool:
        """Return True if ``key`` is given (``null`` counts as not given)."""
        return self.data.get(key) is not None

    @overload
    def raw(self, key: str) -> Any: ...
    @overload
    def raw(self, key: str, default: D) -> Any | D: ...
    def raw(self, key: str, default: object = MISSING) -> Any:
        """Return the value of ``key`` as parsed; ``default`` when it is absent or null."""
        self.used.add(key)
        value = self.data.get(key)
        if value is not None:
            return value
        if default is MISSING:
            if key in self.data:
                raise DesignError(self.field(key), "is missing (required; null was given)")
            raise DesignError(self.field(key), "is missing (required)")
        return default

    @overload
    def number(
        self,
        key: str,
        unit: str | None = None,
        *,
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        high_open: bool = False,
    ) -> float: ...
    @overload
    def number(
        self,
        key: str,
        unit: str | None,
        default: D,
        *,
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        high_open: bool = False,
    ) -> float | D: ...
    def number(
        self,
        key: str,
        unit: str | None = None,
        default: object = MISSING,
        *,
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        high_open: bool = False,
    ) -> object:
        """Return the finite number at ``key`` (see :func:`as_number`), or ``default`` when not given."""
        value = self.raw(key, default)
        if not self.has(key):
            return value
        return as_number(
            value, self.field(key), unit, low=low, high=high, low_open=low_open, high_open=high_open
        )

    @overload
    def whole(self, key: str, *, low: int | None = None, high: int | None = None) -> int: ...
    @overload
    def whole(self, key: str, default: D, *, low: int | None = None, high: int | None = None) -> int | D: ...
    def whole(
        self, key: str, default: object = MISSING, *, low: int | None = None, high: int | None = None
    ) -> object:
        """Return the whole number at ``key`` within [low, high], or ``default`` when not given."""
        value = self.raw(key, default)
        if not self.has(key):
            return value
        return as_whole(value, self.field(key), low=low, high=high)

    def flag(self, key: str, default: bool) -> bool:
        """Return the true/false at ``key``, or ``default`` when not given."""
        value = self.raw(key, default)
        return as_flag(value, self.field(key))

    @overload
    def text(self, key: str, *, nonempty: bool = False) -> str: ...
    @overload
    def text(self, key: str, default: D, *, nonempty: bool = False) -> str | D: ...
    def text(self, key: str, default: object = MISSING, *, nonempty: bool = False) -> object:
        """Return the text at ``key`` (``nonempty``: not blank), or ``default`` when not given."""
        value = self.raw(key, default)
        if not self.has(key):
            return value
        if not isinstance(value, str) or (nonempty and not value.strip()):
            wanted = "non-empty text" if nonempty else "text"
            raise DesignError(self.field(key), f"must be {wanted}, got {described(value)}")
        return value

    @overload
    def choice(self, key: str, options: Sequence[S]) -> S: ...
    @overload
    def choice(self, key: str, options: Sequence[S], default: str) -> S: ...
    @overload
    def choice(self, key: str, options: Sequence[S], default: None) -> S | None: ...
    def choice(self, key: str, options: Sequence[S], default: object = MISSING) -> object:
        """Return the text at ``key``, one of ``options`` (a closed set); ``default`` (one of them, or None)
        when not given."""
        value = self.text(key, default)
        if value is None:
            return None
        for option in options:
            if value == option:
                return option
        if not self.has(key):
            raise ValueError(f"default {shown(default)} of {self.field(key)} is none of {', '.join(options)}")
        raise DesignError(self.field(key), f"must be one of {', '.join(options)}, got {shown(value)}")

    @overload
    def vector(self, key: str, n: int, unit: str | None = None) -> tuple[float, ...]: ...
    @overload
    def vector(self, key: str, n: int, unit: str | None, default: D) -> tuple[float, ...] | D: ...
    def vector(self, key: str, n: int, unit: str | None = None, default: object = MISSING) -> object:
        """Return the ``n`` numbers at ``key`` (a position, a direction), or ``default`` when not given."""
        value = self.raw(key, default)
        if not self.has(key):
            return value
        return as_vector(value, self.field(key), n, unit)

    @overload
    def numbers(
        self, key: str, unit: str | None = None, *, what: str = "numbers", nonempty: bool = False
    ) -> tuple[float, ...]: ...
    @overload
    def numbers(
        self, key: str, unit: str | None, default: D, *, what: str = "numbers", nonempty: bool = False
    ) -> tuple[float, ...] | D: ...
    def numbers(
        self,
        key: str,
        unit: str | None = None,
        default: object = MISSING,
        *,
        what: str = "numbers",
        nonempty: bool = False,
    ) -> object:
        """Return the list of numbers at ``key`` (any length; ``what`` names them in an error)."""
        if not self.has(key):
            return self.raw(key, default)
        items = self.items(key, what=f"list of {what}{f' in {unit}' if unit else ''}")
        if nonempty and not items:
            raise DesignError(self.field(key), "needs at least one value")
        return tuple(as_number(v, f"{self.field(key)}[{i}]", unit) for i, v in enumerate(items))

    @overload
    def items(self, key: str, *, what: str = "list") -> list[Any]: ...
    @overload
    def items(self, key: str, default: D, *, what: str = "list") -> list[Any] | D: ...
    def items(self, key: str, default: object = MISSING, *, what: str = "list") -> object:
        """Return the list at ``key`` as parsed, or ``default`` when not given."""
        value = self.raw(key, default)
        if not self.has(key):
            return value
        if not isinstance(value, list):
            raise DesignError(self.field(key), f"must be a {what}, got {described(value)}")
        return value

    @overload
    def section(self, key: str) -> MappingReader: ...
    @overload
    def section(self, key: str, default: None) -> MappingReader | None: ...
    def section(self, key: str, default: Literal[_Missing.MISSING] | None = MISSING) -> MappingReader | None:
        """Return a reader of the mapping at ``key``; None when an optional one is not given."""
        value = self.raw(key, default)
        if not self.has(key):
            return None
        return MappingReader(value, self.field(key))

    def sections(self, key: str, *, required: bool = False) -> list[MappingReader]:
        """Return a reader for each mapping of the list at ``key`` (``key[0]``, ``key[1]`` …)."""
        listed = self.items(key) if required else self.items(key, [])
        return [MappingReader(item, f"{self.field(key)}[{i}]") for i, item in enumerate(listed)]

    def finish(self, allowed: Iterable[str] | None = None, *, owner: str | None = None) -> None:
        """Refuse keys that were not read and are not in ``allowed`` (typos, fields of another schema).

        The message lists what is allowed here (``allowed``, else the keys read); ``owner`` names the
        thing the mapping describes ("not a field of ThrusterGroup").
        """
        known = tuple(allowed) if allowed is not None else tuple(sorted(self.used))
        unknown = [k for k in self.data if k not in self.used and k not in known]
        if not unknown:
            return
        what = f"unknown key (not a field of {owner})" if owner else "unknown key"
        more = f" ({len(unknown) - 1} more unknown: {shown([str(k) for k in unknown[1:]])})"
        raise DesignError(
            self.field(str(unknown[0])),
            f"{what}{more if len(unknown) > 1 else ''}; allowed here: {', '.join(known)}",
        )
