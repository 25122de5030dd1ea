"""The Optimise tab's form and its table: the controls (``build_optimize_panel``), reading them into a
layout problem and search settings (``read_request``, each bad field named), and the comparison of the layout
found with the open design (``comparison_markdown``, numbers from ``analyze`` and ``score_layout``).
"""

from __future__ import annotations

import math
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
)
from studio.optimize.objective import Score, score_layout
from studio.optimize.problem import DIRECTION_KINDS, OBJECTIVE_KINDS
from studio.optimize.search import manoeuvre_speed
from studio.physics.allocation import DOF_NAMES
from studio.ui.text import md_cell, md_text
from studio.vehicle.analysis import Analysis
from studio.vehicle.design import Design

__all__ = [
    "EVALUATE_HERE",
    "EVALUATE_LOCAL",
    "EVALUATE_SCHEDULER",
    "TABLE_HINT",
    "OptimizeControls",
    "OptimizeOutcome",
    "build_optimize_panel",
    "comparison_markdown",
    "design_score",
    "objective_unit",
    "read_request",
]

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


def objective_unit(objective: Objective) -> str:
    """The unit of ``objective``'s value: m/s for a simulated manoeuvre, else N."""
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
    unit = objective_unit(objective)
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
