"""The analysis of a design: every number the studio shows about a layout, in one call.

``analyze(design)`` combines the hull-only model (cached per hull) with what depends on mass and
thrusters: buoyancy and trim, added mass and damping (computed or overridden), the allocation matrix
and its rank and conditioning, the wrench envelope, the N−1 check and the centre-of-thrust versus
centre-of-drag alignment. It runs on every drag in the browser, so it stays within a millisecond or
two (see ``benchmarks/analysis.py``).

What a drag does not change is not computed again, and reuse is by content, never by identity: the hull
model per hull and water, the default lift/drag table per hull and damping (``HullModel.default_lift_drag``),
the jet casts per thruster pose (``studio.vehicle.jets``), the SVD of the scaled
B (``studio.physics.envelope.scaled_svd``, shared by the allocation report, the envelope and N−1) and,
per B and thrust limits, the allocation report, envelope, N−1 check, alignment and drawn hulls. A drag's
release, an undo, a redo, a new tab or a moved component (B unchanged) therefore costs a fraction of a
full analysis, with the same numbers (``tests/test_incremental_analysis.py``); ``clear_caches`` forgets
all of it.

What a drag does compute is computed once: the thrust block checks its inputs once and shares the scaled B's
SVD, rank and span (``studio.physics.envelope.scaled_b``) and the capacities' zero scale between the
allocation report, the envelope and the N−1 check, and a bound on B's condition number spares the
alignment's eigenvalues; findings are kept by their values. Each shortcut keeps the arithmetic of what it
replaces, so the numbers are the same bits (``tests/test_analysis_bits.py``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.findings import Finding
from studio.physics import damping
from studio.physics.added_mass import ADDED_MASS_NAMES
from studio.physics.alignment import AxisAlignment, thrust_drag_alignment
from studio.physics.allocation import (
    DOF_NAMES,
    AllocationReport,
    LossTable,
    allocation_matrix,
    allocation_unchecked,
    losses_unchecked,
)
from studio.physics.envelope import (
    WrenchEnvelope,
    capacity_zero_scale,
    check_allocation_matrix,
    check_reference_length,
    check_thrust_bounds,
    clear_svd_memo,
    envelope_unchecked,
    scaled_b,
)
from studio.physics.hydrostatics import Hydrostatics, absolute_pressure_pa, hydrostatics, volumetric_reynolds
from studio.physics.memo import ContentMemo, array_key
from studio.physics.open_loop import PLANES, LinearPlanes, PlaneReport, plane_report
from studio.physics.rigid_body import rigid_body_mass_matrix
from studio.physics.zonotope3 import Polytope3, force_torque_hulls
from studio.vehicle import catalog, components
from studio.vehicle.design import Design, LiftDragTable, helmbold_lift_slope
from studio.vehicle.hull_model import (
    GIVEN,
    AddedMassSource,
    HullModel,
    clear_lift_drag_memo,
    hull_model,
    transform_to_origin,
)
from studio.vehicle.jets import JetReport, jets_of_layout, propeller_diameters
from studio.vehicle.jets import clear_cache as clear_jet_cache

if TYPE_CHECKING:
    from studio.vehicle.performance import Performance

__all__ = ["Analysis", "MassAnalysis", "OpenLoopStability", "analyze", "clear_caches", "vehicle_hull"]

TRANSLATION_NAMES = DOF_NAMES[:3]
#: Net buoyancy within this fraction of the weight counts as neutral.
NEUTRAL_TOLERANCE = 0.01
#: A thrust line farther than this from the drag line is flagged (m).
OFFSET_WARNING_M = 0.005
CONDITION_WARNING = 100.0
#: The rank tolerance of the allocation report, the envelope and the N−1 check (their default rel_tol).
RANK_TOL = 1e-9
#: A catalog thruster whose limits differ from its curve at the design's voltage by more than this is flagged.
CURVE_LIMIT_TOLERANCE = 0.005
_EYE3 = np.eye(3)
_EYE3.setflags(write=False)
#: Aspect ratio of the tail fin the open-loop report sizes when the design has none in that plane.
SIZING_FIN_ASPECT_RATIO = 2.0


@dataclass(frozen=True, eq=False)
class OpenLoopStability:
    """Open-loop stability of straight motion (``studio.physics.open_loop``): the linearised planes of
    this design (fins, lift at its centre of pressure, measured Munk coefficients included) and, per
    plane, the speed up to which it is stable and the tail fin that would make it stable at the sizing
    speed."""

    planes: LinearPlanes
    pitch: PlaneReport
    yaw: PlaneReport

    def describe(self) -> list[str]:
        """One sentence per plane."""
        return [self.pitch.describe(), self.yaw.describe()]


@dataclass(frozen=True)
class MassAnalysis:
    """Mass, CG and inertia as used by the model, with where each came from."""

    mass_kg: float
    centre_of_gravity_m: np.ndarray
    inertia_cg_kg_m2: np.ndarray
    cg_computed: bool
    inertia_computed: bool
    rigid_body_mass_matrix: np.ndarray
    """(6, 6) M_RB about the body origin."""


@dataclass(frozen=True)
class Analysis:
    """Everything the studio reports about one design. SI units, body frame; see field docs."""

    design: Design
    hull: HullModel
    mass: MassAnalysis
    displaced_volume_m3: float
    """Hull plus thruster bodies."""
    centre_of_buoyancy_m: np.ndarray
    hydrostatics: Hydrostatics
    added_mass: np.ndarray
    """(6, 6) about the body origin."""
    added_mass_source: tuple[AddedMassSource, ...]
    """Per diagonal term (X_udot … N_rdot): given in the design, or the hull's method (Lamb, BEM, table,
    estimate)."""
    linear_damping: np.ndarray
    """(6,) X_u … N_r (≤ 0)."""
    quadratic_damping: np.ndarray
    """(6,) X_u|u| … N_r|r| (≤ 0)."""
    damping_source: tuple[tuple[str, str], ...]
    """Per coefficient (name, 'given' | 'estimate')."""
    lift_drag: LiftDragTable
    """The design's C_L/C_D table, or (not given) the coefficients the damping model itself produces."""
    lift_drag_given: bool
    stall_angle_deg: float | None
    reynolds_volumetric: dict[float, float]
    """Speed (m/s) → Re_V = U·V^(1/3)/ν on the hull's volume, as the paper's CFD of the bare hull."""
    pressure_at_max_depth_pa: float
    reference_length_m: float
    allocation_matrix: np.ndarray
    allocation: AllocationReport
    thrust_min_n: np.ndarray
    thrust_max_n: np.ndarray
    envelope: WrenchEnvelope
    n_minus_one: tuple
    alignment: tuple[AxisAlignment, AxisAlignment, AxisAlignment]
    warnings: tuple[Finding, ...]
    jets: JetReport
    """Jets and intakes against the hull and the other thrusters; ``thrust_min_n``/``thrust_max_n`` are the
    design's limits times its shares (``studio.vehicle.jets``)."""
    bollard_thrust_min_n: np.ndarray
    """The design's own limits, before jet obstruction."""
    bollard_thrust_max_n: np.ndarray

    @functools.cached_property
    def performance(self) -> Performance:
        """Return the power and endurance report (computed on first use: ``studio.vehicle.performance``)."""
        from studio.vehicle.performance import performance

        return performance(self)

    @functools.cached_property
    def open_loop_planes(self) -> LinearPlanes:
        """The linearised pitch and yaw planes of straight motion (``studio.physics.open_loop``), fins,
        the lift's centre of pressure and measured Munk coefficients included; the simulator's model
        reads its fin and lift numbers from here, so the two cannot disagree."""
        return _open_loop_planes(self)

    @functools.cached_property
    def open_loop(self) -> OpenLoopStability:
        """Open-loop pitch and yaw stability and the fin that would fix them (see OpenLoopStability).
        Computed on first use (about 2 ms), not on every drag."""
        return _open_loop(self)

    @property
    def max_wrench(self) -> np.ndarray:
        """(6, 2): per axis the most negative and most positive pure force/torque (N, N·m)."""
        return self.envelope.max_wrench

    def force_torque_hulls(self):
        """Return the 3-D force and torque envelopes for drawing (computed on demand, once per content of B
        and the limits: every tab's redraw of a layout, an undo or a redo asks for the same ones)."""
        return _drawn_hulls(self.allocation_matrix, self.thrust_min_n, self.thrust_max_n)

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict of the analysis (``auv-studio analyze --json``)."""
        return _to_dict(self)


def vehicle_hull(design: Design) -> HullModel:
    """Return the cached hull model of ``design`` in its water."""
    w = design.water
    return hull_model(design.hull, w.density_kg_m3, w.kinematic_viscosity_m2_s)


def _mass(design: Design, hull: HullModel) -> MassAnalysis:
    spec = design.mass
    points = components.mass_points(design)
    m_pts, r_pts = points.mass_kg, points.position_m
    hull_mass = spec.mass_kg - float(m_pts.sum())
    dist_cg = (hull_mass * hull.centroid_m + m_pts @ r_pts) / spec.mass_kg
    cg = dist_cg if spec.centre_of_gravity_m is None else np.asarray(spec.centre_of_gravity_m, dtype=float)
    if spec.inertia_kg_m2 is None:
        # Uniform solid hull plus point masses, each moved to the CG by the parallel-axis theorem.
        d_hull = hull.centroid_m - cg
        # np.outer(a, b) is a[:, None] * b[None, :]: written out, without its call.
        inertia = hull_mass * hull.unit_inertia_m2 + hull_mass * (
            (d_hull @ d_hull) * _EYE3 - d_hull[:, None] * d_hull
        )
        d = r_pts - cg
        inertia = inertia + float(m_pts @ np.einsum("ki,ki->k", d, d)) * _EYE3 - (d.T * m_pts) @ d
        inertia = inertia + points.own_inertia_kg_m2  # box and cylinder components about their centres
    else:
        inertia = np.asarray(spec.inertia_kg_m2, dtype=float)
    return MassAnalysis(
        mass_kg=spec.mass_kg,
        centre_of_gravity_m=cg,
        inertia_cg_kg_m2=inertia,
        cg_computed=spec.centre_of_gravity_m is None,
        inertia_computed=spec.inertia_kg_m2 is None,
        rigid_body_mass_matrix=rigid_body_mass_matrix(spec.mass_kg, cg, inertia),
    )


def _added_mass(design: Design, hull: HullModel) -> tuple[np.ndarray, tuple[AddedMassSource, ...]]:
    """Added mass about the body origin. Given coefficients refer to the hull's centroid (where the
    diagonal form holds) and replace the computed ones there, before the move to the origin — so the
    coupling terms of an offset hull follow the given values and M_A stays positive definite."""
    given = design.hydrodynamics.added_mass
    if not given:
        return np.array(hull.added_mass), (hull.added_mass_source,) * 6
    a = np.array(hull.added_mass_centre)
    source = []
    for i, name in enumerate(ADDED_MASS_NAMES):
        if name in given:
            a[i, i] = -given[name]
            source.append(GIVEN)
        else:
            source.append(hull.added_mass_source)
    return transform_to_origin(a, hull.centroid_m), tuple(source)


def _added_mass_findings(sources: tuple[AddedMassSource, ...]) -> list[Finding]:
    """One finding when any coefficient the model uses is an estimate, saying how far off and what to do."""
    names = [name for name, src in zip(ADDED_MASS_NAMES, sources) if src.kind == "estimate"]
    if not names:
        return []
    src = next(src for src in sources if src.kind == "estimate")
    return [
        Finding(
            "added-mass-estimate",
            "warning",
            f"added mass {', '.join(names)} is an estimate: {src.text}",
            {"estimated_terms": float(len(names))},
        )
    ]


def _damping(design: Design, hull: HullModel, inertia_diag: np.ndarray):
    hd = design.hydrodynamics
    linear = damping.linear_damping_from_time_constants(inertia_diag)
    quadratic = np.array(hull.quadratic_damping)
    source = []
    for values, names, given in (
        (linear, damping.LINEAR_DAMPING_NAMES, hd.linear_damping),
        (quadratic, damping.QUADRATIC_DAMPING_NAMES, hd.quadratic_damping),
    ):
        for i, name in enumerate(names):
            if name in given:
                values[i] = given[name]
            source.append((name, "given" if name in given else "estimate"))
    cd = design.stability.surge_drag_coefficient
    if cd is not None:
        # A user C_D on the frontal area replaces the smooth bare-hull estimate (Fossen 2021, Eq. 6.78).
        quadratic[0] = -0.5 * design.water.density_kg_m3 * cd * float(hull.projected_areas_m2[0])
        source[len(damping.LINEAR_DAMPING_NAMES)] = ("X_u|u|", f"C_D {cd:g} given")
    return linear, quadratic, tuple(source)


def _warnings(
    a_mass: MassAnalysis,
    hs: Hydrostatics,
    alloc: AllocationReport,
    alignment: tuple[AxisAlignment, ...],
    losses: tuple,
    added_source: tuple[AddedMassSource, ...],
) -> tuple[Finding, ...]:
    # Each finding is made by a builder kept by its values (``_kept_by_value``, which keeps 1 and 1.0, and 0.0
    # and -0.0, apart): a finding is immutable, and during a drag most of them repeat value for value.
    out: list[Finding] = _added_mass_findings(added_source)
    if abs(hs.net_buoyancy_n) > NEUTRAL_TOLERANCE * hs.weight_n:
        out.append(
            _not_neutral_finding(
                hs.net_buoyancy_n, hs.ballast_for_neutral_kg, hs.volume_change_for_neutral_m3
            )
        )
    if not hs.statically_stable:
        out.append(_cg_not_below_cb_finding(hs.metacentric_height_m))
    if alloc.rank < 6:  # a full-rank layout loses no direction (``lost_directions`` is empty)
        out.extend(alloc.findings())
    if alloc.rank == 6 and alloc.condition_number > CONDITION_WARNING:
        out.append(_ill_conditioned_finding(alloc.condition_number))
    for al in alignment:
        if not al.attainable:
            continue
        parasitic = al.parasitic_moment_nm_per_n
        if (
            al.offset_distance_m is not None
            and parasitic is not None
            and al.offset_distance_m > OFFSET_WARNING_M
        ):
            # np.linalg.norm's own arithmetic for a vector, without its checks.
            moment = math.sqrt(float(parasitic.dot(parasitic)))
            out.append(_off_drag_line_finding(TRANSLATION_NAMES[al.axis], al.offset_distance_m, moment))
    for loss in losses:
        if loss.lost_dofs:
            out.append(_single_point_finding(loss.name, loss.lost_dofs))
        elif loss.worst_capacity_ratio == 1.0:
            out.append(_adds_nothing_finding(loss.name))
    return tuple(out)


#: Findings kept per builder (by their values).
_FINDING_CACHE = 256


def _value_key(value: object) -> tuple:
    """A key that tells apart the values whose text may differ: a float by its bits (``float.hex``: 0.0 and
    −0.0, equal and hashing alike, print as "0" and "-0"), anything else by its type and value (1 and 1.0)."""
    if isinstance(value, float):
        return ("float", float(value).hex())
    return ("value", type(value), value)


def _key_value(key: tuple) -> object:
    return float.fromhex(key[1]) if key[0] == "float" else key[2]


def _kept_by_value(build: Callable[..., Finding]) -> Callable[..., Finding]:
    """``build`` kept by the values of its arguments (``_value_key``), at most ``_FINDING_CACHE`` of them: a
    finding is immutable, and during a drag most findings repeat value for value. The result has
    ``cache_clear`` and ``__wrapped__`` (the builder itself), as ``functools.lru_cache``'s does."""

    @functools.lru_cache(maxsize=_FINDING_CACHE)
    def from_key(key: tuple) -> Finding:
        return build(*map(_key_value, key))

    @functools.wraps(build)
    def kept(*args: object) -> Finding:
        return from_key(tuple(map(_value_key, args)))

    kept.cache_clear = from_key.cache_clear  # type: ignore[attr-defined]
    return kept


@_kept_by_value
def _not_neutral_finding(net_buoyancy_n: float, ballast_kg: float, volume_change_m3: float) -> Finding:
    word = "floats up" if net_buoyancy_n > 0 else "sinks"
    fix = (
        f"add {ballast_kg:.3g} kg of ballast"
        if net_buoyancy_n > 0
        else f"add {volume_change_m3 * 1e3:.3g} L of foam"
    )
    return Finding(
        "not-neutral",
        "warning",
        f"not neutrally buoyant: net buoyancy {net_buoyancy_n:+.3g} N, the vehicle {word}; {fix}",
        {
            "net_buoyancy_n": net_buoyancy_n,
            "ballast_for_neutral_kg": ballast_kg,
            "volume_change_for_neutral_m3": volume_change_m3,
        },
    )


@_kept_by_value
def _cg_not_below_cb_finding(bg_m: float) -> Finding:
    return Finding(
        "cg-not-below-cb",
        "warning",
        f"CG is not below CB (BG = {bg_m * 1e3:.3g} mm): roll and pitch have no restoring moment",
        {"bg_m": bg_m},
    )


@_kept_by_value
def _ill_conditioned_finding(condition_number: float) -> Finding:
    return Finding(
        "ill-conditioned",
        "warning",
        f"allocation is ill-conditioned (condition number {condition_number:.3g})",
        {"condition_number": condition_number},
    )


@_kept_by_value
def _off_drag_line_finding(name: str, offset_m: float, moment: float) -> Finding:
    return Finding(
        "thrust-off-drag-line",
        "warning",
        f"{name} thrust acts {offset_m * 1e3:.3g} mm off the centre of drag: "
        f"{moment:.3g} N·m of parasitic moment per N of drag",
        {"offset_m": offset_m, "parasitic_moment_nm_per_n": moment},
        subject=name,
    )


@_kept_by_value
def _single_point_finding(name: str, lost_dofs: tuple[str, ...]) -> Finding:
    return Finding(
        "single-point-of-failure",
        "warning",
        f"losing thruster {name!r} loses {', '.join(lost_dofs)}",
        subject=name,
    )


@_kept_by_value
def _adds_nothing_finding(name: str) -> Finding:
    return Finding(
        "thruster-adds-nothing",
        "info",
        f"thruster {name!r} adds nothing: removing it loses no capacity",
        {"worst_capacity_ratio": 1.0},
        subject=name,
    )


_FINDING_BUILDERS = (
    _not_neutral_finding,
    _cg_not_below_cb_finding,
    _ill_conditioned_finding,
    _off_drag_line_finding,
    _single_point_finding,
    _adds_nothing_finding,
)


def _voltage_findings(design: Design) -> list[Finding]:
    """Flag catalog thrusters whose limits are not their curve's at the voltage they run at."""
    out = []
    supply = design.electrical.voltage_v
    for t in design.thrusters:
        entry = catalog.resolve(t.model, design.thruster_curves)
        if entry is None or entry.table is None:
            continue
        volts = catalog.model_voltage(entry, supply)
        if entry.pinned_voltage and supply is not None and supply != entry.voltage_v:
            out.append(
                Finding(
                    "thruster-off-its-voltage",
                    "warning",
                    f"thruster {t.name!r} is a {entry.name}, rated at {entry.voltage_v:g} V, but the design's supply is "
                    f"{supply:g} V: its limits and power are taken at {entry.voltage_v:g} V; model "
                    f"{entry.name.split('-')[0]!r} follows the supply",
                    {"rated_voltage_v": float(entry.voltage_v or 0.0), "supply_voltage_v": supply},
                    subject=t.name,
                )
            )
            continue
        if volts is None:
            continue
        try:
            curve = catalog.curve_at(entry, volts)
        except ValueError:
            continue
        off = max(
            abs(t.max_forward_n - curve.max_forward_n) / curve.max_forward_n,
            abs(t.max_reverse_n - curve.max_reverse_n) / curve.max_reverse_n,
        )
        if off > CURVE_LIMIT_TOLERANCE:
            out.append(
                Finding(
                    "thruster-off-its-voltage",
                    "info",
                    f"thruster {t.name!r} ({entry.name}) has limits {t.max_forward_n:.3g}/{t.max_reverse_n:.3g} N, "
                    f"its curve at {volts:g} V gives {curve.max_forward_n:.3g}/{curve.max_reverse_n:.3g} N",
                    {"voltage_v": volts, "curve_max_forward_n": curve.max_forward_n},
                    subject=t.name,
                )
            )
    return out


def _table_slope(table: LiftDragTable) -> float:
    """C_L'(0) (1/rad) of a lift table as the simulator interpolates it (its first segment)."""
    if table.alpha_deg[0] != 0.0:
        return 0.0
    return (table.lift_coefficient[1] - table.lift_coefficient[0]) / math.radians(
        table.alpha_deg[1] - table.alpha_deg[0]
    )


def _open_loop_planes(a: Analysis) -> LinearPlanes:
    design, hull, hs = a.design, a.hull, a.hydrostatics
    st = design.stability
    rho = design.water.density_kg_m3
    given = design.hydrodynamics.lift_drag
    table_area = (given.reference_area_m2 or hull.reference_area_m2) if given is not None else 0.0
    added = a.added_mass
    munk = np.zeros(2)
    if st.munk is not None:
        # Only the difference to M_A's coefficients is added in the model (studio.sim.dynamics).
        if st.munk.m_uwa_kg is not None:
            munk[0] = st.munk.m_uwa_kg - (added[2, 2] - added[0, 0])
        if st.munk.n_uva_kg is not None:
            munk[1] = st.munk.n_uva_kg - (added[0, 0] - added[1, 1])
    fins = st.fins
    return LinearPlanes(
        mass_matrix=a.mass.rigid_body_mass_matrix + added,
        added_mass=np.asarray(added, dtype=float),
        d_lin=-a.linear_damping,
        d_quad=-a.quadratic_damping,
        d_fade_s_m=st.linear_damping_fade_s_m,
        drag_centres_m=np.asarray(hull.drag_centres_m, dtype=float),
        weight_n=hs.weight_n,
        buoyancy_n=hs.buoyancy_n,
        r_g_m=np.asarray(a.mass.centre_of_gravity_m, dtype=float),
        r_b_m=np.asarray(a.centre_of_buoyancy_m, dtype=float),
        half_rho_area_kg_m=0.5 * rho * table_area,
        lift_slope_per_rad=_table_slope(a.lift_drag) if given is not None else 0.0,
        lift_both_planes=st.lift_both_planes,
        lift_centre_m=np.asarray(
            st.lift_centre_of_pressure_m
            if st.lift_centre_of_pressure_m is not None
            else hull.drag_centres_m[0],
            dtype=float,
        ),
        munk_delta_kg=munk,
        fin_position_m=np.array([f.position_m for f in fins], dtype=float).reshape(-1, 3),
        fin_normal=np.array([f.normal for f in fins], dtype=float).reshape(-1, 3),
        fin_gain_kg_m=np.array([0.5 * rho * f.fin_area_m2 * f.lift_slope for f in fins], dtype=float),
    )


def _open_loop(a: Analysis) -> OpenLoopStability:
    design, hull = a.design, a.hull
    st = design.stability
    planes = a.open_loop_planes
    sizing = st.fin_sizing_speed_m_s or max(design.analysis.speeds_m_s)
    aft = float(hull.mesh.bounds[0][0])
    reports = []
    for plane in PLANES:
        kind, area_axis = ("horizontal", 2) if plane == "pitch" else ("vertical", 1)
        own = [f for f in st.fins if f.plane == kind]
        slope = own[0].lift_slope if own else helmbold_lift_slope(SIZING_FIN_ASPECT_RATIO)
        reports.append(
            plane_report(
                planes,
                plane,
                sizing_speed_m_s=sizing,
                fin_position_m=(aft, float(hull.drag_centres_m[0][1]), float(hull.drag_centres_m[0][2])),
                fin_lift_slope_per_rad=slope,
                rho_kg_m3=design.water.density_kg_m3,
                max_fin_area_m2=float(hull.projected_areas_m2[area_axis]),
            )
        )
    assert tuple(r.plane for r in reports) == PLANES
    return OpenLoopStability(planes, reports[0], reports[1])


#: What depends on B and the thrust limits only (the allocation report, the envelope, the N−1 check, the
#: thrust–drag alignment), by content: a drag's release analyses the layout its last preview did, an undo
#: or a redo one seen before, a new tab the current one.
_THRUST_MEMO: ContentMemo[tuple[AllocationReport, WrenchEnvelope, LossTable | None, tuple]] = ContentMemo(
    maxsize=16
)


def _thrust_block(
    b: np.ndarray, f_min: np.ndarray, f_max: np.ndarray, ref_len: float, drag_centres_m: np.ndarray
) -> tuple[
    AllocationReport, WrenchEnvelope, LossTable | None, tuple[AxisAlignment, AxisAlignment, AxisAlignment]
]:
    """Return (allocation report, envelope, N−1 check (None without thrusters), alignment) of B within
    limits [f_min, f_max], computed once per content (every input byte is in the key, so a hit is what a
    fresh call returns)."""
    centres = np.asarray(drag_centres_m, dtype=float)

    def compute():
        # What analyze_allocation, wrench_envelope, n_minus_one and thrust_drag_alignment compute, each
        # input checked once and the moment-scaled B's SVD, rank, span and the capacities' zero scale
        # worked out once for all of them (each used to redo them): the same calls on the same arrays.
        B = check_allocation_matrix(b)
        lo, hi = check_thrust_bounds(f_min, f_max, B.shape[1])
        length_m = check_reference_length(ref_len)
        tol = RANK_TOL
        scaled = scaled_b(B, length_m, tol) if B.shape[1] else None
        alloc = allocation_unchecked(B, length_m, scaled)
        zero_below = capacity_zero_scale(B, lo, hi)
        env = envelope_unchecked(B, lo, hi, tol, length_m, scaled=scaled, zero_below=zero_below)
        losses = (
            losses_unchecked(B, lo, hi, tol, length_m, env, scaled, zero_below)
            if scaled is not None
            else None
        )
        # B = S⁻¹·(S B) with S = diag(1, 1, 1, 1/L, 1/L, 1/L): cond(B) <= cond(S B)·max(L, 1/L).
        bound = alloc.condition_number * max(length_m, 1.0 / length_m)
        alignment = thrust_drag_alignment(B, centres, condition_bound=bound)
        for al in alignment:  # shared between analyses from now on: nobody may write into them
            for arr in (al.centre_of_thrust_m, al.offset_m, al.parasitic_moment_nm_per_n):
                if arr is not None:
                    arr.setflags(write=False)
        return alloc, env, losses, alignment

    return _THRUST_MEMO.get((array_key(b, f_min, f_max, centres), float(ref_len)), compute)


_HULLS_MEMO: ContentMemo[tuple[Polytope3, Polytope3]] = ContentMemo(maxsize=16)


def _drawn_hulls(b: np.ndarray, f_min: np.ndarray, f_max: np.ndarray) -> tuple[Polytope3, Polytope3]:
    """``force_torque_hulls(b, f_min, f_max)``, kept by content (read-only: shared between analyses)."""

    def compute() -> tuple[Polytope3, Polytope3]:
        hulls = force_torque_hulls(b, f_min, f_max)
        for h in hulls:
            h.vertices.setflags(write=False)
            h.faces.setflags(write=False)
        return hulls

    return _HULLS_MEMO.get(array_key(b, f_min, f_max), compute)


def clear_caches() -> None:
    """Forget every result the analysis keeps by content (the SVDs of B, the allocation report, envelope,
    N−1 check, alignment and drawn force/torque hulls of each B, the jet casts of each thruster pose, the
    default lift/drag tables, the findings by their values, the power report's tables, QP matrices and held
    cases); the hull models stay. The
    next :func:`analyze` then computes everything that depends on the thrusters afresh."""
    from studio.vehicle import performance  # performance imports this module's Analysis for its types

    _THRUST_MEMO.clear()
    _HULLS_MEMO.clear()
    for builder in _FINDING_BUILDERS:
        builder.cache_clear()
    clear_lift_drag_memo()
    clear_svd_memo()
    clear_jet_cache()
    performance.clear_caches()


def analyze(design: Design) -> Analysis:
    """Return the full analysis of ``design`` (see the module docstring)."""
    hull = vehicle_hull(design)
    water = design.water
    thrusters = design.thrusters
    positions = np.array([t.position_m for t in thrusters], dtype=float)
    directions = np.array([t.direction for t in thrusters], dtype=float)
    bollard_max = np.array([t.max_forward_n for t in thrusters], dtype=float)
    bollard_min = -np.array([t.max_reverse_n for t in thrusters], dtype=float)
    # jet_report(design, hull), with the arrays made above.
    jets = jets_of_layout(
        hull,
        positions,
        directions,
        propeller_diameters(design),
        np.array([t.mount == "external" for t in thrusters]),
        design.thruster_names,
        poses=[(t.position_m, t.direction) for t in thrusters],
    )
    f_max = bollard_max * jets.forward_ratio
    f_min = bollard_min * jets.reverse_ratio
    # Thruster bodies, an external battery housing and external components displace water where they sit.
    extra = components.displaced_volumes(design)
    volumes, volume_at = extra.volume_m3, extra.position_m

    a_mass = _mass(design, hull)
    displaced = hull.volume_m3 + float(volumes.sum())
    cb = (hull.volume_m3 * hull.centroid_m + volumes @ volume_at) / displaced
    added, added_source = _added_mass(design, hull)
    # The inertia about the origin is M_RB's lower right block (``inertia_about_origin``, the same numbers).
    inertia_o = a_mass.rigid_body_mass_matrix[3:, 3:]
    hs = hydrostatics(
        mass_kg=a_mass.mass_kg,
        displaced_volume_m3=displaced,
        cg_m=a_mass.centre_of_gravity_m,
        cb_m=cb,
        rho_kg_m3=water.density_kg_m3,
        gravity_m_s2=water.gravity_m_s2,
        roll_inertia_kg_m2=float(inertia_o[0, 0] + added[3, 3]),
        pitch_inertia_kg_m2=float(inertia_o[1, 1] + added[4, 4]),
    )
    total_diag = a_mass.rigid_body_mass_matrix.diagonal() + added.diagonal()
    linear, quadratic, damping_source = _damping(design, hull, total_diag)
    table = design.hydrodynamics.lift_drag
    lift_drag = table if table is not None else hull.default_lift_drag(-quadratic[0], -quadratic[2])

    ref_len = design.analysis.reference_length_m or 0.5 * float(hull.extents_m.max())
    b = allocation_matrix(positions, directions)
    alloc, env, loss_table, alignment = _thrust_block(b, f_min, f_max, ref_len, hull.drag_centres_m)
    losses = _named_losses(loss_table, design.thruster_names)

    return Analysis(
        design=design,
        hull=hull,
        mass=a_mass,
        displaced_volume_m3=displaced,
        centre_of_buoyancy_m=cb,
        hydrostatics=hs,
        added_mass=added,
        added_mass_source=added_source,
        linear_damping=linear,
        quadratic_damping=quadratic,
        damping_source=damping_source,
        lift_drag=lift_drag,
        lift_drag_given=table is not None,
        # Only a measured (given) table can show a stall: the damping model has no flow separation.
        stall_angle_deg=(
            damping.stall_angle_deg(np.array(lift_drag.alpha_deg), np.array(lift_drag.lift_coefficient))
            if table is not None
            else None
        ),
        reynolds_volumetric={
            s: volumetric_reynolds(s, hull.volume_m3, water.kinematic_viscosity_m2_s)
            for s in design.analysis.speeds_m_s
        },
        pressure_at_max_depth_pa=absolute_pressure_pa(
            water.max_depth_m,
            rho_kg_m3=water.density_kg_m3,
            gravity_m_s2=water.gravity_m_s2,
            surface_pressure_pa=water.surface_pressure_pa,
        ),
        reference_length_m=ref_len,
        allocation_matrix=b,
        allocation=alloc,
        thrust_min_n=f_min,
        thrust_max_n=f_max,
        envelope=env,
        n_minus_one=losses,
        alignment=alignment,
        warnings=(
            *_warnings(a_mass, hs, alloc, alignment, losses, added_source),
            *jets.findings(),
            *_voltage_findings(design),
            *components.placement_findings(design, hull.mesh),
        ),
        jets=jets,
        bollard_thrust_min_n=bollard_min,
        bollard_thrust_max_n=bollard_max,
    )


@dataclass(frozen=True)
class NamedLoss:
    """One row of the N−1 check, with the thruster's name."""

    name: str
    rank: int
    lost_dofs: tuple[str, ...]
    sigma_min: float
    capacity_ratio: np.ndarray
    worst_capacity_ratio: float


def _named_losses(table: LossTable | None, names: tuple[str, ...]) -> tuple[NamedLoss, ...]:
    """The N−1 check's rows, each with its thruster's name."""
    if table is None:
        return ()
    return tuple(
        NamedLoss(name, rank, lost, sigma, ratio, worst)
        for name, rank, lost, sigma, ratio, worst in zip(
            names,
            table.ranks,
            table.lost_dofs,
            table.sigma_min,
            table.capacity_ratio,
            table.worst_capacity_ratio,
        )
    )


def _num(x: float | None) -> float | None:
    """JSON has no inf/nan: report them as None."""
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def _vec(v: np.ndarray | None) -> list[float] | None:
    return None if v is None else [float(x) for x in v]


def _to_dict(a: Analysis) -> dict[str, Any]:
    hs = a.hydrostatics
    per_axis = dict(zip(TRANSLATION_NAMES, a.alignment))
    return {
        "design": a.design.name,
        "thrusters": list(a.design.thruster_names),
        "rank": a.allocation.rank,
        "controllable_dofs": list(a.allocation.controllable_dofs),
        "uncontrollable_dofs": list(a.allocation.uncontrollable_dofs),
        "lost_dofs_described": list(a.allocation.describe()),
        "singular_values": [float(s) for s in a.allocation.singular_values],
        "condition_number": _num(a.allocation.condition_number),
        "reference_length_m": a.reference_length_m,
        "redundancy": a.allocation.redundancy,
        "allocation_matrix": a.allocation_matrix.tolist(),
        "max_wrench": {
            name: [float(a.max_wrench[k, 0]), float(a.max_wrench[k, 1])] for k, name in enumerate(DOF_NAMES)
        },
        "n_minus_one": [
            {
                "removed": loss.name,
                "rank": loss.rank,
                "lost_dofs": list(loss.lost_dofs),
                "sigma_min": _num(loss.sigma_min),
                "worst_capacity_ratio": _num(loss.worst_capacity_ratio),
            }
            for loss in a.n_minus_one
        ],
        "mass_kg": a.mass.mass_kg,
        "displaced_volume_m3": a.displaced_volume_m3,
        "hull_volume_m3": a.hull.volume_m3,
        "neutral_volume_m3": hs.neutral_volume_m3,
        "weight_n": hs.weight_n,
        "buoyancy_n": hs.buoyancy_n,
        "net_buoyancy_n": hs.net_buoyancy_n,
        "foam_volume_for_neutral_m3": hs.volume_change_for_neutral_m3,
        "ballast_for_neutral_kg": hs.ballast_for_neutral_kg,
        "centre_of_gravity_m": _vec(a.mass.centre_of_gravity_m),
        "centre_of_buoyancy_m": _vec(a.centre_of_buoyancy_m),
        "inertia_cg_kg_m2": a.mass.inertia_cg_kg_m2.tolist(),
        "metacentric_height_bg_m": hs.metacentric_height_m,
        "trim_roll_rad": hs.trim_roll_rad,
        "trim_pitch_rad": hs.trim_pitch_rad,
        "roll_period_s": hs.roll_period_s,
        "pitch_period_s": hs.pitch_period_s,
        "added_mass": a.added_mass.tolist(),
        "added_mass_source": {
            name: src.to_dict() for name, src in zip(ADDED_MASS_NAMES, a.added_mass_source)
        },
        "linear_damping": dict(zip(damping.LINEAR_DAMPING_NAMES, map(float, a.linear_damping))),
        "quadratic_damping": dict(zip(damping.QUADRATIC_DAMPING_NAMES, map(float, a.quadratic_damping))),
        "projected_areas_m2": dict(zip(TRANSLATION_NAMES, map(float, a.hull.projected_areas_m2))),
        "drag_coefficients": {
            name: {"value": float(cd), "source": src}
            for name, cd, src in zip(TRANSLATION_NAMES, a.hull.drag_coefficients, a.hull.drag_sources)
        },
        "lift_drag": {
            "alpha_deg": list(a.lift_drag.alpha_deg),
            "lift_coefficient": list(a.lift_drag.lift_coefficient),
            "drag_coefficient": list(a.lift_drag.drag_coefficient),
            "given": a.lift_drag_given,
        },
        "stall_angle_deg": a.stall_angle_deg,
        "reynolds_volumetric": {f"{s:g}": float(re) for s, re in a.reynolds_volumetric.items()},
        "pressure_at_max_depth_pa": a.pressure_at_max_depth_pa,
        "centre_of_thrust_m": {n: _vec(al.centre_of_thrust_m) for n, al in per_axis.items()},
        "centre_of_drag_m": {n: _vec(al.centre_of_drag_m) for n, al in per_axis.items()},
        "thrust_drag_offset_m": {n: al.offset_distance_m for n, al in per_axis.items()},
        "parasitic_moment_nm_per_n": {n: _vec(al.parasitic_moment_nm_per_n) for n, al in per_axis.items()},
        "extra_thrust_n_per_n": {n: al.extra_thrust_n_per_n for n, al in per_axis.items()},
        "warnings": [w.to_dict() for w in a.warnings],
        "open_loop_stability": {
            r.plane: {
                "stable_up_to_m_s": _num(r.stable_up_to_m_s),
                "stable_at_every_speed_searched": math.isinf(r.stable_up_to_m_s),
                "sizing_speed_m_s": r.sizing_speed_m_s,
                "fin_area_for_stability_m2": r.fin_area_m2,
                "fin_position_m": list(r.fin_position_m),
                "fin_lift_slope_per_rad": r.fin_lift_slope_per_rad,
                "described": r.describe(),
            }
            for r in (a.open_loop.pitch, a.open_loop.yaw)
        },
        **_power_dict(a),
    }


def _power_dict(a: Analysis) -> dict[str, Any]:
    """The thruster limits, jets and power report for the JSON (``power_w`` per case, ``endurance_h``)."""
    perf = a.performance.to_dict()
    return {
        "supply_voltage_v": a.design.electrical.voltage_v,
        "thrust_limits_n": {
            "forward": _vec(a.thrust_max_n),
            "reverse": _vec(-a.thrust_min_n),
            "bollard_forward": _vec(a.bollard_thrust_max_n),
            "bollard_reverse": _vec(-a.bollard_thrust_min_n),
        },
        "jets": [dataclasses.asdict(h) for h in a.jets.hits],
        "power_w": perf["power_w"],
        "endurance_h": perf["endurance_h"],
        "power": perf,
    }
