"""The open design on the disk: the autosave (and the designer's file's backup), opening YAML, uploaded meshes.

``SessionFiles`` is a part of ``studio.ui.session.DesignSession`` (a mixin: its methods are the session's,
under the session's lock); it names below what it uses of the rest of the session. The module's helpers
write through a temporary file and a rename, so a failed write never leaves half a file.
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
from typing import TYPE_CHECKING

from studio.errors import DesignError, shown
from studio.geometry.mesh_io import mesh_from_bytes
from studio.io.design_yaml import loads, save_design
from studio.io.file_names import safe_file_stem
from studio.io.yaml_text import MAX_YAML_BYTES
from studio.vehicle.design import Design, Hull

__all__ = ["MESH_DIR_NAME", "SessionFiles"]

log = logging.getLogger("studio.ui.session")  # the session's one logger, as before it was split

#: Uploaded hull meshes are stored in this folder beside the working file.
MESH_DIR_NAME = "meshes"


class SessionFiles:
    """Saving the session's design to its working file, and the changes that come from files."""

    _lock: threading.RLock
    _design: Design
    _undo: deque[tuple[Design, str]]
    _redo: list[tuple[Design, str]]
    _working_file: Path
    _autosave: bool
    _designer_file: bool
    _header: str | None
    _backed_up: bool
    backup_file: Path | None
    save_error: str | None

    # Methods of the other parts, named for the type checker only (at run time they are the session's own).
    if TYPE_CHECKING:

        def apply(self, new_design: Design, *, label: str) -> Design: ...

        def edit(self, fn: Callable[[Design], Design], *, label: str, deliver: bool = True) -> Design: ...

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
