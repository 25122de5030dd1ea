"""Search for the best thruster layout: differential evolution over the hull, then a local refinement.

The global search is scipy's differential evolution (Storn & Price 1997, *J. Global Optim.* 11) with a
fixed seed, its population evaluated as one batch per generation through a :class:`studio.parallel.Evaluator`
(serially or on a Dask cluster; the same numbers either way, since every candidate is scored on its own by
the same pure function). The best member is then refined by bounded Nelder–Mead (Gao & Han 2012's adaptive
coefficients) over the continuous parameters, integer choices (allowed axes) held. Constraints enter as
Deb's rule: an infeasible candidate's energy is a large constant plus its violation in metres, so any
feasible layout beats every infeasible one, and infeasible ones are ranked by how far they are out.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import differential_evolution, minimize

from studio.errors import DesignError
from studio.optimize.objective import Score, scaled_required_rows, score_layout
from studio.optimize.placement import (
    Placement,
    Slot,
    SurfaceMap,
    build_slots,
    decode,
    keep_out_clearance,
    violation,
)
from studio.optimize.problem import LayoutProblem, SearchSettings
from studio.parallel import SERIAL, Evaluator
from studio.physics.allocation import allocation_matrix
from studio.vehicle.catalog import CATALOG, curve_at, lookup, model_voltage, resolve
from studio.vehicle.design import Design, Thruster
from studio.vehicle.hull_model import HullModel
from studio.vehicle.jets import DEFAULT_PROPELLER_DIAMETER_M, JetReport, jets_of_layout

__all__ = [
    "ConstraintReport",
    "HistoryEntry",
    "LayoutCandidate",
    "OptimizationResult",
    "PreparedProblem",
    "optimize_layout",
    "prepare",
]

#: Energy of an infeasible candidate before its violation (m) is added; objective values are far smaller.
INFEASIBLE = 1.0e6


@dataclass(frozen=True, eq=False)
class PreparedProblem:
    """A problem bound to its design: everything a worker needs to score a parameter vector, picklable."""

    design: Design
    problem: LayoutProblem
    slots: tuple[Slot, ...]
    bounds: tuple[tuple[float, float], ...]
    integrality: np.ndarray
    surface: SurfaceMap
    fixed: tuple[Thruster, ...]
    templates: tuple[Thruster, ...]
    """Per group, the thruster whose limits, mass and volume the placed ones take."""
    fixed_positions_m: np.ndarray
    fixed_directions: np.ndarray
    f_min: np.ndarray
    f_max: np.ndarray
    reference_length_m: float
    drag_centres_m: np.ndarray
    hull: HullModel | None = None
    """For the jet check: every placed thruster's jets must meet neither the hull nor another thruster."""
    diameters_m: np.ndarray | None = None
    """Propeller diameters, fixed thrusters then placed (slot order)."""
    fixed_external: np.ndarray | None = None
    power: PowerSetup | None = None
    """What the ``power`` objective needs (None for the other objectives)."""

    @property
    def n_parameters(self) -> int:
        """Return the number of search parameters."""
        return len(self.bounds)

    def placement(self, x: np.ndarray) -> Placement:
        """Return the placed thrusters' poses for parameter vector ``x``."""
        return decode(x, self.problem, self.slots, self.surface)

    def layout_design(self, placement: Placement) -> Design:
        """Return the design with the fixed thrusters and ``placement``'s."""
        placed = tuple(
            dataclasses.replace(
                self.templates[g],
                name=name,
                position_m=tuple(float(v) for v in p),
                direction=tuple(float(v) for v in d),
            )
            for name, g, p, d in zip(
                placement.names, placement.groups, placement.positions_m, placement.directions
            )
        )
        return dataclasses.replace(self.design, thrusters=self.fixed + placed)

    def matrix(self, placement: Placement) -> np.ndarray:
        """Return the (6, N) allocation matrix of fixed then placed thrusters."""
        pos = np.vstack([self.fixed_positions_m, placement.positions_m])
        dirs = np.vstack([self.fixed_directions, placement.directions])
        return allocation_matrix(pos, dirs)

    def jets(self, placement: Placement) -> JetReport | None:
        """Return the jet report of fixed and placed thrusters together (None without a hull to cast on)."""
        if self.hull is None or self.diameters_m is None or self.fixed_external is None:
            return None
        pos = np.vstack([self.fixed_positions_m, placement.positions_m])
        dirs = np.vstack([self.fixed_directions, placement.directions])
        external = np.concatenate([self.fixed_external, np.ones(len(placement.names), dtype=bool)])
        names = tuple(t.name for t in self.fixed) + placement.names
        return jets_of_layout(self.hull, pos, dirs, self.diameters_m, external, names)

    def jet_violation(self, placement: Placement, jets: JetReport | None = None) -> float:
        """Return the obstruction (m) of the placed thrusters' jets that meet the hull.

        No placed thruster's jet (or intake) may meet the hull with a loss of ``NOTICE_LOSS`` or more
        within ``studio.vehicle.jets.JET_REACH_D`` propeller diameters; the fixed thrusters' own jets are the
        designer's business. A jet that reaches another thruster is not a violation: it is priced, the
        thruster in it scored with the share Dang & Laheij leave it (``score``).
        """
        jets = self.jets(placement) if jets is None else jets
        if jets is None:
            return 0.0
        placed = set(placement.names)
        return float(sum(h.violation_m for h in jets.hits if h.target == "hull" and h.thruster in placed))

    def violation(self, placement: Placement) -> float:
        """Return the total constraint violation (m): spacing, keep-outs, boxes, and jets."""
        return violation(placement, self.problem, self.fixed_positions_m) + self.jet_violation(placement)

    def score(self, x: np.ndarray, *, full: bool = True) -> tuple[Placement, float, Score | None]:
        """Return (placement, constraint violation m, score or None when infeasible) for ``x``.

        ``full=False`` computes only the terms the objective uses (see ``score_layout``). Jets: a layout whose
        placed thrusters' jets meet the hull is infeasible (``jet_violation``); the limits a feasible one is
        scored with are each thruster's share (``studio.vehicle.jets``) of its own, which prices a thruster
        standing in another's jet and the fixed thrusters' own obstructions.
        """
        placement = self.placement(x)
        v = violation(placement, self.problem, self.fixed_positions_m)
        if v > 0.0:
            return placement, v, None
        jets = self.jets(placement)
        v = self.jet_violation(placement, jets)
        if v > 0.0:
            return placement, v, None
        f_min, f_max = self.f_min, self.f_max
        if jets is not None:
            f_min, f_max = f_min * jets.reverse_ratio, f_max * jets.forward_ratio
        B = self.matrix(placement)
        score = score_layout(
            B,
            f_min,
            f_max,
            self.problem.objective,
            reference_length_m=self.reference_length_m,
            drag_centres_m=self.drag_centres_m,
            manoeuvre=lambda: manoeuvre_speed(self.layout_design(placement), self.problem.objective),
            power=lambda: self.station_keeping_power(placement),
            full=full,
        )
        return placement, 0.0, score

    def station_keeping_power(self, placement: Placement) -> tuple[float, bool, float]:
        """Return (W, held, shortfall) of holding station as the power objective states it.

        The layout's own analysis gives the wrench (its thrusters' masses and volumes move the CG and CB)
        and the limits after jets; ``studio.vehicle.performance`` prices it, as the power report does.
        """
        from studio.vehicle.analysis import analyze
        from studio.vehicle.performance import PowerLayout, steady_wrench

        if self.power is None:
            raise ValueError("this problem's objective is not 'power'")
        analysis = analyze(self.layout_design(placement))
        nu = self.power.relative_velocity
        held = PowerLayout.of(analysis).hold(steady_wrench(analysis, nu), nu)
        if held.total_power_w is None:
            raise ValueError("the power objective needs a thruster curve for every thruster")
        return float(held.total_power_w), held.held, held.shortfall


@dataclass(frozen=True, eq=False)
class PowerSetup:
    """The power objective's setting: the flow past the hull (a head-on current) to hold station in."""

    relative_velocity: np.ndarray


def energy(prepared: PreparedProblem, x: np.ndarray) -> float:
    """Return the value the search minimises: −objective when feasible, INFEASIBLE + violation otherwise."""
    _, v, score = prepared.score(x, full=False)
    if score is None:
        return INFEASIBLE + v
    return -score.value if math.isfinite(score.value) else INFEASIBLE


def manoeuvre_speed(design: Design, objective) -> float:
    """Return the slowest speed made good along the required translations at near-full thrust (m/s).

    For each required translation k the layout is commanded ``MANOEUVRE_THRUST_FRACTION`` of its capacity
    along +e_k for the objective's duration, from rest, with the attitude held by the studio's one
    controller (gain-scheduled over the speed, as ``auv-studio simulate --hold-attitude``), in the full
    6-DoF model: added mass, Coriolis, damping at
    the drag centres, restoring, the Munk moment, the design's current, thrust falling with the inflow. The speed made good is the
    earth-frame displacement along the start's axis over the duration, less the displacement off it — what
    offsets, coupling and lost attitude turn away.
    """
    from studio.optimize.objective import MANOEUVRE_THRUST_FRACTION
    from studio.sim.model import SimModel
    from studio.sim.simulate import simulate
    from studio.vehicle.analysis import analyze

    analysis = analyze(design)
    model = SimModel.from_analysis(analysis)
    speeds = []
    for k in (i for i in objective.dof_indices if i < 3):
        thrust = MANOEUVRE_THRUST_FRACTION * float(analysis.max_wrench[k, 1])
        if thrust <= 0.0:
            return 0.0
        wrench = [0.0] * 6
        wrench[k] = thrust
        run = simulate(
            analysis,
            duration_s=objective.manoeuvre_duration_s,
            wrench=wrench,
            hold_attitude=True,
            model=model,
        )
        if run.diverged:
            return 0.0
        d = np.array(run.position_m[-1]) - np.array(run.position_m[0])
        along = float(d[k])
        off = math.sqrt(max(float(d @ d) - along * along, 0.0))
        speeds.append((along - off) / objective.manoeuvre_duration_s)
    return float(min(speeds))


def _template(design: Design, problem: LayoutProblem, model: str | None) -> Thruster:
    name = model or problem.template
    if name is not None:
        m = lookup(name)
        return Thruster(
            name="template",
            position_m=(0.0, 0.0, 0.0),
            direction=(1.0, 0.0, 0.0),
            max_forward_n=m.max_forward_n,
            max_reverse_n=m.max_reverse_n,
            time_constant_s=m.time_constant_s,
            mass_kg=m.mass_kg,
            volume_m3=m.volume_m3,
            model=m.name,
        )
    replaced = [t for t in design.thrusters if t.name not in problem.fixed]
    if replaced:
        return dataclasses.replace(replaced[0], mount="external")
    return _template(design, problem, "T200-16V")


def _mirror_symmetric(hull: HullModel, surface: SurfaceMap) -> bool:
    """Return whether the mounting surface is its own mirror image in y (closed forms: centred at y = 0)."""
    if abs(surface.centre_m[1]) > 1e-9:
        return False
    if surface.exact:
        return True
    # A mesh is its own mirror image when every mirrored vertex is a vertex.
    from scipy.spatial import KDTree

    vertices = np.asarray(hull.mesh.vertices, dtype=float)
    gap, _ = KDTree(vertices).query(vertices * np.array([1.0, -1.0, 1.0]))
    return bool(gap.max() <= 1e-6 * float(hull.extents_m.max()))


def prepare(design: Design, problem: LayoutProblem) -> PreparedProblem:
    """Bind ``problem`` to ``design``; raise DesignError naming the field when they do not fit together."""
    from studio.vehicle.analysis import vehicle_hull

    names = design.thruster_names
    for i, n in enumerate(problem.fixed):
        if n not in names:
            raise DesignError(
                f"fixed[{i}]", f"names no thruster of the design: {n!r} (it has {', '.join(names)})"
            )
    fixed = tuple(t for t in design.thrusters if t.name in problem.fixed)
    templates = tuple(_template(design, problem, g.model) for g in problem.groups)
    carried = (
        sum(t.mass_kg for t in fixed)
        + sum(c.mass_kg for c in design.mass.components)
        + sum(templates[g].mass_kg * grp.count for g, grp in enumerate(problem.groups))
    )
    if carried > design.mass.mass_kg:
        raise DesignError(
            "groups",
            f"the placed thrusters, the fixed ones and the components weigh {carried:.3g} kg, "
            f"more than the vehicle's {design.mass.mass_kg:.3g} kg (mass.mass_kg)",
        )
    hull: HullModel = vehicle_hull(design)
    surface = SurfaceMap(hull, problem.offset_m, frame_m=problem.frame_m)
    for i, g in enumerate(problem.groups):
        if (g.symmetric or g.centreline) and not _mirror_symmetric(hull, surface):
            raise DesignError(
                f"groups[{i}].{'symmetric' if g.symmetric else 'centreline'}",
                "needs a hull (or frame) that is port/starboard symmetric about y = 0; this one is "
                f"centred at y = {surface.centre_m[1]:+.4f} m",
            )
    slots, bounds, integrality = build_slots(problem)
    group_of = [templates[s.group] for s in slots for _ in s.names]
    layout_thrusters = list(fixed) + group_of
    diameters = np.array(
        [
            t.propeller_diameter_m
            if t.propeller_diameter_m is not None
            else (
                CATALOG[t.model].propeller_diameter_m if t.model in CATALOG else DEFAULT_PROPELLER_DIAMETER_M
            )
            for t in layout_thrusters
        ]
    )
    f_min = np.array([-t.max_reverse_n for t in fixed] + [-t.max_reverse_n for t in group_of])
    f_max = np.array([t.max_forward_n for t in fixed] + [t.max_forward_n for t in group_of])
    length = design.analysis.reference_length_m or 0.5 * float(hull.extents_m.max())
    return PreparedProblem(
        design=design,
        problem=problem,
        slots=slots,
        bounds=tuple(bounds),
        integrality=integrality,
        surface=surface,
        fixed=fixed,
        templates=templates,
        fixed_positions_m=np.array([t.position_m for t in fixed], dtype=float).reshape(-1, 3),
        fixed_directions=np.array([t.direction for t in fixed], dtype=float).reshape(-1, 3),
        f_min=f_min,
        f_max=f_max,
        reference_length_m=length,
        drag_centres_m=np.array(hull.drag_centres_m),
        hull=hull,
        diameters_m=diameters,
        fixed_external=np.array([t.mount == "external" for t in fixed], dtype=bool),
        power=_power_setup(design, problem, layout_thrusters) if problem.objective.kind == "power" else None,
    )


def _power_setup(design: Design, problem: LayoutProblem, thrusters: list[Thruster]) -> PowerSetup:
    """Bind the power objective to the design, checking that every thruster has a curve to price."""
    supply = design.electrical.voltage_v
    for t in thrusters:
        entry = resolve(t.model, design.thruster_curves)
        if entry is None or entry.table is None:
            raise DesignError(
                "objective.kind",
                f"'power' needs every thruster's curve; {t.name!r} has no catalog model with one "
                f"(models with curves: {', '.join(sorted(m for m, e in CATALOG.items() if e.curve))})",
            )
        volts = model_voltage(entry, supply)
        if volts is not None:
            curve_at(entry, volts)  # in the table's range, or a DesignError now
    return PowerSetup(
        relative_velocity=np.array([problem.objective.power_current_m_s, 0.0, 0.0, 0.0, 0.0, 0.0])
    )


@dataclass(frozen=True)
class HistoryEntry:
    """The best objective after a step of the search."""

    phase: str
    """'global' (a generation of differential evolution) or 'local' (refinement)."""
    step: int
    evaluations: int
    best_value: float | None
    """Best feasible objective so far; None while no feasible layout has been found."""


@dataclass(frozen=True)
class ConstraintReport:
    """The constraints as measured on a result (violation 0 means every one holds)."""

    violation_m: float
    min_spacing_m: float | None
    """Smallest centre-to-centre distance involving a placed thruster; None with one thruster."""
    keep_out_clearance_m: float | None
    """Smallest distance from a placed thruster to a keep-out zone (+ outside); None without zones."""
    jet_violation_m: float = 0.0
    """The part of ``violation_m`` that is jets meeting the hull or a thruster (0: every jet is clear)."""


@dataclass(frozen=True)
class LayoutCandidate:
    """A layout found: its design, score and parameters."""

    design: Design
    score: Score
    parameters: tuple[float, ...]
    constraints: ConstraintReport


@dataclass(frozen=True)
class OptimizationResult:
    """What a search found and how it got there."""

    best: LayoutCandidate | None
    """None when no feasible layout was found."""
    others: tuple[LayoutCandidate, ...]
    """Next-best distinct feasible layouts from the final population, best first."""
    history: tuple[HistoryEntry, ...]
    evaluations: int
    generations: int
    stopped: bool
    """True when the caller stopped the search early (the best so far is reported)."""
    elapsed_s: float
    evaluator: str
    seed: int

    def to_dict(self) -> dict:
        """Return a JSON-ready summary (thruster poses, scores, history)."""

        def cand(c: LayoutCandidate) -> dict:
            return {
                "score": c.score.to_dict(),
                "constraints": dataclasses.asdict(c.constraints),
                "thrusters": [
                    {"name": t.name, "position_m": list(t.position_m), "direction": list(t.direction)}
                    for t in c.design.thrusters
                ],
            }

        return {
            "best": None if self.best is None else cand(self.best),
            "others": [cand(c) for c in self.others],
            "history": [dataclasses.asdict(h) for h in self.history],
            "evaluations": self.evaluations,
            "generations": self.generations,
            "stopped": self.stopped,
            "elapsed_s": self.elapsed_s,
            "evaluator": self.evaluator,
            "seed": self.seed,
        }


def measure_constraints(prepared: PreparedProblem, placement: Placement) -> ConstraintReport:
    """Measure spacing, keep-out clearance and total violation of ``placement``."""
    p = placement.positions_m
    allp = np.vstack([p, prepared.fixed_positions_m])
    spacing = None
    if len(allp) > 1:
        d = np.linalg.norm(p[:, None, :] - allp[None, :, :], axis=2)
        d[np.arange(len(p)), np.arange(len(p))] = np.inf
        spacing = float(d.min())
    clearance = min(
        (float(keep_out_clearance(zone, p).min()) for zone in prepared.problem.keep_out), default=None
    )
    return ConstraintReport(
        prepared.violation(placement), spacing, clearance, prepared.jet_violation(placement)
    )


class _Stop(Exception):
    """The caller asked the search to stop."""


class _Budget(Exception):
    """The refinement used its evaluations."""


class _Tracker:
    """Counts evaluations and keeps the best feasible point, in the calling process."""

    def __init__(self) -> None:
        self.evaluations = 0
        self.best_energy = math.inf
        self.best_x: np.ndarray | None = None

    def record(self, xs: np.ndarray, energies: np.ndarray) -> None:
        self.evaluations += len(energies)
        i = int(np.argmin(energies))
        if energies[i] < self.best_energy:
            self.best_energy = float(energies[i])
            self.best_x = np.array(xs[i])

    @property
    def best_value(self) -> float | None:
        return -self.best_energy if self.best_energy < INFEASIBLE else None


def optimize_layout(
    design: Design,
    problem: LayoutProblem,
    settings: SearchSettings | None = None,
    *,
    evaluator: Evaluator | None = None,
    progress: Callable[[HistoryEntry, int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    prepared: PreparedProblem | None = None,
) -> OptimizationResult:
    """Find the layout of ``problem``'s thrusters on ``design``'s hull that maximises its objective.

    Parameters
    ----------
    design : Design
        The vehicle: hull, mass, water, and the thrusters named ``fixed`` (the others are replaced).
    problem : LayoutProblem
        Thrusters to place, constraints, objective.
    settings : SearchSettings
        Seed and effort; the same seed gives the same result on any evaluator.
    evaluator : Evaluator or None
        Where populations are scored; None = serially in this process.
    progress : callable(HistoryEntry, total_generations) or None
        Called after every generation and every few dozen refinement steps.
    should_stop : callable() -> bool or None
        Polled between steps; True ends the search with the best layout so far.
    prepared : PreparedProblem or None
        ``prepare(design, problem)``, when the caller has already built it to check the problem (a mesh
        hull's surface grid is then cast once, not twice).
    """
    settings = settings or SearchSettings()
    if prepared is None:
        prepared = prepare(design, problem)
    elif prepared.design is not design or prepared.problem is not problem:
        raise ValueError("prepared must be prepare(design, problem) of this design and problem")
    evaluator = evaluator or Evaluator(SERIAL)
    start = time.perf_counter()
    tracker = _Tracker()
    history: list[HistoryEntry] = []
    stopped = False
    generation = 0

    def report(entry: HistoryEntry) -> None:
        history.append(entry)
        if progress is not None:
            progress(entry, settings.max_generations)

    def batch(X: np.ndarray) -> np.ndarray:
        xs = np.asarray(X, dtype=float).T
        energies = np.array(evaluator.map(energy, prepared, list(xs)), dtype=float)
        tracker.record(xs, energies)
        return energies

    def after_generation(intermediate_result) -> bool:
        nonlocal generation, stopped
        generation += 1
        report(HistoryEntry("global", generation, tracker.evaluations, tracker.best_value))
        if should_stop is not None and should_stop():
            stopped = True
            return True
        # Converged: scipy's own test (spread ≤ tol × |mean|) is made here, and only on an all-feasible
        # population — an infeasible one has energies ~INFEASIBLE, whose relative spread is tiny however
        # far apart its violations are, and scipy would stop the search before anything feasible was found.
        energies = np.asarray(intermediate_result.population_energies)
        feasible = bool((energies < INFEASIBLE).all())
        return feasible and float(np.std(energies)) <= settings.tolerance * abs(float(np.mean(energies)))

    de = differential_evolution(
        batch,
        prepared.bounds,
        strategy="best1bin",
        maxiter=settings.max_generations,
        popsize=settings.population,
        tol=0.0,
        atol=0,
        mutation=(0.5, 1.0),
        recombination=0.7,
        rng=settings.seed,
        callback=after_generation,
        polish=False,
        init="latinhypercube",
        updating="deferred",
        vectorized=True,
        integrality=prepared.integrality if prepared.integrality.any() else None,
    )
    population = np.array(de.population)
    population_energies = np.array(de.population_energies)

    if not stopped and settings.local_max_evaluations > 0 and tracker.best_x is not None:
        starts = [
            x
            for _, x in _distinct(
                prepared,
                [(float(e), p) for e, p in zip(population_energies, population)],
                settings.local_starts,
            )
        ]
        stopped = _refine(prepared, tracker, settings, report, should_stop, starts)

    candidates = _distinct_best(prepared, tracker, population, population_energies, settings.keep_best)
    return OptimizationResult(
        best=candidates[0] if candidates else None,
        others=tuple(candidates[1:]),
        history=tuple(history),
        evaluations=tracker.evaluations,
        generations=generation,
        stopped=stopped,
        elapsed_s=time.perf_counter() - start,
        evaluator=evaluator.description,
        seed=settings.seed,
    )


def d_optimal_energy(prepared: PreparedProblem, x: np.ndarray) -> float:
    """Return −log det(M Mᵀ) of the scaled required rows (+ a steep penalty on violation): σ_min's smooth stand-in.

    With the column norms bounded by the hull (|d| = 1, |r × d| ≤ |r|), the trace of M Mᵀ is bounded, and
    the determinant is largest when the singular values are equal — where σ_min is largest too (the
    D-optimal design criterion; Pukelsheim 2006, *Optimal Design of Experiments*, §6). Unlike σ_min it is
    smooth, so a quasi-Newton step can climb it.
    """
    placement = prepared.placement(x)
    v = prepared.violation(placement)
    M = scaled_required_rows(
        prepared.matrix(placement),
        prepared.f_min,
        prepared.f_max,
        prepared.problem.objective,
        prepared.reference_length_m,
    )
    sign, logdet = np.linalg.slogdet(M @ M.T)
    base = -logdet if sign > 0 else 1.0e3
    return float(base + 1.0e3 * v)


#: Sharpness of the soft-min that stands in for the worst capacity in the refinement (relative to its value).
SOFT_BETA = 30.0


def soft_capacity_energy(prepared: PreparedProblem, x: np.ndarray) -> float:
    """Return −(objective with the worst capacity replaced by its soft-min) + a steep penalty on violation.

    The capacity and mix objectives are minima over facets and axes, flat or kinked almost everywhere for
    Nelder–Mead; their smooth stand-in (``studio.optimize.objective.soft_capacity``) lets L-BFGS-B climb
    first. On the sphere with six thrusters (three seeds) this took the capacity found from 59–77 N to 72–90 N,
    and on the oval with eight from 77–81 N to 88–90 N.
    """
    placement = prepared.placement(x)
    v = prepared.violation(placement)
    score = score_layout(
        prepared.matrix(placement),
        prepared.f_min,
        prepared.f_max,
        prepared.problem.objective,
        reference_length_m=prepared.reference_length_m,
        drag_centres_m=prepared.drag_centres_m,
        full=False,
        soft_beta=SOFT_BETA,
    )
    return float(-score.value + 1.0e3 * v)


_SURROGATES = {"sigma-min": d_optimal_energy, "capacity": soft_capacity_energy, "mix": soft_capacity_energy}


def _counted(
    stand_in: Callable[[PreparedProblem, np.ndarray], float],
    prepared: PreparedProblem,
    full_x: Callable[[np.ndarray], np.ndarray],
    tick: Callable[[], None],
) -> Callable[[np.ndarray], float]:
    """Return the smooth stand-in energy over the free parameters, counting each evaluation."""

    def surrogate(xc: np.ndarray) -> float:
        tick()
        return stand_in(prepared, full_x(xc))

    return surrogate


def _refine(
    prepared: PreparedProblem,
    tracker: _Tracker,
    settings: SearchSettings,
    report,
    should_stop,
    starts: list[np.ndarray],
) -> bool:
    """Refine from each start over the continuous parameters (integers held); return True if stopped.

    The budget is shared evenly between the starts (the best distinct members of the final population).
    The objective's smooth stand-in is climbed first with L-BFGS-B — the D-optimal log det for σ_min, the
    soft-min of the capacities for capacity and mix (the manoeuvre score has none) — then bounded
    Nelder–Mead polishes the true objective, restarted from its own result while that still gains.
    """
    free = ~prepared.integrality
    if not free.any() or not starts:
        return False
    bounds = [b for b, f in zip(prepared.bounds, free) if f]
    lows, highs = [b[0] for b in bounds], [b[1] for b in bounds]
    share = settings.local_max_evaluations // len(starts)
    step = 0
    limit = 0
    x_full = np.array(starts[0])

    def full_x(xc: np.ndarray) -> np.ndarray:
        x = x_full.copy()
        x[free] = np.clip(xc, lows, highs)
        return x

    def tick() -> None:
        nonlocal step
        step += 1
        if step % 50 == 0:
            report(HistoryEntry("local", step, tracker.evaluations, tracker.best_value))
            if should_stop is not None and should_stop():
                raise _Stop
        if step >= limit:
            raise _Budget

    def f(xc: np.ndarray) -> float:
        x = full_x(xc)
        e = energy(prepared, x)
        tracker.record(x[None, :], np.array([e]))
        tick()
        return e

    stand_in = _SURROGATES.get(prepared.problem.objective.kind)
    surrogate = None if stand_in is None else _counted(stand_in, prepared, full_x, tick)

    try:
        for start in starts:
            limit = step + share
            x_full = np.array(start)
            best_here = energy(prepared, x_full)
            try:
                if surrogate is not None:
                    smooth = minimize(
                        surrogate,
                        x_full[free],
                        method="L-BFGS-B",
                        bounds=bounds,
                        options={"maxfun": share // 2},
                    )
                    e = f(smooth.x)
                    if e < best_here:
                        x_full, best_here = full_x(smooth.x), e
                for _ in range(4):
                    res = minimize(
                        f,
                        x_full[free],
                        method="Nelder-Mead",
                        bounds=bounds,
                        options={"maxfev": share, "xatol": 1e-8, "fatol": 1e-10, "adaptive": True},
                    )
                    if not res.fun < best_here - 1e-9 * abs(best_here):
                        break
                    x_full, best_here = full_x(res.x), float(res.fun)
            except _Budget:
                continue
    except _Stop:
        report(HistoryEntry("local", step, tracker.evaluations, tracker.best_value))
        return True
    report(HistoryEntry("local", step, tracker.evaluations, tracker.best_value))
    return False


def _distinct(
    prepared: PreparedProblem, points: list[tuple[float, np.ndarray]], keep: int
) -> list[tuple[float, np.ndarray]]:
    """Return up to ``keep`` feasible (energy, x) points, best first, no two with (nearly) the same parameters."""
    span = np.array([hi - lo for lo, hi in prepared.bounds])
    span[span <= 0.0] = (
        1.0  # a parameter with one allowed value (a single axis) tells layouts apart by nothing
    )
    chosen: list[tuple[float, np.ndarray]] = []
    for e, p in sorted(points, key=lambda item: item[0]):
        if e >= INFEASIBLE or len(chosen) >= keep:
            break
        if all(np.max(np.abs(p - q) / span) >= 1e-3 for _, q in chosen):
            chosen.append((e, np.array(p)))
    return chosen


def _distinct_best(
    prepared: PreparedProblem, tracker: _Tracker, population: np.ndarray, energies: np.ndarray, keep: int
) -> list[LayoutCandidate]:
    """Return up to ``keep`` feasible layouts, best first, no two with (nearly) the same parameters."""
    points = [(tracker.best_energy, tracker.best_x)] if tracker.best_x is not None else []
    chosen = _distinct(prepared, points + [(float(e), p) for e, p in zip(energies, population)], keep)
    out = []
    for _, p in chosen:
        placement, _, score = prepared.score(p)
        if score is None:
            raise RuntimeError("a layout chosen as feasible scored infeasible; its energy and score disagree")
        out.append(
            LayoutCandidate(
                prepared.layout_design(placement),
                score,
                tuple(float(v) for v in p),
                measure_constraints(prepared, placement),
            )
        )
    return out
