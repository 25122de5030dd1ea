"""The studio's Optimise tab: place thrusters on the hull with ``studio.optimize``, watch the search, then
preview the layout it found beside the open one, compare the two, and accept it (one undo step) or discard it.

The tab holds handles, not physics. The search is ``optimize_layout`` run on one background thread (never
on viser's callback threads, which must stay free for the other tabs), one run at a time, its candidates
scored on a local Dask cluster by default (started on the first run and kept for the next; the scoring then
leaves the studio's process, which stays responsive), in this process, or on a Dask scheduler; its
``progress`` callback drives the progress bar and the status line, and the Stop button sets the flag its
``should_stop`` polls. The numbers of the comparison come from ``analyze`` of both designs and from the
optimiser's own ``score_layout``.
"""

from __future__ import annotations

import logging
import threading
import time

import numpy as np
import viser

from studio.errors import DesignError
from studio.optimize import (
    SearchSettings,
    optimize_layout,
    prepare,
)
from studio.optimize.search import HistoryEntry, PreparedProblem
from studio.parallel import LOCAL, SERIAL, Evaluator
from studio.ui.panels.optimise_form import (
    EVALUATE_HERE,
    EVALUATE_LOCAL,
    EVALUATE_SCHEDULER,
    TABLE_HINT,
    OptimizeControls,
    OptimizeOutcome,
    build_optimize_panel,
    comparison_markdown,
    design_score,
    objective_unit,
    read_request,
)
from studio.ui.session import DesignSession
from studio.ui.text import md_text
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design

__all__ = [
    "ACCEPT_LABEL",
    "TABLE_HINT",
    "OptimizeControls",
    "OptimizeOutcome",
    "OptimizePanel",
    "build_optimize_panel",
    "comparison_markdown",
    "design_score",
    "read_request",
]

log = logging.getLogger(__name__)

#: The undo-history label of an accepted layout.
ACCEPT_LABEL = "optimise layout"
#: Colour and drawn length of the previewed ("ghost") thrusters: green, apart from the orange of the open ones.
GHOST_RGB = (10, 150, 60)
GHOST_ARROW_M = 0.08
#: The status line and progress bar are refreshed at most this often (s): each GUI message re-renders the
#: panel in every tab, and a small problem finishes a generation every few milliseconds.
PROGRESS_EVERY_S = 0.1
#: Share of the progress bar (%) the global search fills; the local refinement fills the rest.
GLOBAL_SHARE_PCT = 90.0


class OptimizePanel:
    """The Optimise tab's logic on its ``controls``: run, stop, preview, accept, discard (see module doc).

    ``scene_root`` is the scene node the design is drawn under (its body frame); the preview's ghost
    thrusters go under ``{scene_root}/optimise``, so they move with the vehicle when it is simulated.
    """

    def __init__(
        self,
        server: viser.ViserServer | viser.ClientHandle,
        session: DesignSession,
        controls: OptimizeControls,
        *,
        scene_root: str = "/vehicle",
    ) -> None:
        self.server = server
        self.session = session
        self.controls = controls
        self.ghost_prefix = f"{scene_root.rstrip('/')}/optimise"
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._running = False
        self._outcome: OptimizeOutcome | None = None
        self._ghosts: list = []
        self._last_progress = 0.0
        self._evaluator = None
        #: How long to wait for a Dask scheduler to answer and have a worker (s).
        self._evaluator_timeout_s = 10.0
        c = controls

        @c.run.on_click
        def _(_e) -> None:
            self.run()  # its answer (started or not) is for callers from Python; the panel says why

        @c.stop.on_click
        def _(_e) -> None:
            self.stop()

        @c.accept.on_click
        def _(_e) -> None:
            self.accept()

        c.discard.on_click(lambda _e: self.discard())
        c.preview.on_update(lambda _e: self._show_preview())

    # -- state --------------------------------------------------------------------------------------
    @property
    def running(self) -> bool:
        """Whether a search is running."""
        with self._lock:
            return self._running

    @property
    def outcome(self) -> OptimizeOutcome | None:
        """The finished run waiting for Accept or Discard, if any."""
        with self._lock:
            return self._outcome

    @property
    def ghost_names(self) -> tuple[str, ...]:
        """Scene node names of the preview drawn now (empty when none is)."""
        with self._lock:
            return tuple(h.name for h in self._ghosts)

    # -- actions ------------------------------------------------------------------------------------
    def run(self) -> bool:
        """Read and check the settings, then start the search on its own thread; return whether it started.

        A bad setting is shown in the panel and starts nothing; so does pressing Run during a run.
        """
        c = self.controls
        with self._lock:
            if self._running:
                c.status.content = "A run is already going: stop it first."
                return False
            base = self.session.analysis
            try:
                problem, settings = read_request(c)
                prepared = prepare(
                    base.design, problem
                )  # fixed names, mass budget: refused here, before any thread
                where = c.evaluate.value
                if where == EVALUATE_SCHEDULER and not str(c.scheduler.value).strip():
                    raise DesignError(
                        "scheduler address", "is needed to evaluate on a Dask scheduler (tcp://host:8786)"
                    )
            except DesignError as err:
                c.status.content = f"**Not started:** {md_text(err)}"
                return False
            self._clear_outcome()
            self._stop.clear()
            self._running = True
            self._last_progress = 0.0
            c.run.disabled = True
            c.stop.disabled = False
            c.progress.animated = True
            c.progress.value = 0.0
            c.status.content = f"**Running** — scoring the first population of {problem.n_placed} thrusters…"
            self._thread = threading.Thread(
                target=self._work, args=(base, prepared, settings), name="studio-optimise", daemon=True
            )
            self._thread.start()
            return True

    def stop(self) -> None:
        """Ask the running search to end with the best layout found so far."""
        if self.running:
            self._stop.set()
            self.controls.status.content = "**Stopping** at the end of this step…"

    def accept(self) -> bool:
        """Make the optimised layout the open design as one undo step; return whether it was applied.

        The run optimised the design as it was when it started; if the design has been edited since,
        accepting would silently undo those edits, so it is refused (Discard and run again).
        """
        c = self.controls
        outcome = self.outcome
        if outcome is None:
            c.status.content = "Nothing to accept: run the optimiser first."
            return False
        base = outcome.base.design
        best = outcome.result.best

        def change(current: Design) -> Design:
            if current != base:
                raise DesignError(
                    "optimise",
                    "the open design changed since this run started; Discard and run "
                    "again on the current design",
                )
            assert best is not None  # an outcome is kept only for a run that found a layout
            return best.design

        try:
            self.session.edit(change, label=ACCEPT_LABEL)
        except DesignError as err:
            c.status.content = f"**Not applied:** {md_text(err)}"
            return False
        with self._lock:
            self._clear_outcome()
            c.table.content = "**Accepted** — " + outcome.table
        c.status.content = (
            f"Accepted: {len(outcome.candidate.design.thrusters)} thrusters "
            f"({md_text(', '.join(outcome.candidate.design.thruster_names))}). Undo brings the previous "
            "layout back."
        )
        return True

    def discard(self) -> None:
        """Drop the result and its preview; the open design is unchanged."""
        with self._lock:
            had = self._outcome is not None
            self._clear_outcome()
            self.controls.table.content = TABLE_HINT
        self.controls.status.content = (
            "Discarded: the open design is unchanged." if had else "Nothing to discard."
        )

    def wait(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for a running search to end; return whether none is running."""
        thread = self._thread
        if thread is not None:
            thread.join(timeout_s)
        return not self.running

    def close(self) -> None:
        """Stop a running search, wait for its thread, and stop the cluster if one was started."""
        self._stop.set()
        self.wait(10.0)
        if self._evaluator is not None:
            self._evaluator.close()
            self._evaluator = None

    def _evaluator_for(self, where: str, address: str) -> Evaluator:
        """Return (starting it if needed) the evaluator for the "evaluate on" choice; keep it for the next run."""
        wanted = {EVALUATE_LOCAL: LOCAL, EVALUATE_HERE: SERIAL}.get(where, address.strip())
        if self._evaluator is not None and self._evaluator.scheduler != wanted:
            self._evaluator.close()
            self._evaluator = None
        if self._evaluator is None:
            if wanted != SERIAL:
                self.controls.status.content = (
                    f"**Starting** the {where}…"
                    if where == EVALUATE_LOCAL
                    else f"**Connecting** to {md_text(wanted)}…"
                )
            evaluator = Evaluator(wanted, timeout_s=self._evaluator_timeout_s)
            evaluator.start()
            self._evaluator = evaluator
        return self._evaluator

    # -- the search thread --------------------------------------------------------------------------
    def _work(self, base: Analysis, prepared: PreparedProblem, settings: SearchSettings) -> None:
        c = self.controls
        problem = prepared.problem
        started = time.perf_counter()
        try:
            evaluator = self._evaluator_for(c.evaluate.value, str(c.scheduler.value))
            result = optimize_layout(
                base.design,
                problem,
                settings,
                evaluator=evaluator,
                prepared=prepared,
                progress=lambda entry, total: self._on_progress(entry, total, settings, started),
                should_stop=self._stop.is_set,
            )
            if result.best is None:
                c.status.content = (
                    "**No feasible layout found** "
                    f"({result.evaluations} evaluations{', stopped' if result.stopped else ''}): "
                    "try a smaller stand-off or spacing, or more generations."
                )
                return
            candidate = analyze(result.best.design)
            base_score = design_score(base, problem.objective)
            table = comparison_markdown(
                base, candidate, base_score, result.best.score, problem.objective, result
            )
            with self._lock:
                self._outcome = OptimizeOutcome(result, problem, base, candidate, base_score, table)
                c.table.content = table
                for handle in (c.preview, c.accept, c.discard):
                    handle.disabled = False
                self._show_preview()
            gain = result.best.score.value - base_score.value
            c.status.content = (
                f"{'**Stopped** early' if result.stopped else '**Done**'} in {result.elapsed_s:.1f} s: "
                f"objective {result.best.score.value:.3g} {objective_unit(problem.objective)} "
                f"({gain:+.3g} on the open design). Accept or Discard below."
            )
        except DesignError as err:
            c.status.content = f"**Not run:** {md_text(err)}"
        except ConnectionError as err:
            c.status.content = f"**Not run:** {md_text(err)}"
        except Exception as err:
            log.exception("optimisation failed")
            c.status.content = f"**The optimiser failed:** {md_text(f'{type(err).__name__}: {err}')}"
        finally:
            with self._lock:
                self._running = False
                c.progress.animated = False
                c.progress.value = 100.0
                c.run.disabled = False
                c.stop.disabled = True

    def _on_progress(self, entry: HistoryEntry, total: int, settings: SearchSettings, started: float) -> None:
        now = time.perf_counter()
        last_generation = entry.phase == "global" and entry.step >= total
        if now - self._last_progress < PROGRESS_EVERY_S and not last_generation:
            return
        self._last_progress = now
        refine = settings.local_max_evaluations
        share = GLOBAL_SHARE_PCT if refine > 0 else 100.0
        if entry.phase == "global":
            pct = share * min(entry.step / total, 1.0)
            where = f"generation {entry.step} / {total}"
        else:
            pct = share + (100.0 - share) * min(entry.step / max(refine, 1), 1.0)
            where = f"refining, step {entry.step} / {refine}"
        best = "none feasible yet" if entry.best_value is None else f"{entry.best_value:.3g}"
        with self._lock:
            if self._stop.is_set():
                return  # the "Stopping…" line stays until the run ends
            self.controls.progress.value = float(min(max(pct, 0.0), 100.0))
            self.controls.status.content = (
                f"**Running** — {where} · {entry.evaluations} evaluations · best {best}"
                f" · {now - started:.1f} s"
            )

    # -- preview ------------------------------------------------------------------------------------
    def _show_preview(self) -> None:
        """Draw the outcome's placed thrusters as ghosts when Preview is on; remove them otherwise."""
        with self._lock:
            self._remove_ghosts()
            outcome = self._outcome
            if outcome is None or not self.controls.preview.value:
                return
            placed = [t for t in outcome.candidate.design.thrusters if t.name not in outcome.problem.fixed]
            starts = np.array([t.position_m for t in placed], dtype=float)
            ends = starts + GHOST_ARROW_M * np.array([t.direction for t in placed], dtype=float)
            scene = self.server.scene
            with self.server.atomic():
                self._ghosts.append(
                    scene.add_arrows(
                        f"{self.ghost_prefix}/arrows",
                        np.stack([starts, ends], axis=1),
                        GHOST_RGB,
                        shaft_radius=0.006,
                        head_radius=0.014,
                        head_length=0.022,
                    )
                )
                for t in placed:
                    self._ghosts.append(
                        scene.add_icosphere(
                            f"{self.ghost_prefix}/mounts/{t.name}",
                            radius=0.01,
                            color=GHOST_RGB,
                            cast_shadow=False,
                            receive_shadow=False,
                            position=t.position_m,
                        )
                    )
                    self._ghosts.append(
                        scene.add_label(
                            f"{self.ghost_prefix}/labels/{t.name}",
                            f"new {t.name}",
                            position=t.position_m,
                            font_screen_scale=0.6,
                            anchor="bottom-left",
                        )
                    )

    def _remove_ghosts(self) -> None:
        for handle in self._ghosts:
            handle.remove()
        self._ghosts = []

    def _clear_outcome(self) -> None:
        """Forget the outcome, remove its preview and disable its buttons (caller holds the lock)."""
        self._outcome = None
        self._remove_ghosts()
        for handle in (self.controls.preview, self.controls.accept, self.controls.discard):
            handle.disabled = True
