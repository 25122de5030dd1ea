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
import math
import threading
import time
from dataclasses import dataclass

import numpy as np
import viser
from viser._gui_handles import GuiProgressBarHandle  # not exported by viser 1.1.1's top level

from studio.errors import DesignError
from studio.optimize import (
    DirectionSet,
    LayoutProblem,
    Objective,
    OptimizationResult,
    SearchSettings,
    ThrusterGroup,
    optimize_layout,
    prepare,
)
from studio.optimize.objective import Score, score_layout
from studio.optimize.problem import DIRECTION_KINDS, OBJECTIVE_KINDS
from studio.optimize.search import HistoryEntry, PreparedProblem, manoeuvre_speed
from studio.parallel import LOCAL, SERIAL, Evaluator
from studio.physics.allocation import DOF_NAMES
from studio.ui.session import DesignSession
from studio.ui.text import md_cell, md_text
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design

__all__ = [
    "ACCEPT_LABEL",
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
TABLE_HINT = "Press **Run optimiser**: the layout found is compared here with the open design."

OBJECTIVE_HELP = {
    "capacity": "the worst pure-axis capacity over the required DoF, both signs (moments over L), N",
    "sigma-min": "the smallest singular value of the scaled allocation rows of the required DoF, N",
    "mix": "capacity − thrust–drag offset penalty − ½ × N−1 loss, N",
    "manoeuvre": "simulated: the slowest speed made good along the required translations, m/s",
}
DIRECTION_HELP = {
    "free": "any direction",
    "tangent": "tangent to the hull under the thruster",
    "normal": "along the outward hull normal",
    "axes": "one of ±x, ±y, ±z",
    "cone": "90° from z: any horizontal direction",
}


@dataclass(frozen=True)
class OptimizeControls:
    """Handles of the Optimise tab."""

    objective: viser.GuiDropdownHandle
    dofs: dict[str, viser.GuiCheckboxHandle]
    count: viser.GuiNumberHandle
    directions: viser.GuiDropdownHandle
    symmetric: viser.GuiCheckboxHandle
    fixed: viser.GuiTextHandle
    offset_m: viser.GuiNumberHandle
    min_spacing_m: viser.GuiNumberHandle
    seed: viser.GuiNumberHandle
    generations: viser.GuiNumberHandle
    population: viser.GuiNumberHandle
    refinement: viser.GuiNumberHandle
    run: viser.GuiButtonHandle
    stop: viser.GuiButtonHandle
    progress: GuiProgressBarHandle
    status: viser.GuiMarkdownHandle
    table: viser.GuiMarkdownHandle
    preview: viser.GuiCheckboxHandle
    accept: viser.GuiButtonHandle
    discard: viser.GuiButtonHandle
    evaluate: viser.GuiDropdownHandle
    scheduler: viser.GuiTextHandle


#: Where the candidates are scored (the "evaluate on" dropdown), the first being the default.
EVALUATE_LOCAL, EVALUATE_HERE, EVALUATE_SCHEDULER = "local Dask cluster", "this process", "Dask scheduler"
EVALUATE_CHOICES = (EVALUATE_LOCAL, EVALUATE_HERE, EVALUATE_SCHEDULER)


@dataclass(frozen=True)
class OptimizeOutcome:
    """A finished run waiting for Accept or Discard: what it found, measured against where it started."""

    result: OptimizationResult
    """Its ``best`` is never None here (a run without a feasible layout leaves no outcome)."""
    problem: LayoutProblem
    base: Analysis
    """The open design when the run started, analysed."""
    candidate: Analysis
    """``result.best.design``, analysed."""
    base_score: Score
    table: str


def build_optimize_panel(gui: viser.GuiApi, design: Design) -> OptimizeControls:
    """Add the Optimise controls to ``gui`` (inside a tab), defaults taken from ``design``; wire nothing."""
    gui.add_markdown(
        "Place thrusters on the hull for a stated objective. The thrusters not kept fixed are "
        "replaced; the result is previewed (green) and compared before you accept it."
    )
    objective = gui.add_dropdown(
        "objective",
        OBJECTIVE_KINDS,
        initial_value="capacity",
        hint="; ".join(f"{k}: {v}" for k, v in OBJECTIVE_HELP.items()),
    )
    with gui.add_folder("required DoF"):
        dofs = {d: gui.add_checkbox(d, True) for d in DOF_NAMES}
    count = gui.add_number(
        "thrusters to place",
        len(design.thrusters),
        min=1,
        max=24,
        step=1,
        hint="new thrusters, named T1s/T1p… (symmetric) or T1, T2…",
    )
    directions = gui.add_dropdown(
        "directions",
        DIRECTION_KINDS,
        initial_value="free",
        hint="; ".join(f"{k}: {v}" for k, v in DIRECTION_HELP.items()),
    )
    symmetric = gui.add_checkbox("port/starboard symmetric", True, hint="place mirror pairs (an even count)")
    fixed = gui.add_text(
        "keep fixed (names, comma-separated)",
        "",
        hint="thrusters of the open design that stay where they are",
    )
    offset_m = gui.add_number("stand-off from the hull (m)", 0.03, min=0.0, step=0.005)
    min_spacing_m = gui.add_number(
        "min spacing (m)", 0.1, min=0.0, step=0.01, hint="centre to centre, between any two thrusters"
    )
    with gui.add_folder("effort", expand_by_default=False):
        seed = gui.add_number("seed", 0, min=0, step=1, hint="the same seed gives the same layout")
        generations = gui.add_number(
            "generations", 100, min=1, step=1, hint="differential-evolution generations (the main effort)"
        )
        population = gui.add_number("population per parameter", 8, min=4, step=1)
        refinement = gui.add_number(
            "refinement evaluations",
            1000,
            min=0,
            step=100,
            hint="Nelder–Mead polish of the best layout; 0 skips it",
        )
        evaluate = gui.add_dropdown(
            "evaluate on",
            EVALUATE_CHOICES,
            initial_value=EVALUATE_LOCAL,
            hint="where each generation is scored; the same seed gives the same layout on any",
        )
        scheduler = gui.add_text("scheduler address", "", hint="tcp://host:8786, for 'Dask scheduler'")
    run = gui.add_button("Run optimiser", icon=viser.Icon.PLAYER_PLAY)
    stop = gui.add_button("Stop", disabled=True, icon=viser.Icon.PLAYER_STOP)
    progress = gui.add_progress_bar(0.0)
    status = gui.add_markdown("")
    table = gui.add_markdown(TABLE_HINT)
    preview = gui.add_checkbox(
        "preview in the 3-D scene", True, disabled=True, hint="draw the optimised thrusters as green arrows"
    )
    accept = gui.add_button("Accept (undoable)", disabled=True, color="green")
    discard = gui.add_button("Discard", disabled=True)
    return OptimizeControls(
        objective,
        dofs,
        count,
        directions,
        symmetric,
        fixed,
        offset_m,
        min_spacing_m,
        seed,
        generations,
        population,
        refinement,
        run,
        stop,
        progress,
        status,
        table,
        preview,
        accept,
        discard,
        evaluate,
        scheduler,
    )


def _whole(label: str, value, *, low: int) -> int:
    """Return ``value`` as an int, or raise DesignError naming the control when it is not a whole number ≥ low."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value != int(value)
        or value < low
    ):
        raise DesignError(label, f"must be a whole number ≥ {low}, got {value!r}")
    return int(value)


def _metres(label: str, value) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value < 0
    ):
        raise DesignError(label, f"must be a distance ≥ 0 m, got {value!r}")
    return float(value)


def read_request(controls: OptimizeControls) -> tuple[LayoutProblem, SearchSettings]:
    """Return the problem and search settings the controls describe; raise DesignError naming a bad one."""
    dofs = tuple(d for d, box in controls.dofs.items() if box.value)
    if not dofs:
        raise DesignError("required DoF", "tick at least one DoF the layout must control")
    count = _whole("thrusters to place", controls.count.value, low=1)
    fixed = tuple(n.strip() for n in str(controls.fixed.value).split(",") if n.strip())
    problem = LayoutProblem(
        groups=(
            ThrusterGroup(
                count, DirectionSet(controls.directions.value), symmetric=bool(controls.symmetric.value)
            ),
        ),
        objective=Objective(controls.objective.value, dofs=dofs),
        fixed=fixed,
        offset_m=_metres("stand-off from the hull (m)", controls.offset_m.value),
        min_spacing_m=_metres("min spacing (m)", controls.min_spacing_m.value),
    )
    settings = SearchSettings(
        seed=_whole("seed", controls.seed.value, low=0),
        max_generations=_whole("generations", controls.generations.value, low=1),
        population=_whole("population per parameter", controls.population.value, low=4),
        local_max_evaluations=_whole("refinement evaluations", controls.refinement.value, low=0),
    )
    return problem, settings


def design_score(analysis: Analysis, objective: Objective) -> Score:
    """Score an existing design for ``objective`` exactly as the optimiser scores its candidates."""
    return score_layout(
        analysis.allocation_matrix,
        analysis.thrust_min_n,
        analysis.thrust_max_n,
        objective,
        reference_length_m=analysis.reference_length_m,
        drag_centres_m=np.asarray(analysis.hull.drag_centres_m),
        manoeuvre=lambda: manoeuvre_speed(analysis.design, objective),
    )


def _unit(objective: Objective) -> str:
    return "m/s" if objective.kind == "manoeuvre" else "N"


def _offsets(a: Analysis) -> str:
    return ", ".join(
        f"{d} {al.offset_distance_m * 1e3:.1f} mm" if al.offset_distance_m is not None else f"{d} —"
        for d, al in zip(DOF_NAMES[:3], a.alignment)
    )


def comparison_markdown(
    base: Analysis,
    candidate: Analysis,
    base_score: Score,
    candidate_score: Score,
    objective: Objective,
    result: OptimizationResult,
) -> str:
    """Return the markdown table of the open design (``base``) beside the optimised one (``candidate``)."""
    unit = _unit(objective)
    better = candidate_score.value > base_score.value

    def value(s: Score, bold: bool) -> str:
        text = f"{s.value:.3g} {unit}" if math.isfinite(s.value) else "—"
        return f"**{text}**" if bold else text

    rows = [
        (f"**objective: {objective.kind}**", value(base_score, not better), value(candidate_score, better)),
        (
            "thrusters",
            f"{len(base.design.thrusters)}",
            f"{len(candidate.design.thrusters)}: {md_cell(', '.join(candidate.design.thruster_names))}",
        ),
        (
            "rank · lost",
            f"{base.allocation.rank} · {', '.join(base.allocation.uncontrollable_dofs) or 'none'}",
            f"{candidate.allocation.rank} · {', '.join(candidate.allocation.uncontrollable_dofs) or 'none'}",
        ),
        ("σ_min (N)", f"{base_score.sigma_min_n:.3g}", f"{candidate_score.sigma_min_n:.3g}"),
        (
            "condition number",
            f"{base.allocation.condition_number:.3g}",
            f"{candidate.allocation.condition_number:.3g}",
        ),
    ]
    for k, dof in enumerate(DOF_NAMES):
        label = f"{dof} ({'N' if k < 3 else 'N·m'})"
        if dof in objective.dofs:
            label = f"**{label}**"
        rows.append(
            (
                label,
                f"{base.max_wrench[k, 0]:+.1f} / {base.max_wrench[k, 1]:+.1f}",
                f"{candidate.max_wrench[k, 0]:+.1f} / {candidate.max_wrench[k, 1]:+.1f}",
            )
        )
    rows.append(("thrust–drag offsets", _offsets(base), _offsets(candidate)))
    if objective.kind == "mix":
        rows.append(
            (
                "offset penalty (N)",
                f"{base_score.offset_penalty_n:.3g}",
                f"{candidate_score.offset_penalty_n:.3g}",
            )
        )
        rows.append(
            (
                "N−1 capacity loss (N)",
                f"{base_score.n_minus_one_loss_n:.3g}",
                f"{candidate_score.n_minus_one_loss_n:.3g}",
            )
        )
    if candidate_score.manoeuvre_m_s is not None:
        rows.append(
            (
                "manoeuvre speed (m/s)",
                f"{base_score.manoeuvre_m_s or 0.0:.3g}",
                f"{candidate_score.manoeuvre_m_s:.3g}",
            )
        )
    rows.append(
        (
            "net buoyancy B − W (N)",
            f"{base.hydrostatics.net_buoyancy_n:+.3f}",
            f"{candidate.hydrostatics.net_buoyancy_n:+.3f}",
        )
    )
    head = (
        f"**Optimised layout** — {objective.kind} over {', '.join(objective.dofs)}; {result.generations} "
        f"generations, {result.evaluations} evaluations, {result.elapsed_s:.1f} s, seed {result.seed}, "
        f"on {md_text(result.evaluator)}"
        + (" · **stopped early**: the best found so far" if result.stopped else "")
    )
    # Capacities are (most negative, most positive) pure wrench per DoF; bold rows are the required DoF.
    table = ["| | open design | optimised |", "|---|---:|---:|"] + [
        f"| {a} | {b} | {c} |" for a, b, c in rows
    ]
    return head + "\n\n" + "\n".join(table)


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
                f"objective {result.best.score.value:.3g} {_unit(problem.objective)} "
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
