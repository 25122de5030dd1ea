"""Small helpers for viser GUI handles shared by the panels."""

from __future__ import annotations

import numpy as np

__all__ = ["set_if_changed"]


def set_if_changed(handle, attribute: str, value) -> None:
    """Set ``handle.attribute = value`` only when it differs: every GUI message re-renders the panel in
    the browser, and an unchanged value would also fire the handle's own update callbacks."""
    current = getattr(handle, attribute)
    same = current == value
    if isinstance(same, np.ndarray):
        same = bool(same.all())
    if not same:
        setattr(handle, attribute, value)
