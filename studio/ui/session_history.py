"""The open design's undo/redo history: what can be undone or redone, and going back or forward a step.

``SessionHistory`` is a part of ``studio.ui.session.DesignSession`` (a mixin: its methods are the
session's, under the session's lock); it names below what it uses of the rest of the session.
"""

from __future__ import annotations

import threading
from collections import deque
from typing import TYPE_CHECKING

from studio.vehicle.analysis import Analysis
from studio.vehicle.design import Design

__all__ = ["SessionHistory"]


class SessionHistory:
    """Undo and Redo over the session's changes, each entry (design, label of the change)."""

    _lock: threading.RLock
    _design: Design
    _undo: deque[tuple[Design, str]]
    _redo: list[tuple[Design, str]]

    # Methods of the other parts, named for the type checker only (at run time they are the session's own).
    if TYPE_CHECKING:

        def _analysis_of(self, design: Design) -> Analysis: ...

        def _save(self, design: Design, *, strict: bool = False) -> None: ...

        def _commit(self, design: Design, analysis: Analysis, label: str) -> None: ...

        def _deliver(self) -> None: ...

    @property
    def can_undo(self) -> bool:
        """Whether there is a change to undo."""
        with self._lock:
            return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """Whether there is an undone change to redo."""
        with self._lock:
            return bool(self._redo)

    def undo_label(self) -> str | None:
        """The label of the change Undo would undo (None when there is none)."""
        with self._lock:
            return self._undo[-1][1] if self._undo else None

    def redo_label(self) -> str | None:
        """The label of the change Redo would redo (None when there is none)."""
        with self._lock:
            return self._redo[-1][1] if self._redo else None

    @property
    def history_labels(self) -> tuple[str, ...]:
        """Labels of the changes that can be undone, oldest first (the last is undone next)."""
        with self._lock:
            return tuple(label for _, label in self._undo)

    @property
    def redo_labels(self) -> tuple[str, ...]:
        """Labels of the undone changes, the one redone next first."""
        with self._lock:
            return tuple(label for _, label in reversed(self._redo))

    def undo(self) -> bool:
        """Go back one step; return False when there is nothing to undo."""
        with self._lock:
            if not self._undo:
                return False
            previous, label = self._undo[-1]
            analysis = self._analysis_of(previous)
            self._save(previous)
            self._undo.pop()
            self._redo.append((self._design, label))
            self._commit(previous, analysis, f"undo {label}")
        self._deliver()
        return True

    def redo(self) -> bool:
        """Redo the last undone step; return False when there is nothing to redo."""
        with self._lock:
            if not self._redo:
                return False
            following, label = self._redo[-1]
            analysis = self._analysis_of(following)
            self._save(following)
            self._redo.pop()
            self._undo.append((self._design, label))
            self._commit(following, analysis, f"redo {label}")
        self._deliver()
        return True
