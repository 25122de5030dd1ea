"""What a tab's status line says when one of its drags is let go: where the drag landed, from the design.

A thruster's, a component's and a hull handle's release are each answered in the dragging tab's status
line with one text (:func:`landed_text`): what moved and where it now is on the committed design —
``dragged h-aft-starboard to x 0.215, y 0.120, z −0.030 m`` — or, when the release changed nothing, that
it did not. Before, every release of a thruster said ``dragged NAME``: two releases of the same thruster
in a row said the same text, viser sends no text a GUI element already has, and the gizmo already stood
where the pointer let it go, so neither the designer nor the soak's tab could tell that the second one
had landed (benchmarks/stress.py counted it a 2 s stall; the studio had answered in 107 ms).

The place makes most answers differ from the one before; one that would not (the same thruster let go
twice on the same spot, a refusal repeated) is numbered by :func:`fresh_answer` — ``… (×2)`` — so every
answer reaches the page as a new text.
"""

from __future__ import annotations

import re

from studio.errors import quantity_text
from studio.ui.text import md_text

__all__ = ["fresh_answer", "landed_text", "place_text"]


def place_text(position_m) -> str:
    """A body-frame point (m) in words, to the millimetre: ``"x 0.215, y 0.120, z −0.030 m"``."""
    x, y, z = (quantity_text(float(v), "", 3) for v in position_m)
    return f"x {x}, y {y}, z {z} m"


def landed_text(what: str, where: str, *, changed: bool = True, note: str = "") -> str:
    """The status line's answer to a drag of ``what`` let go, as Markdown (``what`` and ``note`` are
    escaped here): ``dragged WHAT to WHERE (NOTE)``, where ``where`` is the committed design's place or
    size of what was dragged (:func:`place_text`, a quantity); a release that changed nothing says
    ``dragged WHAT: nothing changed, it stays at WHERE``."""
    said = (
        f"dragged {what} to {where}" if changed else f"dragged {what}: nothing changed, it stays at {where}"
    )
    return md_text(said + (f" ({note})" if note else ""))


def fresh_answer(text: str, showing: str) -> str:
    """``text``, numbered when the status line already shows it (``showing``: the same answer to the
    action before): ``TEXT (×2)``, then ``(×3)`` …, so the page sees this answer land (module doc)."""
    if showing == text:
        return f"{text} (×2)"
    repeated = re.fullmatch(re.escape(text) + r" \(×(\d+)\)", showing)
    if repeated is not None:
        return f"{text} (×{int(repeated.group(1)) + 1})"
    return text
