"""Small helpers for viser GUI handles shared by the panels, and the studio's number boxes.

viser's own number and vector boxes re-parse their text on every keystroke and show the parsed number back
(a controlled React input): a typed ``-0`` collapses to ``0`` before the ``.12`` arrives, so ``-0.12``
became ``0.12``, and ``0`` (on the way to ``0.6``) tripped the range check mid-typing. The studio's boxes
are text boxes instead (:class:`NumberBox`, :class:`VectorBox`): the browser keeps exactly what is typed,
keystroke by keystroke; the studio reads the text only when the designer commits it (Apply, or Enter in
the box's form), checks it then, and says what is wrong in words under the box, changing nothing. When the
design changes the boxes show its numbers at a stated precision (:func:`studio.errors.number_text`), but a
box the designer is typing in is left alone until it is committed, or the selection changes.
"""

from __future__ import annotations

import logging
import math
import re
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import viser

from studio.errors import number_text, shown
from studio.ui.text import html_text

__all__ = [
    "NumberBox",
    "VectorBox",
    "parse_number",
    "read_boxes",
    "say_note",
    "set_if_changed",
    "when_ready",
]

log = logging.getLogger(__name__)


def set_if_changed(handle, attribute: str, value) -> None:
    """Set ``handle.attribute = value`` only when it differs: every GUI message re-renders the panel in
    the browser, and an unchanged value would also fire the handle's own update callbacks."""
    current = getattr(handle, attribute)
    same = current == value
    if isinstance(same, np.ndarray):
        same = bool(same.all())
    if not same:
        setattr(handle, attribute, value)


#: A complete decimal number as a designer types it: ``-0.12``, ``-.5``, ``0.``, ``1e-3``, ``+2``.
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def parse_number(text: str) -> float:
    """Return the number ``text`` spells, or raise ValueError saying in words why it is not one.

    Accepted: an optional sign (``-``, ``+`` or the typographic minus ``−``), digits with at most one
    decimal point (``.5``, ``0.``), an optional exponent (``1e-3``); a decimal comma (``,5``, ``0,25``) when
    the text has no point, as a German or French keyboard types it. ``-0`` is zero. Not accepted: an empty
    box, a lone sign or point, an unfinished exponent (``1e``), thousands separators, ``inf``, ``nan``.
    """
    s = text.strip().replace("\u2212", "-")
    if not s:
        raise ValueError("is empty: type a number")
    if "," in s and "." not in s and s.count(",") == 1:
        s = s.replace(",", ".")
    if not _NUMBER.fullmatch(s):
        raise ValueError(f"{shown(text.strip())} is not a complete number")
    value = float(s) + 0.0  # -0.0 + 0.0 is 0.0: a typed "-0" is plain zero
    if not math.isfinite(value):
        raise ValueError(f"{shown(text.strip())} is too large")
    return value


class NumberBox:
    """One number as a text box that keeps what is typed (see module doc), with a line for its error.

    ``unit`` is said in the label and in errors; ``decimals`` is the precision the box shows the design's
    number at (stated in the hint); ``minimum``/``maximum`` are checked when the box is read.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        label: str,
        value: float,
        *,
        unit: str,
        decimals: int,
        hint: str,
        minimum: float | None = None,
        maximum: float | None = None,
        on_typed: Callable[[], None] | None = None,
    ) -> None:
        self.label = label
        self.unit = unit
        self.decimals = decimals
        self.minimum = minimum
        self.maximum = maximum
        self._value = float(value)
        self._written = number_text(value, decimals)
        self._lock = threading.Lock()
        self.handle = gui.add_text(label, self._written, hint=f"{hint} (shown to {_step(decimals, unit)})")
        self.error = gui.add_html("", visible=False)
        self._on_typed = on_typed
        self.handle.on_update(self._typed)

    def _typed(self, event) -> None:
        if event.client is None:
            return
        # What was wrong is no longer what the box says: the error goes until the next commit.
        set_if_changed(self.error, "visible", False)
        if self._on_typed is not None:
            self._on_typed()

    @property
    def text(self) -> str:
        """What the box says now (as typed)."""
        return self.handle.value

    @property
    def value(self) -> float:
        """The number the studio last showed in the box (not what is typed since)."""
        return self._value

    @property
    def typing(self) -> bool:
        """Whether the designer has typed in the box since the studio last wrote it."""
        return self.handle.value != self._written

    @property
    def visible(self) -> bool:
        return self.handle.visible

    @visible.setter
    def visible(self, on: bool) -> None:
        set_if_changed(self.handle, "visible", on)
        if not on:
            set_if_changed(self.error, "visible", False)

    def show(self, value: float, *, force: bool = False) -> None:
        """Show ``value`` at the box's precision — unless the designer is typing in it (``force``: anyway)."""
        with self._lock:
            if self.typing and not force:
                return
            self._value = float(value)
            self._written = number_text(value, self.decimals)
            set_if_changed(self.handle, "value", self._written)
            set_if_changed(self.handle, "disabled", False)
        if force:
            set_if_changed(self.error, "visible", False)

    def blank(self) -> None:
        """Show nothing and take nothing (no thruster to show)."""
        with self._lock:
            self._written = ""
            set_if_changed(self.handle, "value", "")
            set_if_changed(self.handle, "disabled", True)
        set_if_changed(self.error, "visible", False)

    def read(self) -> float:
        """The box's number: what was shown, exactly, if untouched; else the typed text, checked.

        Raises ValueError naming the box and the problem (and shows that under the box)."""
        if not self.typing:
            return self._value
        try:
            value = parse_number(self.handle.value)
            self._check_range(value)
        except ValueError as err:
            problem = f"{self.label}: {err}"
            self.fail(problem)
            raise ValueError(problem) from None
        return value

    def _check_range(self, value: float) -> None:
        lo, hi = self.minimum, self.maximum
        low = lo is not None and value < lo
        high = hi is not None and value > hi
        if not (low or high):
            return
        unit = f" {self.unit}" if self.unit else ""
        if lo is not None and hi is not None:
            bounds = f"between {lo:g} and {hi:g}{unit}"
        elif lo is not None:
            bounds = f"at least {lo:g}{unit}"
        else:
            bounds = f"at most {hi or 0.0:g}{unit}"
        raise ValueError(f"{self.handle.value.strip()}{unit} is out of range: it must be {bounds}")

    def fail(self, problem: str) -> None:
        """Say under the box what is wrong with it."""
        set_if_changed(
            self.error,
            "content",
            f'<div class="auv-box-error" style="color:#c0141c;font-size:0.8em;white-space:normal;'
            f'overflow-wrap:anywhere;padding:0 0.5em 0.4em"><b>Not applied:</b> {html_text(problem)}</div>',
        )
        set_if_changed(self.error, "visible", True)


class VectorBox:
    """Three :class:`NumberBox` es for one vector, labelled ``"{name} {axis} ({unit})"``."""

    def __init__(
        self,
        gui: viser.GuiApi,
        name: str,
        value: Sequence[float],
        *,
        unit: str,
        decimals: int,
        hint: str,
        axes: tuple[str, str, str] = ("x", "y", "z"),
        on_typed: Callable[[], None] | None = None,
    ) -> None:
        suffix = f" ({unit})" if unit else ""
        self.boxes = tuple(
            NumberBox(
                gui,
                f"{name} {axis}{suffix}",
                float(v),
                unit=unit,
                decimals=decimals,
                hint=f"{hint}: {axis}",
                on_typed=on_typed,
            )
            for axis, v in zip(axes, value, strict=True)
        )

    @property
    def typing(self) -> bool:
        return any(b.typing for b in self.boxes)

    @property
    def value(self) -> tuple[float, float, float]:
        """The numbers the boxes were last set to by the studio (not what is typed)."""
        return tuple(b.value for b in self.boxes)  # type: ignore[return-value]

    def show(self, value: Sequence[float], *, force: bool = False) -> None:
        """Show ``value`` in the three boxes (each left alone while typed in, unless ``force``)."""
        for box, v in zip(self.boxes, value, strict=True):
            box.show(float(v), force=force)

    def read(self) -> tuple[float, float, float]:
        """The three numbers (see :meth:`NumberBox.read`); raises ValueError naming every bad box."""
        values, problems = read_boxes(self.boxes)
        if problems:
            raise ValueError("; ".join(problems))
        return values  # type: ignore[return-value]


def read_boxes(boxes: Sequence[NumberBox]) -> tuple[tuple[float, ...], list[str]]:
    """Read every box; return the numbers and the problems (each already shown under its box)."""
    values, problems = [], []
    for box in boxes:
        try:
            values.append(box.read())
        except ValueError as err:
            problems.append(str(err))
    return tuple(values), problems


def say_note(note: viser.GuiHtmlHandle, text: str, *, refusal: bool = True) -> None:
    """Show ``text`` (plain words) in full in the HTML element ``note``: wrapped, red for a refusal — a long
    message is never cut off the way the status line under the verdict cuts it."""
    colour = "#c0141c" if refusal else "inherit"
    lead = "<b>Not applied:</b> " if refusal else ""
    set_if_changed(
        note,
        "content",
        f'<div class="auv-note" style="color:{colour};font-size:0.85em;white-space:normal;'
        f'overflow-wrap:anywhere;padding:0 0.5em 0.4em">{lead}{html_text(text)}</div>',
    )
    set_if_changed(note, "visible", True)


def _step(decimals: int, unit: str) -> str:
    """The precision of ``decimals`` decimals in words: "0.1 mm" for metres at 4, "0.01 °" …"""
    if unit == "m" and decimals >= 3:
        return f"{number_text(10.0 ** (3 - decimals), max(decimals - 3, 0))} mm"
    step = number_text(10.0**-decimals, decimals)
    return f"{step} {unit}".strip()


def when_ready(ready: threading.Event, callback: Callable[[Any], None], *, wait_s: float):
    """A click handler for a button the page shows before its view is built: ``callback(the value clicked)``
    once ``ready`` is set (the value read at the click: a later click may change the button's); a click
    that waits ``wait_s`` in vain (the build failed, and says so) is logged and dropped."""

    def run(event) -> None:
        which = event.target.value
        if ready.wait(wait_s):
            callback(which)
        else:
            log.warning("a click on %r waited %.0f s for its view to be built; dropped", which, wait_s)

    return run
