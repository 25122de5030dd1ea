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
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from studio.errors import DesignError, shown
from studio.geometry.mesh_io import mesh_from_bytes
from studio.io.design_yaml import header_comment, load_design, loads, save_design
from studio.io.file_lock import WorkingFileLock
from studio.io.file_names import safe_file_stem
from studio.io.yaml_text import MAX_YAML_BYTES
from studio.vehicle.analysis import Analysis, analyze, vehicle_hull
from studio.vehicle.checks import check_design
from studio.vehicle.design import Design, Hull

__all__ = ["MAX_UNDO_STEPS", "MESH_DIR_NAME", "DesignSession", "Listener"]

log = logging.getLogger(__name__)

#: How many changes can be undone; older ones are forgotten first.
MAX_UNDO_STEPS = 200
#: How often an edit is re-applied when other edits land while it is being validated.
_EDIT_ATTEMPTS = 4
#: Uploaded hull meshes are stored in this folder beside the working file.
MESH_DIR_NAME = "meshes"
#: How many of the latest current analyses are kept for Undo and Redo to reuse (``_analysis_of``).
RECENT_ANALYSES = 8

Listener = Callable[["DesignSession", str], None]


def _check_label(label: str) -> None:
    if not isinstance(label, str) or not label.strip():
        raise ValueError(f"label must be a non-empty string, got {label!r}")


class DesignSession:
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

    def load_text(self, text: str | bytes, *, base_dir: Path, uploaded: bool = False) -> Design:
        """Open a design from YAML text (or uploaded UTF-8 bytes) as one undoable step, "open NAME".

        Mesh paths in the file resolve against ``base_dir``; an ``uploaded`` design may only name meshes
        inside the studio's own ``meshes/`` folder beside the working file (a page must not make the
        studio read, and show every tab, any mesh on the disk). A file that is not UTF-8, not valid
        YAML or not a valid design raises ``DesignError`` and changes nothing.
        """
        if isinstance(text, (bytes, bytearray, memoryview)):
            if len(text) > MAX_YAML_BYTES:
                raise DesignError(
                    "upload",
                    f"is {len(text) / 2**20:.1f} MiB; a design file is at most "
                    f"{MAX_YAML_BYTES / 2**20:.0f} MiB",
                )
            try:
                text = bytes(text).decode("utf-8")
            except UnicodeDecodeError as err:
                raise DesignError(
                    "upload", f"is not UTF-8 text (byte {err.start}: {err.reason}); upload a design YAML file"
                ) from None
        mesh_root = self._working_file.parent / MESH_DIR_NAME if uploaded else None
        design = loads(text, base_dir=base_dir, check=True, mesh_root=mesh_root)
        return self.apply(design, label=f"open {design.name}")

    def replace_hull_mesh(
        self, data: bytes, *, file_name: str, scale_m_per_unit: float, reseat: bool = False
    ) -> Design:
        """Make an uploaded mesh the hull (keeping its centre) as one undoable step.

        With ``reseat``, thrusters the new hull would swallow or strand move onto its surface at the stand-off
        they had (directions kept), in the same step.

        The mesh is checked (``mesh_from_bytes``, errors name ``hull.file``) before anything is written,
        then stored beside the working file as ``meshes/<stem>-<sha256 prefix><suffix>``. The content
        hash in the name means a path always holds the same bytes, so earlier designs in the history
        keep their own hull and the hull-model cache (keyed by path) never serves a stale mesh.
        """
        name = Path(str(file_name)).name  # Drop any folders a browser or a crafted request put in.
        suffix = Path(name).suffix
        if "\x00" in name or len(name) > 120 or not Path(name).stem or not suffix:
            raise DesignError(
                "hull.file",
                f"uploaded file name {shown(file_name)} needs a name of at most 120 characters and an "
                "extension such as .stl",
            )
        stem = safe_file_stem(Path(name).stem, fallback="hull", max_chars=60)
        # Parsed and checked here, outside the session lock: a big mesh must not stall the other tabs.
        mesh_from_bytes(data, file_type=suffix, scale_m_per_unit=scale_m_per_unit, field="hull.file")
        digest = hashlib.sha256(bytes(data)).hexdigest()[:12]
        target = self._working_file.parent / MESH_DIR_NAME / f"{stem}-{digest}{suffix.lower()}"
        created = not target.exists()
        if created:
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
                _write_atomically(target, bytes(data))
            except OSError as err:
                raise DesignError(
                    "hull.file", f"cannot store the mesh as {shown(str(target))}: {err}"
                ) from None

        def with_mesh(design: Design) -> Design:
            hull = Hull(
                shape="mesh",
                file=str(target),
                scale_m_per_unit=float(scale_m_per_unit),
                centre_m=design.hull.centre_m,
            )
            if not reseat:
                return replace(design, hull=hull)
            # Re-seat the thrusters on the new surface, stand-off and direction kept: one undo step.
            from studio.geometry.surface import HullSurface
            from studio.vehicle.analysis import vehicle_hull
            from studio.vehicle.edits import reseat_thrusters

            old = HullSurface(vehicle_hull(design).mesh)
            new = HullSurface(vehicle_hull(replace(design, hull=hull)).mesh)
            return reseat_thrusters(replace(design, hull=hull), old, new)[0]

        try:
            return self.edit(with_mesh, label=f"replace hull with {name}")
        except DesignError:
            # The mesh is fine but the design is not (a thruster now inside the hull): leave no trace.
            if created and not self._mesh_in_use(target):
                target.unlink(missing_ok=True)
            raise

    def _mesh_in_use(self, path: Path) -> bool:
        """Whether the current design or any design in the history uses the mesh file ``path``."""
        with self._lock:
            designs = [self._design, *(d for d, _ in self._undo), *(d for d, _ in self._redo)]
        return any(d.hull.file == str(path) for d in designs)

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

    def _save(self, design: Design, *, strict: bool = False) -> None:
        """Autosave ``design``; a write the disk refuses sets ``save_error`` and keeps the change in memory.

        A designer's own file keeps its header comments, and before the studio first overwrites it the
        file as it was is copied beside it (``<name>.backup.yaml``), through a temporary file and a rename
        like the design itself, so a full disk never leaves half a backup. With ``strict`` (the first save
        of a new session) an unwritable working file is a DesignError instead.
        """
        if not self._autosave:
            return
        try:
            self._working_file.parent.mkdir(parents=True, exist_ok=True)
            if self._designer_file and not self._backed_up and self._working_file.is_file():
                backup = self._working_file.with_name(self._working_file.stem + ".backup.yaml")
                _copy_atomically(self._working_file, backup)
                self.backup_file = backup
                self._backed_up = True
            save_design(design, self._working_file, header=self._header)
        except OSError as err:
            with contextlib.suppress(OSError):  # a read-only folder refuses the clean-up too
                self._working_file.with_name(self._working_file.name + ".tmp").unlink(missing_ok=True)
            reason = err.strerror or str(err)
            if strict:
                raise DesignError(
                    "working_file", f"cannot save to {str(self._working_file)!r}: {reason}"
                ) from None
            self.save_error = f"cannot save to {self._working_file}: {reason}"
            log.warning("%s; the design is kept in memory", self.save_error)
            return
        self.save_error = None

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


def _write_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file, so a failed write never leaves half a file."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


def _copy_atomically(source: Path, target: Path) -> None:
    """Copy ``source`` to ``target`` (contents and times) through a temporary file and a rename."""
    tmp = target.with_name(target.name + ".tmp")
    try:
        shutil.copy2(source, tmp)
        os.replace(tmp, target)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


def _keep_corrupt(path: Path) -> Path | None:
    """Rename ``path`` to the first free ``<stem>.corrupt-<n>.yaml`` and return it (None if that fails)."""
    n = 1
    while (kept := path.with_name(f"{path.stem}.corrupt-{n}.yaml")).exists():
        n += 1
    try:
        os.replace(path, kept)
    except OSError as err:
        log.warning("could not keep the corrupt working file %s aside: %s", path, err)
        return None
    return kept
