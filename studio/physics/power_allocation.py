"""Least-power thrust allocation: of the thrusts that make the wrench within limits, the one that draws least.

Given a commanded wrench τ (N, N·m), thruster limits f_min ≤ 0 ≤ f_max (N) and each thruster's electrical
power against the thrust it delivers, P_i(f_i) (W; one branch per direction, both rising from 0 W at 0 N),
find

    minimise Σ_i P_i(f_i)   over the f that minimise ‖W^½(B f − τ)‖²   with f_min ≤ f ≤ f_max,

i.e. the wrench first (all of it when it can be made, else the closest, as the least-squares allocator
``studio.sim.allocator`` takes it; Fossen 2021, §11.2), the power second. The tables P_i carry everything
that makes one thruster dearer than another: its curve at its supply voltage, the share of thrust its jet
keeps in each direction (a jet that keeps s of the thrust needs f/s of it, at that thrust's power), and its
inflow (the caller builds the table at the thruster's advance speed).

Method: iteratively reweighted least squares, a majorise–minimise scheme (Lange 2016, *MM Optimization
Algorithms*, §4.5; the weights of Weiszfeld's algorithm). Electrical power grows more slowly than the square
of thrust (about as f^1.5, momentum theory), so on each branch φ(u) = P(√u) is concave in u = f², and
P(f) ≤ P(f_k) + φ'(f_k²)(f² − f_k²): a weighted quadratic with weight D = P'(f_k)/(2 f_k) lies above the
power and touches it at f_k. Minimising the weighted quadratic therefore never raises the power, and at the
fixed point 2 D_i f_i = P_i'(f_i) = λᵀb_i: the first-order condition of the power problem itself. Each
weighted problem is a box QP, solved with the exact active-set kernel ``studio.physics.box_qp``:

    minimise ‖W^½(B̃ x − τ)‖² + ε Σ_k D_k x_k²,   0 ≤ x ≤ [f_max; −f_min],   B̃ = [B, −B],   f = x⁺ − x⁻,

where each thruster's thrust is split into its forward part x⁺ and its reverse part x⁻, each with its own
branch's weight, so the box QP also picks the direction (both parts non-zero is never optimal: lowering both
keeps B̃x and lowers the cost). ε = ``regularization`` · trace(BᵀWB)/N with D normalised to mean 1 makes the
wrench the first goal; proximal passes with the same D (Rockafellar 1976; as ``studio.sim.allocator``) then
remove its bias on the wrench without moving the choice among the exact solutions. The weight of a branch
at zero would be infinite (P'(0)/0); it is taken at the branch's smallest steady thrust, below which the
table is a straight line to zero (``studio.physics.thruster_curve``), so an idle thruster can start.
Measured tables are stair-stepped at low thrust (power read in 0.74 W steps), so P' is taken as the slope
over ±25 % of the thrust, not of one segment.

Steps where a branch starts: against an inflow that meets its jet a thruster must first hold its propeller
against the water before it makes any thrust, so its branch starts with a step of power (``start_power``;
the tables at an inflow, ``inflow_tables`` for the simulator, ``PowerLayout.power_tables`` for the report).
The power is then no longer convex: it has a local minimum per set of running branches, and reweighting,
which weighs each branch by its slope, leaves traces of thrust on branches that cost their whole step
(the simulator drew 7.4 W against the current on the heavy ROV, above the least-norm split's 7.2 W, where
its front pair alone holds the wrench on 6.4 W). After the reweighting, every subset of the stepped
branches it leaves running (the ``_MAX_STEPPED`` smallest) is switched off in turn and the rest solved
again; the cheapest on the tables that makes the wrench as closely wins: an exhaustive search of those
on/off choices (the fixed-charge problem, Wolsey 1998, *Integer Programming*, §1.6), each choice a convex
problem solved as above. A choice that cannot make the wrench rules out, without a reweighting, every
choice under bounds as narrow or narrower (fewer branches cannot make it more closely): the choices that
switch off more, and through the report's memo (``ReweightMemo.refused``) those of its later calls on the
problem; the same answers, bit for bit, in about half the reweightings. A stepped branch the reweighting
leaves off is not necessarily one that would not pay its way: near zero its weight carries its step, and
on stair-stepped tables the slope falls to zero and back, so the reweighting drives it off and locks it
out (the re-mounted heavy ROV against 0.4 m/s: its aft pair alone, 5.53 W, where all four, the front pair
in reverse, take 4.80 W). When a stepped branch that would help the wrench is left off, the on-search
reweights again from the same start with a floor under the weights (``ON_FLOOR`` of the largest thrust,
which keeps every thruster in play), sends its traces through the same off-search, and takes its answer
on a clear saving (``_SWITCH_SHARE``) that makes the wrench as closely. From a warm start (the last
control step's answer) a choice must save ``_SWITCH_SHARE`` of the power, and starting a branch the warm
start had off is charged its step once more: two choices in a near tie (the paper's oval against a
current, its front pair or its aft pair) would otherwise swap from step to step, each swap spinning
propellers up and down through their lags, and the run would draw 10-30 % more than either. The
on-search's answer, carried to the next call (a flag in iwork, ``on_search_slot``), is searched again from
itself and kept unless the plain reweighting saves ``_SWITCH_SHARE``: it is no fixed point of that
reweighting, which would creep from it towards the lock-out a little per call and flip where rounding put
the crossing (a 4.80-6.40 W sawtooth on the heavy ROV). A cold start (the report's first) is not biased.

Accuracy: the fixed point is the minimum of the smoothed curve; tests check it against a dense search of the
null space of B on the tables themselves (``tests/test_power_allocation.py``), within 2 %, at rest and
against a current from a cold start.

Tables: ``table_n`` (N, 2, m) delivered thrust magnitudes (N, rising from 0; branch 0 forward, 1 reverse),
``table_w`` (N, 2, m) their power (W), ``full_n`` (N, 2) the last real point of each branch (beyond it a table
may be padded). This is the layout of the simulator's power tables (``studio.sim.model``), which are the
thrust at rest; the power report builds them at each case's inflow (``studio.vehicle.performance``).
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
from numba import njit, types

from studio.physics.box_qp import (
    BORROWING,
    F1,
    F1_IN,
    F2,
    F2_IN,
    F3,
    F3_IN,
    I1,
    fwork_size,
    iwork_size,
    solve_box_qp_scaled,
)
from studio.physics.propeller import command_for_thrust_kernel, command_thrust_kernel

#: numba's scalar types in the kernels' signatures (the arrays' are ``studio.physics.box_qp``'s).
F8, I8, B1, NONE = types.float64, types.int64, types.boolean, types.none
#: The power tables as every kernel reads them: ``table_n`` (N, 2, m), ``table_w`` (N, 2, m), ``full_n``
#: (N, 2), read-only (a writable table converts to it; module comment above ``branch_power``).
TABLES = (F3_IN, F3_IN, F2_IN)

__all__ = [
    "ALLOCATIONS",
    "DEFAULT_MAX_OUTER",
    "DEFAULT_REGULARIZATION",
    "DEFAULT_TOLERANCE",
    "ON_FLOOR",
    "Allocation",
    "PowerTables",
    "ReweightMemo",
    "allocate_least_power",
    "branch_power",
    "inflow_tables",
    "least_power",
    "least_power_fwork_size",
    "least_power_iwork_size",
    "new_reweight_memo",
    "on_search_slot",
    "power_tables",
    "start_power",
    "table_power",
]

#: The allocations the studio offers: least electrical power (this module; the default wherever every
#: thruster has a curve), or the least-norm thrusts of the bounded least-squares allocator.
Allocation = Literal["least-power", "least-norm"]
ALLOCATIONS: tuple[Allocation, ...] = ("least-power", "least-norm")
#: ε relative to trace(BᵀWB)/N.
DEFAULT_REGULARIZATION = 1e-6
#: Reweighting passes allowed per call (a cold start typically takes 8–20; a warm one 1–3).
DEFAULT_MAX_OUTER = 60
#: Reweighting stops when no thrust moved by more than this share of the largest thrust.
DEFAULT_TOLERANCE = 1e-4
#: The weight of a branch at zero is taken at this share of its full thrust (P'(0)/0 is infinite).
_ZERO_SHARE = 1e-3
#: Half-width of the window of the slope, as a share of the thrust.
_SLOPE_WINDOW = 0.25
#: Proximal passes per reweighting pass, and when they stop (as ``studio.sim.allocator``).
_MAX_REFINE = 30
_REFINE_TOL = 1e-13
#: A branch whose second point stands below this share of its full thrust with power above 0 W starts
#: with a step (``start_power``).
_START_SHARE = 1e-6
#: Stepped branches whose on/off choices are searched exhaustively (2^4 − 1 = 15 solves at most).
_MAX_STEPPED = 4
#: A choice of branches to switch off may miss the wrench by this share of its size more than the
#: reweighting's (the regularisation's bias, far below any thruster's resolution).
_MISS_SHARE = 1e-7
#: A choice of branches to switch off that misses the wrench by this share of its size beyond the allowance
#: cannot make it: the least miss with those branches off is then above the allowance, as each weighted
#: problem's proximal passes find that least miss to far less (``_REFINE_TOL``); switching off more
#: branches cannot miss less, so the off-search skips those choices (their answers would be refused).
_RULED_SHARE = 1e-6
#: The share of power a choice of branches to switch off must save over the reweighting's own answer.
_SWITCH_SHARE = 0.01
#: The floor under the weights (a share of the largest thrust) of the on-search's reweighting.
ON_FLOOR = 0.3
#: Float scratch per split entry that ``_reweight`` keeps past the box QP's (its weights and their thrusts).
_REWEIGHT_WORK = 2


def least_power_fwork_size(n_thrusters: int) -> int:
    """Return the float work length ``allocate_least_power`` needs for N thrusters."""
    m = 2 * n_thrusters
    return (
        m * m + n_thrusters * n_thrusters + 6 * n_thrusters + 12 * m + fwork_size(m) + _REWEIGHT_WORK * m + 1
    )


def least_power_iwork_size(n_thrusters: int) -> int:
    """Return the integer work length ``allocate_least_power`` needs for N thrusters (its slot
    ``on_search_slot(N)`` is carried between calls, as the split is)."""
    return 8 * n_thrusters + 1 + iwork_size(2 * n_thrusters)


def on_search_slot(n_thrusters: int) -> int:
    """Return the index in ``allocate_least_power``'s iwork of the flag it carries between calls: 1 when its
    answer is the on-search's (module doc), anything else when not (a fresh iwork is cold)."""
    return 8 * n_thrusters


# Every kernel here is compiled eagerly for one signature, as ``studio.physics.box_qp``'s: inputs as
# read-only C-contiguous arrays, outputs and work as writable ones, integers as int64. numba converts a
# writable array to a read-only one implicitly and a constant to its plain type, so every caller meets the
# one compiled version: the report passes its memoised (read-only) tables from Python, the simulator its
# model's (read-only) tables and its own scratch (writable), and calls pass constants (branch 0 or 1,
# ``DEFAULT_MAX_OUTER``). Compiled lazily, each combination was a compile of its own, of the kernel and all
# it calls: 2-6 variants of most kernels here, about 15 s of the simulator warm-up's CPU on a cold cache
# (issue 23; ``benchmarks/compile.py``). ``tests/test_kernel_variants.py`` keeps every kernel at one.


@njit(F8(F3_IN, F3_IN, I8, I8, F8), cache=True, **BORROWING)
def branch_power(table_n, table_w, j, b, a):
    """Return the power (W) of thruster j's branch b at thrust magnitude a (N): linear between the points,
    full throttle's beyond the last."""
    t = table_n[j, b]
    m = t.shape[0]
    if a <= t[0]:
        return table_w[j, b, 0]
    if a >= t[m - 1]:
        return table_w[j, b, m - 1]
    lo, hi = 0, m - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t[mid] <= a:
            lo = mid
        else:
            hi = mid
    w = table_w[j, b]
    return w[lo] + (w[hi] - w[lo]) * (a - t[lo]) / (t[hi] - t[lo])


@njit(F8(F3_IN, F3_IN, F1_IN), cache=True, **BORROWING)
def table_power(table_n, table_w, f):
    """Return the summed power (W) of signed thrusts f (N,) on the tables."""
    total = 0.0
    for j in range(f.shape[0]):
        if f[j] >= 0.0:
            total += branch_power(table_n, table_w, j, 0, f[j])
        else:
            total += branch_power(table_n, table_w, j, 1, -f[j])
    return total


@njit(F8(F8, F8, F8), cache=True, **BORROWING)
def _weight_thrust(full, a, least):
    """Return the thrust (N) a branch's weight is taken at (``_weight_at``): its thrust a, at least ``least``
    and the branch's smallest steady thrust, at most its full thrust ``full`` (> 0)."""
    floor = max(_ZERO_SHARE * full, least)
    return min(max(a, floor), full)


@njit(F8(F3_IN, F3_IN, I8, I8, F8, F8), cache=True, **BORROWING)
def _weight_at(table_n, table_w, j, b, a, full):
    """Return the majoriser's weight D = P'(a)/(2a) of branch b of thruster j (module doc) at the thrust a
    that ``_weight_thrust`` gave (a > 0; ``full`` the branch's full thrust, > 0): all it reads of the split."""
    lo = a * (1.0 - _SLOPE_WINDOW)
    hi = min(a * (1.0 + _SLOPE_WINDOW), full)
    slope = 0.0
    if hi > lo:
        slope = (branch_power(table_n, table_w, j, b, hi) - branch_power(table_n, table_w, j, b, lo)) / (
            hi - lo
        )
    if not slope > 0.0:
        slope = branch_power(table_n, table_w, j, b, a) / a
    if not slope > 0.0:
        return 1.0
    return slope / (2.0 * a)


@njit(F8(*TABLES, I8, I8), cache=True, **BORROWING)
def start_power(table_n, table_w, full_n, j, b):
    """Return the power (W) branch b of thruster j takes to make any thrust at all: the step from 0 W that
    an inflow puts at the branch's start (``inflow_tables``; ``PowerLayout.power_tables``), 0 W without
    one. The step is the table's second point standing at a thrust below ``_START_SHARE`` of the branch."""
    full = full_n[j, b]
    if not full > 0.0 or table_n.shape[2] < 3:
        return 0.0
    if table_n[j, b, 1] <= _START_SHARE * full and table_w[j, b, 1] > 0.0:
        return table_w[j, b, 1]
    return 0.0


@njit(NONE(*TABLES, F2_IN, F1_IN, F3, F3, F2), cache=True, **BORROWING)
def inflow_tables(rest_n, rest_w, rest_full, gain, advance, out_n, out_w, out_full):
    """Write the power tables at the thrusters' inflow from those at rest (the simulator's, delivered thrust
    = command at rest): each point of command c makes c − g√c·V_a⁺ (``propeller.command_thrust_kernel``,
    Blanke's bilinear model) at the same power; points that make no more than one below them are dropped,
    and where the inflow meets the jet (g·V_a > 0) the smallest thrust already takes the command that holds
    the propeller against it, (g·V_a)² (``command_for_thrust_kernel`` at 0), so the branch starts with a
    step to that command's power, as ``PowerLayout.power_tables`` builds them for the report.

    ``advance`` (N,) is each thruster's advance speed V_a along its forward direction (m/s; the reverse
    branch meets −V_a); ``gain`` (N, 2) the bilinear gains; ``out_*`` have one point more than ``rest_*``."""
    n = rest_n.shape[0]
    m_in = rest_n.shape[2]
    m_out = out_n.shape[2]
    for j in range(n):
        for b in range(2):
            va = advance[j] if b == 0 else -advance[j]
            g = gain[j, b]
            full = rest_full[j, b]
            p = 0
            out_n[j, b, 0] = 0.0
            out_w[j, b, 0] = 0.0
            p = 1
            if g * va > 0.0 and full > 0.0:
                hold = command_for_thrust_kernel(0.0, va, g)
                if hold < full:
                    # The start: just above zero thrust, the power of the command that holds the propeller.
                    out_n[j, b, 1] = 1e-9 * full
                    out_w[j, b, 1] = branch_power(rest_n, rest_w, j, b, hold)
                    p = 2
            top = out_n[j, b, p - 1]
            for q in range(1, m_in):
                c = rest_n[j, b, q]
                if c > full:
                    break
                t = command_thrust_kernel(c, va, g)
                if t > top and p < m_out:
                    out_n[j, b, p] = t
                    out_w[j, b, p] = rest_w[j, b, q]
                    top = t
                    p += 1
            last = p - 1
            out_full[j, b] = out_n[j, b, last]
            for q in range(p, m_out):
                out_n[j, b, q] = out_n[j, b, last] + 1e-9 * (q - last)
                out_w[j, b, q] = out_w[j, b, last]


#: numba's types of a reweighting memo's arrays (``ReweightMemo``).
I2 = types.Array(types.int64, 2, "C")
MEMO = (I2, F2, I2, I1, F2, I1)
#: A memo is not filled beyond this share of its slots (its probes then always reach an empty one).
_MEMO_FILL = 0.75
#: Bounds a memo keeps under which the wrench cannot be made (``ReweightMemo.refused``).
_MEMO_REFUSED = 64


class ReweightMemo(NamedTuple):
    """What the reweightings of one problem gave, kept across ``least_power`` calls on that problem.

    The power report asks one problem (one wrench, one set of tables, one reference length) from a dozen
    starts and then switches traces off one by one, and each call's off- and on-searches reweight from
    their own starts: about a fifth of those reweightings, by their passes, start from a split and under
    bounds another call already reweighted from, bit for bit (the paper's report after a drag). A
    reweighting is a deterministic function of its start, its bounds and its floor (``_reweight``: every
    scratch array it reads it has written first), so one seen before gives its answer from here.

    ``keys`` (C, 2·2N + 1) hold the bits of each start split, upper bounds and floor; ``splits`` and
    ``states`` (C, 2N) the answers and active sets; ``used`` (C + 1,) the passes of each slot (0: empty),
    its last entry the slots filled. C is a power of two. Only calls on one problem may share a memo.

    It also keeps the bounds under which an off-search's choice could not make the wrench (``_off_search``):
    under those bounds or tighter ones no split makes it, whatever the start, so every later call's
    choices under them are refused without a reweighting. ``refused`` (R, 2N + 1) holds each such upper
    bound on the split and, last, the miss its answer had; ``refused_count`` (1,) how many rows are filled.
    """

    keys: np.ndarray
    splits: np.ndarray
    states: np.ndarray
    used: np.ndarray
    refused: np.ndarray
    refused_count: np.ndarray


def new_reweight_memo(n_thrusters: int, slots: int = 512) -> ReweightMemo:
    """Return an empty ``ReweightMemo`` for N thrusters with ``slots`` slots (a power of two; 0: no memo)."""
    if slots & (slots - 1):
        raise ValueError(f"slots must be a power of two or 0, got {slots}")
    m = 2 * n_thrusters
    return ReweightMemo(
        keys=np.zeros((slots, 2 * m + 1), dtype=np.int64),
        splits=np.zeros((slots, m)),
        states=np.zeros((slots, m), dtype=np.int64),
        used=np.zeros(slots + 1, dtype=np.int64),
        refused=np.zeros((min(slots, _MEMO_REFUSED), m + 1)),
        refused_count=np.zeros(1, dtype=np.int64),
    )


@njit(I8(F1, F1_IN, I8, I2, I1), cache=True, **BORROWING)
def _memo_find(split, hi, bits_floor, keys, used):
    """Return the slot of the memo (``ReweightMemo``) that holds this start, bounds and floor (≥ 0), or
    −1 − the empty slot it would take (−1 − C when the memo is full or has no slots)."""
    slots = used.shape[0] - 1
    if slots == 0:
        return -1 - slots
    m = split.shape[0]
    bits_split = split.view(np.int64)
    bits_hi = hi.view(np.int64)
    h = np.int64(-3750763034362895579)  # FNV-1a's offset basis
    for k in range(m):
        h = (h ^ bits_split[k]) * np.int64(1099511628211)
    for k in range(m):
        h = (h ^ bits_hi[k]) * np.int64(1099511628211)
    h = (h ^ bits_floor) * np.int64(1099511628211)
    slot = h & (slots - 1)
    while used[slot] != 0:
        same = keys[slot, 2 * m] == bits_floor
        k = 0
        while same and k < m:
            same = keys[slot, k] == bits_split[k] and keys[slot, m + k] == bits_hi[k]
            k += 1
        if same:
            return slot
        slot = (slot + 1) & (slots - 1)
    if used[slots] >= _MEMO_FILL * slots:
        return -1 - slots
    return -1 - slot


class SplitProblem(NamedTuple):
    """The split problem one ``allocate_least_power`` call sets up (module doc), as its reweightings and
    searches (``_reweight``, ``_off_search``) read it: the wrench and its weights, the box QP's matrices,
    gradient and bounds on the split [x⁺; x⁻] (2N entries), their scratch in the call's work arrays, and the
    warm start the call began from."""

    B: np.ndarray
    """(6, N) the allocation matrix."""
    wrench_weights: np.ndarray
    """(6,) the diagonal of W."""
    tau: np.ndarray
    """(6,) the wrench to make (N, N·m)."""
    A: np.ndarray
    """(N, N) BᵀWB."""
    c0: np.ndarray
    """(2N,) the gradient −B̃ᵀWτ."""
    eps: float
    """ε, the absolute regulariser."""
    cmax: float
    """max|BᵀWτ|, the gradient's scale."""
    lo: np.ndarray
    """(2N,) the split's lower bounds (0)."""
    hi: np.ndarray
    """(2N,) its upper bounds [f_max; −f_min]; the off-search clamps entries to 0 in turn."""
    H: np.ndarray
    """(2N, 2N) scratch: B̃ᵀWB̃ + ε diag(D)."""
    c: np.ndarray
    """(2N,) scratch: a proximal pass's gradient."""
    d: np.ndarray
    """(2N,) scratch: the weights D."""
    prev: np.ndarray
    """(2N,) scratch: the split before a reweighting pass."""
    last: np.ndarray
    """(2N,) scratch: the split before a proximal pass."""
    qp: np.ndarray
    """The box QP's float scratch, and ``_reweight``'s past it (``least_power_fwork_size``)."""
    qi: np.ndarray
    """The box QP's integer scratch."""
    max_outer: int
    """Reweighting passes allowed."""
    tolerance: float
    """A reweighting stops when no thrust moved by more than this share of the largest."""
    was: np.ndarray
    """(2N,) the split the call was warm-started from."""
    warm: bool
    """Whether it was warm (any entry of ``was`` non-zero)."""


class PowerTables(NamedTuple):
    """The power tables a call prices thrust on (module doc: ``table_n``, ``table_w``, ``full_n``)."""

    table_n: np.ndarray
    """(N, 2, m) delivered thrust magnitudes (N)."""
    table_w: np.ndarray
    """(N, 2, m) their power (W)."""
    full_n: np.ndarray
    """(N, 2) the last real point of each branch (N)."""


class OffSearchWork(NamedTuple):
    """The off-search's memory within a call (``_off_search``)."""

    base: np.ndarray
    """(2N,) the split it switches branches off from."""
    best: np.ndarray
    """(2N,) the cheapest split found."""
    hi0: np.ndarray
    """(2N,) the bounds before any branch was clamped off."""
    states: np.ndarray
    """(4N,) int64: the base's active set (2N), then the stepped branches searched (``_MAX_STEPPED`` at most)."""


#: numba's types of the tuples the least-power kernels pass, declared as their parameters (one compiled
#: variant each; a named tuple's fields must match exactly, read-only flags included).
SPLIT = types.NamedTuple(
    (F2_IN, F1_IN, F1_IN, F2, F1, F8, F8, F1, F1, F2, F1, F1, F1, F1, F1, I1, I8, F8, F1, B1), SplitProblem
)
POWER_TABLES = types.NamedTuple(TABLES, PowerTables)
OFF_SEARCH_WORK = types.NamedTuple((F1, F1, F1, I1), OffSearchWork)
REWEIGHT_MEMO = types.NamedTuple(MEMO, ReweightMemo)


@njit(I8(SPLIT, POWER_TABLES, F1, I1, F8, REWEIGHT_MEMO), cache=True, **BORROWING)
def _reweight(problem, tables, split, split_state, floor_share, memo):
    """The reweighting passes (module doc) on the split problem set up by ``allocate_least_power``
    (``SplitProblem``); return the passes done, or the box QP's negative code. A start, bounds and floor
    the memo holds (``ReweightMemo``) give its answer without a pass; one it has room for is added."""
    A, c0, eps, cmax, lo, hi = problem.A, problem.c0, problem.eps, problem.cmax, problem.lo, problem.hi
    H, c, d, prev, last = problem.H, problem.c, problem.d, problem.prev, problem.last
    qp, iwork, max_outer, tolerance = problem.qp, problem.qi, problem.max_outer, problem.tolerance
    table_n, table_w, full_n = tables
    memo_keys, memo_splits, memo_states, memo_used = memo.keys, memo.splits, memo.states, memo.used
    n = A.shape[0]
    m = 2 * n
    # Its own scratch is the tail of ``qp``, past the box QP's (``least_power_fwork_size``): the thrust each
    # branch's weight was taken at, the weight, and the floor's bits (a float seen as int64 for the memo).
    tail = qp.shape[0] - _REWEIGHT_WORK * m - 1
    at = qp[tail : tail + m]
    weight = qp[tail + m : tail + 2 * m]
    floor_box = qp[tail + 2 * m : tail + 2 * m + 1]
    floor_box[0] = floor_share
    bits_floor = floor_box.view(np.int64)[0]
    slot = _memo_find(split, hi, bits_floor, memo_keys, memo_used)
    if slot >= 0:
        for k in range(m):
            split[k] = memo_splits[slot, k]
            split_state[k] = memo_states[slot, k]
        return memo_used[slot]
    slot = -1 - slot
    slots = memo_used.shape[0] - 1
    if slot < slots:
        bits = split.view(np.int64)
        bits_hi = hi.view(np.int64)
        for k in range(m):
            memo_keys[slot, k] = bits[k]
            memo_keys[slot, m + k] = bits_hi[k]
        memo_keys[slot, 2 * m] = bits_floor
    # A thrust split both ways is brought to its net value (the cheaper state of the same wrench).
    for i in range(n):
        net = split[i] - split[n + i]
        split[i] = min(max(net, 0.0), hi[i])
        split[n + i] = min(max(-net, 0.0), hi[n + i])
    # Each branch's weight is a function of the thrust it is taken at alone (``_weight_at``): a branch
    # held at the same thrust as in the last pass (idle at its floor, saturated, or settled) keeps its
    # weight, the same number as computing it again, without its three table look-ups.
    at[:] = np.nan
    # H = B̃ᵀWB̃ + ε diag(D): ±A off the diagonal whatever the weights, so it is set once per call, with
    # its largest magnitude there (max|H| of a pass is that or a diagonal entry's: the box QP's scale,
    # found once per pass for the first solve and every proximal one; H is finite, so the order of the
    # maxima does not matter).
    off_max = 0.0
    for a in range(m):
        ia = a if a < n else a - n
        sa = 1.0 if a < n else -1.0
        for b in range(m):
            ib = b if b < n else b - n
            sb = 1.0 if b < n else -1.0
            H[a, b] = sa * sb * A[ia, ib]
            if a != b:
                off_max = max(off_max, abs(H[a, b]))
    passes = 0
    for outer in range(max_outer):
        passes = outer + 1
        mean = 0.0
        least = 0.0
        for k in range(m):
            least = max(least, split[k])
        least *= floor_share
        for k in range(m):
            i = k if k < n else k - n
            b = 0 if k < n else 1
            full = full_n[i, b]
            if not full > 0.0:
                d[k] = 1.0
                continue
            a = _weight_thrust(full, split[k], least)
            if a != at[k]:
                at[k] = a
                weight[k] = _weight_at(table_n, table_w, i, b, a, full)
            d[k] = weight[k]
        for k in range(m):
            mean += d[k]
        mean /= m
        for k in range(m):
            d[k] /= mean
        # Only H's diagonal moves with the weights (the rest was set above).
        hmax = off_max
        for a in range(m):
            ia = a if a < n else a - n
            H[a, a] = A[ia, ia] + eps * d[a]
            hmax = max(hmax, abs(H[a, a]))
        for k in range(m):
            prev[k] = split[k]
        it = solve_box_qp_scaled(H, c0, lo, hi, split, split_state, qp, iwork, 10 * m + 50, False, hmax)
        if it < 0:
            return it
        for _ in range(_MAX_REFINE):
            for k in range(m):
                c[k] = c0[k] - eps * d[k] * split[k]
            before = 0.0
            for k in range(m):
                before = max(before, abs(split[k]))
            for k in range(m):
                last[k] = split[k]
            it = solve_box_qp_scaled(H, c, lo, hi, split, split_state, qp, iwork, 10 * m + 50, True, hmax)
            if it < 0:
                return it
            dmax = 0.0
            for k in range(m):
                dmax = max(dmax, abs(split[k] - last[k]) * d[k])
            if eps * dmax <= _REFINE_TOL * (cmax + hmax * before):
                break
        moved = 0.0
        size = 0.0
        for i in range(n):
            f_new = split[i] - split[n + i]
            moved = max(moved, abs(f_new - (prev[i] - prev[n + i])))
            size = max(size, abs(f_new))
        if moved <= tolerance * size or size == 0.0:
            break
    if slot < slots:
        for k in range(m):
            memo_splits[slot, k] = split[k]
            memo_states[slot, k] = split_state[k]
        memo_used[slot] = passes
        memo_used[slots] += 1
    return passes


@njit(F8(F3_IN, F3_IN, F1_IN), cache=True, **BORROWING)
def _split_power(table_n, table_w, split):
    """The summed table power (W) of a split [x⁺; x⁻], each part on its own branch."""
    n = split.shape[0] // 2
    total = 0.0
    for i in range(n):
        if split[i] > 0.0:
            total += branch_power(table_n, table_w, i, 0, split[i])
        if split[n + i] > 0.0:
            total += branch_power(table_n, table_w, i, 1, split[n + i])
    return total


@njit(F8(*TABLES, F1_IN, F1_IN, B1), cache=True, **BORROWING)
def _switch_cost(table_n, table_w, full_n, split, was, warm):
    """The steps (W) of the stepped branches running in ``split`` that the warm start ``was`` had off (0 W
    from a cold start)."""
    if not warm:
        return 0.0
    n = split.shape[0] // 2
    total = 0.0
    for k in range(2 * n):
        if split[k] > 0.0 and was[k] == 0.0:
            total += start_power(table_n, table_w, full_n, k % n, k // n)
    return total


@njit(F8(F2_IN, F1_IN, F1_IN, F1_IN), cache=True, **BORROWING)
def _split_miss(B, wrench_weights, tau, split):
    """‖W^½(B f − τ)‖ of a split's net thrusts."""
    n = split.shape[0] // 2
    s2 = 0.0
    for k in range(6):
        r = -tau[k]
        for i in range(n):
            r += B[k, i] * (split[i] - split[n + i])
        s2 += wrench_weights[k] * r * r
    return np.sqrt(s2)


@njit(B1(F1, F8, F2, I1), cache=True, **BORROWING)
def _refused_before(hi, beyond, refused, refused_count):
    """Whether the memo's refused bounds (``ReweightMemo.refused``) hold one at least as wide as ``hi``
    everywhere whose answer missed the wrench by more than ``beyond``: the least miss under ``hi`` is then
    no smaller (a smaller box cannot make the wrench more closely), so a choice under ``hi`` is refused."""
    m = hi.shape[0]
    for r in range(refused_count[0]):
        if refused[r, m] > beyond:
            wider = True
            k = 0
            while wider and k < m:
                wider = hi[k] <= refused[r, k]
                k += 1
            if wider:
                return True
    return False


@njit(I8(SPLIT, POWER_TABLES, F1, I1, OFF_SEARCH_WORK, F8, REWEIGHT_MEMO), cache=True, **BORROWING)
def _off_search(problem, tables, split, split_state, work, floor_share, memo):
    """Switch off every subset of the stepped branches the reweighting left running in ``split`` and keep
    the cheapest that makes the wrench as closely (``allocate_least_power``); return 0, or the box QP's
    negative code."""
    B, wrench_weights, tau, hi = problem.B, problem.wrench_weights, problem.tau, problem.hi
    was, warm = problem.was, problem.warm
    table_n, table_w, full_n = tables
    base, best, hi0, states = work
    n = problem.A.shape[0]
    m = 2 * n
    # The steps where a branch starts (an inflow meeting its jet) make the power a step function of which
    # branches run; the smooth reweighting cannot see them. Of the stepped branches it leaves running (at
    # most _MAX_STEPPED, the smallest first), every subset is switched off in turn and the rest solved
    # again; the cheapest on the tables that makes the wrench as closely wins (an exhaustive search of
    # those on/off choices, Wolsey 1998 §1.6's fixed-charge problem).
    n_stepped = 0
    for _ in range(_MAX_STEPPED):
        pick = -1
        for k in range(m):
            if split[k] > 0.0 and start_power(table_n, table_w, full_n, k % n, k // n) > 0.0:
                taken = False
                for q in range(n_stepped):
                    taken = taken or states[m + q] == k
                if not taken and (pick < 0 or split[k] < split[pick]):
                    pick = k
        if pick < 0:
            break
        states[m + n_stepped] = pick
        n_stepped += 1
    if n_stepped > 0:
        for k in range(m):
            base[k] = split[k]
            best[k] = split[k]
            hi0[k] = hi[k]
            states[k] = split_state[k]
        # Only a clear saving switches a branch off, so that a near tie cannot flip from step to step
        # (each flip spins propellers up and down through their lags).
        # A warm start carries the last step's choice: starting a stepped branch it had off is charged its
        # step once more (a step, not a tie, must pay for the switch).
        best_w = (1.0 - _SWITCH_SHARE) * _split_power(table_n, table_w, split) + _switch_cost(
            table_n, table_w, full_n, split, was, warm
        )
        miss0 = _split_miss(B, wrench_weights, tau, split)
        scale = 0.0
        for k in range(6):
            scale = max(scale, abs(tau[k]) * np.sqrt(wrench_weights[k]))
        allowed = max(miss0, 0.0) + _MISS_SHARE * scale
        won = 0
        # A choice that misses the wrench by more than the allowance (beyond the proximal passes' rounding,
        # ``_RULED_SHARE``) rules out every choice that switches off those branches and more: fewer branches
        # cannot make the wrench more closely, so those would be refused below. One bit per mask, within
        # this search (all there is without a memo, as in the simulator); the memo's refused bounds carry
        # the same test to the later searches on the problem.
        beyond = allowed + _RULED_SHARE * scale
        ruled = 0
        for mask in range(1, 1 << n_stepped):
            if (ruled >> mask) & 1:
                continue
            for k in range(m):
                split[k] = base[k]
                split_state[k] = states[k]
                hi[k] = hi0[k]
            for q in range(n_stepped):
                if mask & (1 << q):
                    k = states[m + q]
                    hi[k] = 0.0
                    split[k] = 0.0
                    split_state[k] = 0
            if _refused_before(hi, beyond, memo.refused, memo.refused_count):
                continue
            it = _reweight(problem, tables, split, split_state, floor_share, memo)
            if it < 0:
                return it
            watts = _split_power(table_n, table_w, split) + _switch_cost(
                table_n, table_w, full_n, split, was, warm
            )
            miss = _split_miss(B, wrench_weights, tau, split)
            if watts < best_w and miss <= allowed:
                best_w = watts
                won = mask
                for k in range(m):
                    best[k] = split[k]
            if miss > beyond:
                for more in range(mask + 1, 1 << n_stepped):
                    if more & mask == mask:
                        ruled |= 1 << more
                filled = memo.refused_count[0]
                if filled < memo.refused.shape[0]:
                    for k in range(m):
                        memo.refused[filled, k] = hi[k]
                    memo.refused[filled, m] = miss
                    memo.refused_count[0] = filled + 1
        for k in range(m):
            hi[k] = hi0[k]
            split[k] = best[k]
        if won == 0:
            for k in range(m):
                split_state[k] = states[k]
        else:
            for k in range(m):
                # The active set of the winner's bounds does not hold under the full ones: rebuilt by the
                # box QP from the split on the next call.
                split_state[k] = 0
    return 0


@njit(
    I8(F2_IN, F1_IN, F8, F1_IN, F1_IN, F1_IN, *TABLES, F1, F1, I1, F1, I1, I8, F8, F8, B1, *MEMO),
    cache=True,
    **BORROWING,
)
def _allocate_least_power(
    B,
    wrench_weights,
    regularization,
    f_min,
    f_max,
    tau,
    table_n,
    table_w,
    full_n,
    f_out,
    split,
    split_state,
    fwork,
    iwork,
    max_outer,
    tolerance,
    floor_share,
    search,
    memo_keys,
    memo_splits,
    memo_states,
    memo_used,
    memo_refused,
    memo_refused_count,
):
    """``allocate_least_power`` with a memo of the reweightings of its problem (``ReweightMemo``), which it
    reads and fills: the same answer, bit for bit, as without one.

    It stays positional, where ``allocate_least_power`` takes its tables as a ``PowerTables``: the power
    report calls it from Python (``least_power``, 64-174 calls a report), and numba's dispatcher unboxes a
    named tuple slower than arrays (two tuples 1.24 µs a call, their seven arrays 0.48 µs, measured), where
    a call from compiled code, the simulator's, passes either for nothing."""
    n = B.shape[1]
    m = 2 * n
    o = 0
    H = fwork[o : o + m * m].reshape((m, m))
    o += m * m
    A = fwork[o : o + n * n].reshape((n, n))
    o += n * n
    btw = fwork[o : o + 6 * n].reshape((n, 6))
    o += 6 * n
    c0 = fwork[o : o + m]
    o += m
    c = fwork[o : o + m]
    o += m
    d = fwork[o : o + m]
    o += m
    lo = fwork[o : o + m]
    o += m
    hi = fwork[o : o + m]
    o += m
    prev = fwork[o : o + m]
    o += m
    last = fwork[o : o + m]
    o += m
    base = fwork[o : o + m]
    o += m
    best = fwork[o : o + m]
    o += m
    hi0 = fwork[o : o + m]
    o += m
    was = fwork[o : o + m]
    o += m
    keep = fwork[o : o + m]
    o += m
    qp = fwork[o:]
    states = iwork[: 2 * m]
    was_state = iwork[2 * m : 3 * m]
    keep_state = iwork[3 * m : 4 * m]
    qi = iwork[4 * m + 1 :]
    for i in range(n):
        for k in range(6):
            btw[i, k] = B[k, i] * wrench_weights[k]
    trace = 0.0
    for i in range(n):
        for j in range(i + 1):
            s = 0.0
            for k in range(6):
                s += btw[i, k] * B[k, j]
            A[i, j] = s
            A[j, i] = s
        trace += A[i, i]
    eps = regularization * trace / n if trace > 0.0 else regularization
    cmax = 0.0
    for i in range(n):
        s = 0.0
        for k in range(6):
            s += btw[i, k] * tau[k]
        c0[i] = -s
        c0[n + i] = s
        cmax = max(cmax, abs(s))
        lo[i] = 0.0
        lo[n + i] = 0.0
        hi[i] = max(f_max[i], 0.0)
        hi[n + i] = max(-f_min[i], 0.0)
    warm = False
    for k in range(m):
        was[k] = split[k]
        was_state[k] = split_state[k]
        warm = warm or split[k] != 0.0
    # Whether the warm start is the on-search's answer (carried in iwork, as the split is; 0 below unless
    # the on-search wins again).
    incumbent = warm and iwork[4 * m] == 1
    if search:
        iwork[4 * m] = 0
    problem = SplitProblem(
        B,
        wrench_weights,
        tau,
        A,
        c0,
        eps,
        cmax,
        lo,
        hi,
        H,
        c,
        d,
        prev,
        last,
        qp,
        qi,
        max_outer,
        tolerance,
        was,
        warm,
    )
    tables = PowerTables(table_n, table_w, full_n)
    search_work = OffSearchWork(base, best, hi0, states)
    memo = ReweightMemo(memo_keys, memo_splits, memo_states, memo_used, memo_refused, memo_refused_count)
    passes = _reweight(problem, tables, split, split_state, floor_share, memo)
    if passes < 0:
        return passes
    if not search:
        for i in range(n):
            f_out[i] = split[i] - split[n + i]
        return passes
    code = _off_search(problem, tables, split, split_state, search_work, floor_share, memo)
    if code < 0:
        return code
    # The on-search (module doc): a helpful stepped branch the reweighting left off may still pay its way
    # once the others share the load; a second reweighting with a floor under the weights keeps every
    # thruster in play, its traces go through the same off-search, and it wins on a clear saving only.
    if floor_share < ON_FLOOR:
        locked = False
        for k in range(m):
            if split[k] == 0.0 and c0[k] < 0.0 and hi[k] > 0.0:
                locked = locked or start_power(table_n, table_w, full_n, k % n, k // n) > 0.0
        # Hysteresis: a warm start that is the on-search's answer is not a fixed point of the reweighting
        # without the floor, which creeps from it, a little per call, towards idling the branch the floor
        # kept running (the lock-out above), until a call's creep passes the tolerance and the choice
        # flips; where it flips hung on rounding (a 4.80-6.40 W sawtooth on the heavy ROV against 0.4 m/s).
        # So the on-search runs again from its own answer, and keeps it unless the plain reweighting saves
        # ``_SWITCH_SHARE`` of the power.
        if locked or incumbent:
            watts = _split_power(table_n, table_w, split) + _switch_cost(
                table_n, table_w, full_n, split, was, warm
            )
            allowed = _split_miss(B, wrench_weights, tau, split)
            scale = 0.0
            for k in range(6):
                scale = max(scale, abs(tau[k]) * np.sqrt(wrench_weights[k]))
            allowed += _MISS_SHARE * scale
            for k in range(m):
                keep[k] = split[k]
                keep_state[k] = split_state[k]
                split[k] = was[k]
                split_state[k] = was_state[k]
            it = _reweight(problem, tables, split, split_state, ON_FLOOR, memo)
            if it < 0:
                return it
            code = _off_search(problem, tables, split, split_state, search_work, ON_FLOOR, memo)
            if code < 0:
                return code
            on_w = _split_power(table_n, table_w, split) + _switch_cost(
                table_n, table_w, full_n, split, was, warm
            )
            share = _SWITCH_SHARE if incumbent else -_SWITCH_SHARE
            if on_w < (1.0 + share) * watts and _split_miss(B, wrench_weights, tau, split) <= allowed:
                iwork[4 * m] = 1
            else:
                for k in range(m):
                    split[k] = keep[k]
                    split_state[k] = keep_state[k]
    for i in range(n):
        f_out[i] = split[i] - split[n + i]
    return passes


@njit(I8(F2_IN, F1_IN, F8, F1_IN, F1_IN, F1_IN, POWER_TABLES, F1, F1, I1, F1, I1, I8, F8, F8, B1), cache=True)
def allocate_least_power(
    B,
    wrench_weights,
    regularization,
    f_min,
    f_max,
    tau,
    tables,
    f_out,
    split,
    split_state,
    fwork,
    iwork,
    max_outer,
    tolerance,
    floor_share,
    search,
):
    """Allocate τ for least power (module docstring), warm-started from ``split``; write f into ``f_out``.

    Its power tables come as one ``PowerTables`` of read-only arrays whatever the caller (a named tuple's
    fields are not converted like array arguments, so one layout keeps one compiled variant): the
    simulator marks its writable inflow tables read-only in compiled code (``box_qp.read_only``), a
    Python caller builds read-only views (``power_tables``). Its stages take the split problem, the
    off-search's work and the memo as tuples too (``SplitProblem``, ``OffSearchWork``, ``ReweightMemo``,
    built once per call in ``_allocate_least_power``, which stays positional for the report's calls from
    Python, its doc says why); the rest stays positional, as the simulator passes each call a different
    mix of its workspace's arrays (``studio.sim.closed_loop``).

    Parameters
    ----------
    B : (6, N) float
        Allocation matrix.
    wrench_weights : (6,) float
        Diagonal of W, [1, 1, 1, 1/L², 1/L², 1/L²].
    regularization : float
        ε relative to trace(BᵀWB)/N (1e-6 is a good value: small against the wrench, large enough for the
        factorisation).
    f_min, f_max : (N,) float
        Limits (N), f_min ≤ 0 ≤ f_max.
    tau : (6,) float
        Wrench to make.
    tables : PowerTables
        The power tables (module docstring), at the inflow where it matters (``inflow_tables``), read-only.
    f_out : (N,) float
        Out: the thrusts.
    split : (2N,) float
        In: the warm start [x⁺; x⁻] (zeros for a cold start); out: the solution, to warm the next call.
    split_state : (2N,) int64
        The box QP's active set, carried with ``split``.
    fwork, iwork :
        Scratch of ``least_power_fwork_size(N)`` and ``least_power_iwork_size(N)``.
    max_outer : int
        Reweighting passes allowed.
    tolerance : float
        Stop when no thrust moves by more than this share of the largest.
    floor_share : float
        Each weight is taken at no less than this share of the largest thrust (0: at the branch's
        ``_ZERO_SHARE`` of full thrust only). Reweighting drives an idle thruster towards zero and then
        weighs it ever heavier, which may lock out one that would pay its way; a floor of 0.1 keeps every
        thruster in play, at the price of traces on those that should idle (the report tries both).
    search : bool
        Search the on/off choices of the stepped branches (the off- and on-searches, module doc). False
        runs the reweighting alone from the warm start, keeping its choice: a caller that holds the last
        search's answer while the demand barely moves (``studio.sim.closed_loop``) clamps the branches that
        answer had off and passes the floor it was found with (``ON_FLOOR`` where the flag at
        ``on_search_slot`` says the on-search found it; the flag is left as it was).

    Returns
    -------
    int
        The reweighting passes done (≥ 1; ``max_outer`` when it did not settle, the thrusts then being
        the last pass's, which hold the wrench as well as any), or the box QP's negative code on failure.
    """
    n = B.shape[1]
    m = 2 * n
    # No memo (no slots): the simulator's steps each ask a problem of their own.
    return _allocate_least_power(
        B,
        wrench_weights,
        regularization,
        f_min,
        f_max,
        tau,
        tables.table_n,
        tables.table_w,
        tables.full_n,
        f_out,
        split,
        split_state,
        fwork,
        iwork,
        max_outer,
        tolerance,
        floor_share,
        search,
        np.zeros((0, 2 * m + 1), dtype=np.int64),
        np.zeros((0, m)),
        np.zeros((0, m), dtype=np.int64),
        np.zeros(1, dtype=np.int64),
        np.zeros((0, m + 1)),
        np.zeros(1, dtype=np.int64),
    )


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` as a C-contiguous float64 array that cannot be written: a view, so the caller's keeps its flag."""
    view = np.ascontiguousarray(a, dtype=np.float64).view()
    view.flags.writeable = False
    return view


def power_tables(table_n: np.ndarray, table_w: np.ndarray, full_n: np.ndarray) -> PowerTables:
    """The power tables as ``allocate_least_power`` takes them from Python (``PowerTables``: C-contiguous
    float64, read-only views of the arrays given)."""
    return PowerTables(_read_only(table_n), _read_only(table_w), _read_only(full_n))


#: An empty memo per thruster count (no slots: nothing kept), for calls without one.
_NO_MEMO: dict[int, ReweightMemo] = {}


def least_power(
    B: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
    tau: np.ndarray,
    table_n: np.ndarray,
    table_w: np.ndarray,
    full_n: np.ndarray,
    *,
    reference_length_m: float,
    warm_start: np.ndarray | None = None,
    floor_share: float = 0.0,
    memo: ReweightMemo | None = None,
) -> np.ndarray:
    """Return the least-power thrusts (N,) for τ from ``warm_start`` (zeros: cold), the Python face of
    ``allocate_least_power``.

    ``memo`` (``new_reweight_memo``) keeps the reweightings of this problem for later calls on the same one
    (B, τ, tables and reference length; bounds, start and floor may differ): the same answer, bit for bit.

    Raises RuntimeError if the box QP fails, which would be a bug: every weighted problem is strictly convex.
    """
    Bm = np.ascontiguousarray(B, dtype=np.float64)
    n = Bm.shape[1]
    inv_l2 = 1.0 / (reference_length_m * reference_length_m)
    weights = np.array([1.0, 1.0, 1.0, inv_l2, inv_l2, inv_l2])
    f = np.zeros(n)
    split = np.zeros(2 * n)
    if warm_start is not None:
        w0 = np.asarray(warm_start, dtype=np.float64)
        split[:n], split[n:] = np.maximum(w0, 0.0), np.maximum(-w0, 0.0)
    state = np.zeros(2 * n, dtype=np.int64)
    fwork = np.zeros(least_power_fwork_size(n))
    iwork = np.full(least_power_iwork_size(n), -1, dtype=np.int64)
    if memo is None:
        memo = _NO_MEMO[n] if n in _NO_MEMO else _NO_MEMO.setdefault(n, new_reweight_memo(n, 0))
    code = _allocate_least_power(
        Bm,
        weights,
        DEFAULT_REGULARIZATION,
        np.ascontiguousarray(f_min, dtype=np.float64),
        np.ascontiguousarray(f_max, dtype=np.float64),
        np.ascontiguousarray(tau, dtype=np.float64),
        np.ascontiguousarray(table_n, dtype=np.float64),
        np.ascontiguousarray(table_w, dtype=np.float64),
        np.ascontiguousarray(full_n, dtype=np.float64),
        f,
        split,
        state,
        fwork,
        iwork,
        DEFAULT_MAX_OUTER,
        DEFAULT_TOLERANCE,
        float(floor_share),
        True,
        *memo,
    )
    if code < 0:
        raise RuntimeError(f"box QP failed with code {code}; every weighted problem is strictly convex")
    return f
