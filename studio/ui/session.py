"""The one open design shared by every browser tab: current design, its analysis, undo/redo, autosave.

Every tab of the studio edits the same vehicle, and viser runs GUI callbacks on a thread pool, so all
state lives here behind one re-entrant lock. A change is all-or-nothing: the new design is checked
against its hull (``check_design``) and analysed before anything is touched, then written atomically to
the working file, and only then made current; a ``DesignError`` anywhere leaves the design, the history
and the file exactly as they were. A save the disk refuses (a read-only folder, a full disk) does not
refuse the edit: the change is kept in memory, ``save_error`` says why it is not on disk (the page shows
it) and the next save that succeeds clears it. Listeners are told of each change, in order, after the
lock is released — a slow listener (a tab being refreshed) never holds up an edit from another tab — so a
listener reads the state as it is when it runs (the latest change), not necessarily the one it was told of.

The working file is what makes a browser refresh or a server restart resume where the designer was:
``DesignSession.resume`` opens it again, or falls back (keeping a corrupt file aside for inspection).

This module holds the session's state, its changes and their delivery to the listeners; the history
(undo/redo, ``studio.ui.session_history``) and the files (autosave and backup, opening YAML, uploaded
meshes, ``studio.ui.session_files``) are parts of the same class, each in its own module.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable
from pathlib import Path

from studio.errors import DesignError
from studio.io.design_yaml import header_comment, load_design
from studio.io.file_lock import WorkingFileLock
from studio.ui.session_files import MESH_DIR_NAME, SessionFiles, _keep_corrupt
from studio.ui.session_history import SessionHistory
from studio.vehicle.analysis import Analysis, analyze, vehicle_hull
from studio.vehicle.checks import check_design
from studio.vehicle.design import Design

__all__ = ["MAX_UNDO_STEPS", "MESH_DIR_NAME", "DesignSession", "Listener"]

log = logging.getLogger(__name__)

#: How many changes can be undone; older ones are forgotten first.
MAX_UNDO_STEPS = 200
#: How often an edit is re-applied when other edits land while it is being validated.
_EDIT_ATTEMPTS = 4
#: How many of the latest current analyses are kept for Undo and Redo to reuse (``_analysis_of``).
RECENT_ANALYSES = 8

Listener = Callable[["DesignSession", str], None]


def _check_label(label: str) -> None:
    if not isinstance(label, str) or not label.strip():
        raise ValueError(f"label must be a non-empty string, got {label!r}")


class DesignSession(SessionHistory, SessionFiles):
    """Hold the open design, its cached analysis and its undo/redo history, safely across threads.

    Parameters
    ----------
    design : Design
        The design to start from; it is checked against its hull like any edit.
    working_file : Path
        The YAML file the session autosaves to after every change (and once on creation).
    autosave : bool
        Write ``working_file`` after every change; off, the session never writes the design.

    Raises
    ------
    DesignError
        If ``design`` fails ``check_design`` or cannot be analysed, or the working file cannot be written.
    """

    def __init__(
        self,
        design: Design,
        *,
        working_file: Path,
        autosave: bool = True,
        designer_file: bool = False,
    ) -> None:
        self._lock = threading.RLock()
        self._working_file = Path(working_file).resolve()
        self._autosave = autosave
        self._designer_file = designer_file
        self._file_lock = WorkingFileLock(self._working_file) if autosave else None
        if self._file_lock is not None:
            self._file_lock.acquire()  # DesignError if another studio has it open
        analysis = self._validated(design)
        self._design = design
        self._analysis = analysis
        self._revision = 0
        # Each entry is (design, label of the change that left it / leads back to it).
        self._undo: deque[tuple[Design, str]] = deque(maxlen=MAX_UNDO_STEPS)
        self._redo: list[tuple[Design, str]] = []
        self._listeners: list[Listener] = []
        #: The analyses last made current, newest last: Undo and Redo go back to a design of moments ago,
        #: and reusing its analysis reuses what the tabs' report computed of it once (its performance).
        self._recent: deque[Analysis] = deque([analysis], maxlen=RECENT_ANALYSES)
        #: Labels of committed changes whose listeners have not run yet, oldest first; one thread at a
        #: time delivers them (``_deliver``), outside the session lock.
        self._pending: deque[str] = deque()
        self._delivering = threading.Lock()
        #: Why the last save did not reach the disk (None: the working file holds the current design).
        self.save_error: str | None = None
        #: The comment block of the designer's own file, written back on every autosave.
        self._header = header_comment(self._working_file) if designer_file else None
        self._backed_up = False
        self.backup_file: Path | None = None
        #: The working file a resumed session was opened from (None: it started afresh).
        self.resumed_from: Path | None = None
        if designer_file:
            # The designer's file is theirs: nothing is written until they change something, and the
            # first write keeps the file as it was beside it (``backup_file``).
            return
        # The studio's own working file always holds the current design, even before the first edit
        # (after a fallback it replaces the missing or corrupt file).
        self._save(design, strict=True)

    # ------------------------------------------------------------------ state

    @property
    def design(self) -> Design:
        """The current design."""
        with self._lock:
            return self._design

    @property
    def analysis(self) -> Analysis:
        """The analysis of the current design, computed once per change."""
        with self._lock:
            return self._analysis

    @property
    def revision(self) -> int:
        """A counter that increases by one on every change (edit, undo, redo, open)."""
        with self._lock:
            return self._revision

    @property
    def working_file(self) -> Path:
        """The file the session autosaves to (absolute)."""
        return self._working_file

    # ---------------------------------------------------------------- changes

    def apply(self, new_design: Design, *, label: str) -> Design:
        """Make ``new_design`` current as one undoable step labelled ``label`` and return it.

        The design is checked against its hull and analysed first — outside the session lock, so a slow
        hull (a big uploaded mesh) never stalls the other tabs; on ``DesignError`` nothing changes and
        the error is re-raised. A design equal to the current one is not a change (no step, no
        notification), so a GUI that echoes a value back does not fill the history.
        """
        if not isinstance(new_design, Design):
            raise TypeError(f"apply needs a Design, got {type(new_design).__name__}")
        _check_label(label)
        with self._lock:
            if new_design == self._design:
                return self._design
        analysis = self._validated(new_design)
        with self._lock:
            if new_design == self._design:
                return self._design
            self._step(new_design, analysis, label)
        self._deliver()
        return new_design

    def edit(self, fn: Callable[[Design], Design], *, label: str, deliver: bool = True) -> Design:
        """Apply ``fn(current)`` as one step, without losing a concurrent edit.

        ``fn`` is applied to the current design and the result validated outside the lock; if another
        edit landed meanwhile, ``fn`` is applied again to the new current design (it must be a pure
        function of its argument). A ``DesignError`` raised by ``fn`` itself changes nothing either.

        With ``deliver`` False the change is committed (saved, undoable, current) but its listeners are
        told only at the next ``deliver`` (or by the next change delivered from any thread): a caller with
        a burst of edits commits them all and has the tabs refreshed once, for the latest.
        """
        _check_label(label)
        for _ in range(_EDIT_ATTEMPTS):
            with self._lock:
                base, revision = self._design, self._revision
            new_design = fn(base)
            if new_design == base:
                return base
            analysis = self._validated(new_design)
            with self._lock:
                committed = self._revision == revision
                if committed:
                    self._step(new_design, analysis, label)
            if committed:
                if deliver:
                    self._deliver()
                return new_design
        with self._lock:  # edits keep landing under us: finish this one holding the lock
            new_design = fn(self._design)
            if new_design == self._design:
                return self._design
            self._step(new_design, self._validated(new_design), label)
        if deliver:
            self._deliver()
        return new_design

    def _step(self, new_design: Design, analysis: Analysis, label: str) -> None:
        """Save, record and commit one undoable change (caller holds the lock)."""
        self._save(new_design)
        self._undo.append((self._design, label))
        self._redo.clear()
        self._commit(new_design, analysis, label)

    def reanalyse(self, *, label: str) -> bool:
        """Analyse the current design again (no undo step: the design is the same) and tell the listeners.

        For facts that arrive after the design was opened, e.g. a mesh hull's boundary-element added
        mass landing in the cache. Returns False when the analysis is unchanged."""
        with self._lock:
            design = self._design
        analysis = self._analysis_of(design)
        with self._lock:
            if self._design is not design or analysis.hull is self._analysis.hull:
                return False
            self._commit(design, analysis, label)
        self._deliver()
        return True

    # -------------------------------------------------------------- listeners

    def subscribe(self, callback: Listener) -> Callable[[], None]:
        """Call ``callback(session, label)`` after every change; return the function that unsubscribes."""
        with self._lock:
            self._listeners.append(callback)

        def unsubscribe() -> None:
            with self._lock:
                if callback in self._listeners:
                    self._listeners.remove(callback)

        return unsubscribe

    def close(self) -> None:
        """Release the working file for another studio (the design stays as last saved)."""
        if self._file_lock is not None:
            self._file_lock.release()

    # ----------------------------------------------------------------- resume

    @classmethod
    def resume(cls, working_file: Path, *, fallback: Design, autosave: bool = True) -> DesignSession:
        """Open the working file if it loads, else start from ``fallback``.

        A missing file starts from ``fallback``. A file that cannot be read or is not a valid design is
        renamed to ``<stem>.corrupt-<n>.yaml`` (the smallest free n), the reason is logged, and the
        session starts from ``fallback``, so the designer's last file is never overwritten unseen.
        """
        path = WorkingFileLock.free_sibling(Path(working_file)) if autosave else Path(working_file)
        if path.exists():
            try:
                design = load_design(path)
            except DesignError as err:
                kept = _keep_corrupt(path)
                log.warning(
                    "working file %s does not load (%s); kept it as %s and opened %r instead",
                    path,
                    err,
                    kept,
                    fallback.name,
                )
            else:
                session = cls(design, working_file=path, autosave=autosave)
                session.resumed_from = path
                return session
        return cls(fallback, working_file=path, autosave=autosave)

    # --------------------------------------------------------------- internal

    def _validated(self, design: Design) -> Analysis:
        """Check ``design`` against its hull and return its analysis; raise DesignError if it fails."""
        check_design(design)
        return analyze(design)

    def _analysis_of(self, design: Design) -> Analysis:
        """Return the analysis of a design that passed validation before (from the history): one of the
        latest analyses when it is of this design on the hull model ``analyze`` would use now (a hull's
        boundary-element added mass may have landed since), else a new one."""
        hull = vehicle_hull(design)
        with self._lock:
            recent = tuple(self._recent)
        for a in reversed(recent):
            if a.hull is hull and a.design == design:
                return a
        return analyze(design)

    def _commit(self, design: Design, analysis: Analysis, label: str) -> None:
        """Make ``design`` current and queue the change for the listeners (caller holds the lock; the
        caller calls ``_deliver`` once it has released it)."""
        self._design = design
        self._analysis = analysis
        if not any(a is analysis for a in self._recent):
            self._recent.append(analysis)
        self._revision += 1
        self._pending.append(label)

    def deliver(self) -> None:
        """Tell the listeners of every committed change they have not been told of yet (``edit`` with
        ``deliver`` False), in order; returns at once if another thread is delivering (it tells them)."""
        self._deliver()

    def _deliver(self) -> None:
        """Tell the listeners of every queued change, in order, outside the session lock.

        One thread delivers at a time; a thread that finds another delivering leaves its change in the
        queue for that thread (which drains it), so no edit waits for another tab's refresh. A listener
        that edits the design queues its change the same way and sees it delivered after its own.
        """
        while True:
            if not self._delivering.acquire(blocking=False):
                return
            try:
                while True:
                    with self._lock:
                        if not self._pending:
                            break
                        label = self._pending.popleft()
                        listeners = tuple(self._listeners)
                    for callback in listeners:
                        try:
                            callback(self, label)
                        except Exception:
                            # One broken panel must not stop the others from updating, nor undo the change.
                            log.exception("design listener %r failed after %r", callback, label)
            finally:
                self._delivering.release()
            with self._lock:  # a change queued between the last check and the release: deliver it too
                if not self._pending:
                    return
