"""What an uploaded hull would do to the thrusters: which it would strand, and the offer to re-seat them.

``StudioUploads`` is a part of ``studio.ui.studio.Studio`` (a mixin: its methods are the studio's).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from studio.errors import DesignError
from studio.geometry.mesh_io import mesh_from_bytes
from studio.geometry.surface import HullSurface
from studio.ui.session import DesignSession
from studio.vehicle import edits
from studio.vehicle.checks import stranded
from studio.vehicle.design import Design

__all__ = ["StudioUploads"]


class StudioUploads:
    """The thrusters an uploaded hull mesh would strand or re-seat, measured on the present hull's surface."""

    session: DesignSession
    surface: HullSurface | None

    def _uploaded_surface(self, content: bytes, file_name: str) -> HullSurface | None:
        """The surface an uploaded hull mesh would have, placed at the design's hull centre (None when the
        mesh is unusable or the present hull is not known yet)."""
        try:
            mesh = mesh_from_bytes(
                content, file_type=Path(file_name).suffix, scale_m_per_unit=1.0, field="hull.file"
            )
        except DesignError:
            return None
        mesh.apply_translation(np.asarray(self.session.design.hull.centre_m, dtype=float))
        return HullSurface(mesh) if self.surface is not None else None

    def reseat_offer(
        self, content: bytes, file_name: str
    ) -> tuple[tuple[tuple[str, float], ...], Design] | None:
        """For an uploaded hull that would swallow or strand thrusters: which would move, and the design with
        them re-seated on it (None when the mesh itself is unusable)."""
        new_surface = self._uploaded_surface(content, file_name)
        if new_surface is None or self.surface is None:
            return None
        new, moved = edits.reseat_thrusters(self.session.design, self.surface, new_surface)
        return (moved, new) if moved else None

    def stranded_by(self, content: bytes, file_name: str) -> tuple[tuple[str, float], ...]:
        """The thrusters (name, stand-off m) an uploaded hull would leave hanging off it
        (``studio.vehicle.checks.stranded``); empty when none would, or the mesh is unusable."""
        new_surface = self._uploaded_surface(content, file_name)
        if new_surface is None or self.surface is None:
            return ()
        design = self.session.design
        points = [t.position_m for t in design.thrusters]
        old = np.array([self.surface.offset_of(p) for p in points])
        return stranded(design, old, np.array([new_surface.offset_of(p) for p in points]))
