"""The boundary-element added mass of a mesh hull, solved while the designer goes on working.

A mesh hull is analysed at once with the equivalent-ellipsoid estimate (the analysis says so, with its
expected error). With the ``bem`` extra installed, :class:`AddedMassWatch` then starts the solve in a child
process (:func:`studio.vehicle.mesh_added_mass.start_added_mass`, cached on disk by mesh content, scale and
ρ), shows its progress in words, and when the result lands re-analyses the open design, which then takes
it from the cache: every figure (verdict, analysis, simulation) moves to the boundary-element value with no
undo step, since the design itself did not change. A hull replaced before the solve ends cancels it.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future

from studio.physics.bem import bem_available
from studio.ui.text import md_text
from studio.vehicle.analysis import Analysis
from studio.vehicle.mesh_added_mass import BemJob, start_added_mass

__all__ = ["AddedMassWatch"]

log = logging.getLogger(__name__)

#: Progress is said at most this often (s): the solve reports far more often than anyone reads.
PROGRESS_EVERY_S = 0.25


class AddedMassWatch:
    """Start, follow and apply the boundary-element solve for the open design's mesh hull.

    ``show(text)`` is called (from a worker thread) with what to tell the designer; ``reanalyse(label)``
    when the result is in the cache and the open design should be analysed again.
    """

    def __init__(self, show: Callable[[str], None], reanalyse: Callable[[str], object]) -> None:
        self._show = show
        self._reanalyse = reanalyse
        self._lock = threading.Lock()
        self._key: object = None
        self._job: BemJob | None = None
        self._last_said = 0.0
        #: What was last said, for a tab that opens while the solve runs.
        self.status = ""

    def check(self, a: Analysis) -> None:
        """After every change: solve the added mass of ``a``'s hull if it is a mesh still on the estimate."""
        hull = a.design.hull
        solved = hull.shape in ("mesh", "myring")
        key = (hull, float(a.design.water.density_kg_m3)) if solved else None
        with self._lock:
            if key == self._key:
                return  # the same hull: a solve under way goes on, a result stays said
            old, self._job, self._key = self._job, None, key
        if old is not None and not old.done:
            old.cancel()  # the hull it was solving for is no longer the open one
        source = a.hull.added_mass_source
        if key is None or source.kind != "estimate" or not bem_available():
            # Not a mesh, a mesh already solved (cached: say where its figures come from), or no solver
            # (the analysis' warning says how to get one).
            self.status = (
                f"added mass: {md_text(source.text)}" if key is not None and source.kind == "bem" else ""
            )
            return
        self._say(
            f"boundary-element added mass of the {'Myring hull' if hull.shape == 'myring' else 'mesh'}: "
            "starting the solver (the estimate is used meanwhile)…"
        )
        try:
            job = start_added_mass(
                hull,
                a.design.water.density_kg_m3,
                progress=self._progress,
                on_done=lambda future, key=key: self._done(key, future),
            )
        except Exception as err:  # noqa: BLE001 - the estimate stays; say why the solve did not start
            self._say(f"**boundary-element added mass not computed:** {md_text(err)}; the estimate stays")
            return
        with self._lock:
            if self._key == key:
                self._job = job

    def _progress(self, fraction: float, stage: str) -> None:
        now = time.monotonic()
        if now - self._last_said < PROGRESS_EVERY_S and fraction < 1.0:
            return
        self._last_said = now
        self._say(f"boundary-element added mass of the mesh: {100.0 * fraction:.0f} % — {stage}")

    def _done(self, key: object, future: Future) -> None:
        if future.cancelled():
            return
        with self._lock:
            current = self._key == key
        if not current:
            return
        err = future.exception()
        if err is not None:
            self._say(
                f"**boundary-element solve failed:** {md_text(err)}; the equivalent-ellipsoid estimate stays"
            )
            return
        result = future.result()
        label = (
            f"boundary-element added mass of the mesh: {result.panels} panels, {result.elapsed_s:.1f} s "
            f"({result.solver})"
        )
        self._say(label)
        try:
            self._reanalyse(label)
        except Exception:
            log.exception("re-analysing after the boundary-element solve failed")

    def _say(self, text: str) -> None:
        self.status = text
        try:
            self._show(text)
        except Exception:
            log.exception("showing the added-mass progress failed")

    def close(self) -> None:
        """Cancel a solve still running."""
        with self._lock:
            job, self._job, self._key = self._job, None, None
        if job is not None and not job.done:
            job.cancel()
