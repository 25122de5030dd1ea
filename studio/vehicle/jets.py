"""Jets and intakes that hit something: each thruster's jet cast against the hull and the other thrusters.

A thruster pushing forward along its direction d throws its jet along −d and draws water in along +d; in
reverse the two swap, so the ray along +d is both the forward intake and the reverse jet. For every
external thruster both rays are cast from its position (where the thrust acts) against the hull
(``studio.geometry.rays``: closed forms for the parametric hulls, the mesh through ``mesh_queries``), out to
``JET_REACH_D`` propeller diameters; tunnel thrusters are not cast against the hull, whose tunnel carries
their jet by design. Every jet is also checked against every other thruster.

What a hit costs (``studio.physics.interaction``): a jet striking the hull x away at incidence θ leaves its
thruster T/T₀ = 1 − cos²θ·0.75^((x/D)^(2/3)) of that direction's thrust; a thruster standing in another's jet,
x away and φ° off its axis, keeps Dang & Laheij's t_φ (both its directions, as DP capability analyses deduct
the downstream unit when the upstream one may run), unless the hull stands between them (the jet meets the
hull first). Losses under ``NOTICE_LOSS`` (a jet grazing the hull, a thruster far off another's axis) are
neglected: no deduction, no finding, no constraint. The deducted limits are what the allocation matrix's envelope, the N−1 check and the simulator use.

The hull casts are cached per hull and thruster pose, so a drag that moves one thruster recasts only that
thruster's two rays; the thruster–thruster checks are a few vector operations and run every time.
"""

from __future__ import annotations

import functools
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from studio.findings import Finding
from studio.geometry.rays import capsule_entry, ellipsoid_entry, flat_cylinder_entry, mesh_entry
from studio.physics.interaction import jet_pair_losses
from studio.vehicle.catalog import CATALOG
from studio.vehicle.design import Design, Hull
from studio.vehicle.hull_model import HullModel

__all__ = [
    "DEFAULT_PROPELLER_DIAMETER_M",
    "JET_REACH_D",
    "NOTICE_LOSS",
    "JetHit",
    "JetReport",
    "cast_hull",
    "jet_report",
    "jets_of_layout",
    "propeller_diameters",
]

FloatArray = NDArray[np.float64]
#: Jets are followed this many propeller diameters; beyond, a hull hit is not counted (20 D: 1.5 m for a T200).
JET_REACH_D = 20.0
#: Jet losses below this share of thrust are neglected (and raise no finding, and constrain no layout).
NOTICE_LOSS = 0.05
#: Propeller diameter of a thruster with neither its own nor a catalog model's: the T200's.
DEFAULT_PROPELLER_DIAMETER_M = 0.076
_CACHE_SIZE = 4096

Side = Literal["forward", "reverse"]


@dataclass(frozen=True)
class JetHit:
    """One jet that meets something within reach.

    ``side`` is the thrust whose jet it is (``forward``: the jet along −d; ``reverse``: along +d, the
    forward intake). ``target`` is ``hull`` or the other thruster's name; ``angle_deg`` the incidence from
    the hull's normal, or how far off the jet's axis the other thruster stands. ``deducted`` is the
    thruster whose thrust is reduced (the jet's own for the hull, the other one for a thruster) and
    ``thrust_ratio`` what it keeps.
    """

    thruster: str
    side: Side
    target: str
    distance_m: float
    angle_deg: float
    thrust_ratio: float
    deducted: str
    violation_m: float = 0.0
    """This hit's share of ``JetReport.violation_m``."""


@dataclass(frozen=True, eq=False)
class JetReport:
    """Per thruster, the share of forward and reverse thrust its surroundings leave it, and the hits."""

    forward_ratio: FloatArray
    reverse_ratio: FloatArray
    hits: tuple[JetHit, ...]
    violation_m: float
    """How far into obstruction the layout is, m: Σ reach × (loss − ``NOTICE_LOSS``) over the hits, the
    reach being ``JET_REACH_D`` of the jet's propeller diameters. 0 when no jet meets anything; it falls
    continuously to 0 as a jet turns away from what it meets (the optimiser's constraint)."""

    def findings(self) -> list[Finding]:
        """Return one warning per hit, naming the thruster, what its jet hits, and the thrust left."""
        return [_finding(h) for h in self.hits]


def _hull_hits(label: str, diameter_m: float, cast: tuple) -> tuple[float, float, float, tuple[JetHit, ...]]:
    """Return (forward share, reverse share, violation m, hits) of one thruster's two hull casts."""
    shares = [1.0, 1.0]
    violation = 0.0
    hits = []
    reach = JET_REACH_D * diameter_m
    for k, (x_hit, cos, side) in enumerate(((cast[0], cast[1], "forward"), (cast[2], cast[3], "reverse"))):
        if x_hit > reach:
            continue
        ratio = 1.0 - cos * cos * 0.75 ** ((x_hit / diameter_m) ** (2.0 / 3.0))  # interaction.hull_jet_ratio
        if 1.0 - ratio < NOTICE_LOSS:
            continue
        shares[k] = ratio
        excess = reach * (1.0 - ratio - NOTICE_LOSS)
        violation += excess
        angle = math.degrees(math.acos(min(max(cos, 0.0), 1.0)))
        hits.append(JetHit(label, side, "hull", x_hit, angle, ratio, label, excess))  # type: ignore[arg-type]
    return shares[0], shares[1], violation, tuple(hits)


@functools.lru_cache(maxsize=1024)
def _finding(h: JetHit) -> Finding:
    """The warning of one hit (cached: in a drag, the unmoved thrusters' hits repeat exactly)."""
    which = "forward-thrust jet" if h.side == "forward" else "reverse-thrust jet (its intake side)"
    numbers = {"distance_m": h.distance_m, "angle_deg": h.angle_deg, "thrust_ratio": h.thrust_ratio}
    if h.target == "hull":
        return Finding(
            "jet-hits-hull",
            "warning",
            f"the {which} of thruster {h.thruster!r} strikes the hull {h.distance_m * 1e3:.0f} mm away, "
            f"{h.angle_deg:.0f}° from its normal: {h.side} thrust keeps {h.thrust_ratio:.0%}",
            numbers,
            subject=h.thruster,
        )
    return Finding(
        "jet-hits-thruster",
        "warning",
        f"the {which} of thruster {h.thruster!r} reaches thruster {h.target!r} {h.distance_m:.3g} m away, "
        f"{h.angle_deg:.0f}° off its axis: {h.target!r} keeps {h.thrust_ratio:.0%} of its thrust "
        "(Dang & Laheij 2004)",
        numbers,
        subject=h.thruster,
    )


def propeller_diameters(design: Design) -> FloatArray:
    """Return each thruster's propeller diameter (m): its own, its catalog model's, or the default."""
    out = []
    for t in design.thrusters:
        if t.propeller_diameter_m is not None:
            out.append(t.propeller_diameter_m)
        elif t.model in CATALOG:
            out.append(CATALOG[t.model].propeller_diameter_m)
        else:
            out.append(DEFAULT_PROPELLER_DIAMETER_M)
    return np.array(out, dtype=float)


def cast_hull(
    hull: HullModel, origins_m: FloatArray, directions: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Return (entry distance (k,), cos incidence (k,)) of rays into ``hull`` (closed form when there is one)."""
    shape: Hull = hull.hull
    centre = np.asarray(shape.centre_m, dtype=float)
    if shape.semi_axes_m is not None:
        return ellipsoid_entry(centre, np.asarray(shape.semi_axes_m), origins_m, directions)
    if shape.shape == "cylinder" and shape.diameter_m is not None and shape.length_m is not None:
        radius = shape.diameter_m / 2
        if shape.ends == "rounded":
            return capsule_entry(centre, radius, shape.length_m / 2 - radius, origins_m, directions)
        return flat_cylinder_entry(centre, radius, shape.length_m / 2, origins_m, directions)
    return mesh_entry(hull.mesh, origins_m, directions)


#: Per hull, what each thruster pose seen (with its label and diameter) meets: its ``_hull_hits``.
_caches: dict[Hull, OrderedDict[tuple, tuple]] = {}
_cache_lock = threading.Lock()


def clear_cache() -> None:
    """Forget every cached hull cast and finding (the next jet report casts every thruster)."""
    with _cache_lock:
        _caches.clear()
    _finding.cache_clear()


def _cached_hull_hits(
    hull: HullModel,
    poses: list[tuple[tuple, tuple]],
    idx: list[int],
    labels: tuple[str, ...],
    dia: FloatArray,
) -> dict[int, tuple]:
    """Return {thruster: (x forward jet, x reverse jet, ``_hull_hits``)} from the per-pose cache, casting the
    poses it lacks in one call."""
    keys = {i: (poses[i], labels[i], float(dia[i])) for i in idx}
    out: dict[int, tuple] = {}
    with _cache_lock:
        cache = _caches.setdefault(hull.hull, OrderedDict())
        for i, key in keys.items():
            value = cache.get(key)
            if value is not None:
                cache.move_to_end(key)
                out[i] = value
    missing = [i for i in idx if i not in out]
    if not missing:
        return out
    p = np.array([poses[i][0] for i in missing], dtype=float)
    d = np.array([poses[i][1] for i in missing], dtype=float)
    x_arr, c_arr = cast_hull(hull, np.vstack([p, p]), np.vstack([-d, d]))
    x, c = (
        np.asarray(x_arr).tolist(),
        np.asarray(c_arr).tolist(),
    )  # Python floats, the same values, without a numpy scalar each
    k = len(missing)
    with _cache_lock:
        cache = _caches.setdefault(hull.hull, OrderedDict())
        for m, i in enumerate(missing):
            cast = (x[m], c[m], x[k + m], c[k + m])
            out[i] = cache[keys[i]] = (cast[0], cast[2], _hull_hits(labels[i], float(dia[i]), cast))
        while len(cache) > _CACHE_SIZE:
            cache.popitem(last=False)
        while len(_caches) > 64:
            _caches.pop(next(iter(_caches)))
    return out


def jets_of_layout(
    hull: HullModel,
    positions_m: FloatArray,
    directions: FloatArray,
    diameters_m: FloatArray,
    external: NDArray[np.bool_],
    names: tuple[str, ...] | None = None,
    *,
    poses: list[tuple[tuple, tuple]] | None = None,
) -> JetReport:
    """Return the jet report of thrusters at ``positions_m`` (N, 3) pushing along unit ``directions`` (N, 3).

    ``external`` marks the thrusters cast against the hull; ``names`` label the hits (indices otherwise).
    ``poses`` — each thruster's (position, direction) as the design's tuples — turns on the per-pose cache of
    the hull casts (the analysis: between drags most poses repeat); the optimiser's candidates rarely
    repeat, so without it all thrusters are cast in one vectorised call.
    """
    p = np.ascontiguousarray(positions_m, dtype=np.float64).reshape(-1, 3)
    d = np.ascontiguousarray(directions, dtype=np.float64).reshape(-1, 3)
    n = len(p)
    dia = np.ascontiguousarray(diameters_m, dtype=np.float64)
    label = names if names is not None else tuple(str(i) for i in range(n))
    fwd = [1.0] * n
    rev = [1.0] * n
    hits: list[JetHit] = []
    violation = 0.0

    # Jets against the hull: column 0 the forward jet (−d), column 1 the reverse jet (+d).
    idx = [i for i in range(n) if external[i]]
    found_hull: dict[int, tuple] = {}
    if idx:
        if poses is not None:
            found_hull = _cached_hull_hits(hull, poses, idx, label, dia)
        else:
            x_arr, c_arr = cast_hull(hull, np.vstack([p[idx], p[idx]]), np.vstack([-d[idx], d[idx]]))
            x, c = np.asarray(x_arr).tolist(), np.asarray(c_arr).tolist()
            k = len(idx)
            for m, i in enumerate(idx):
                cast = (x[m], c[m], x[k + m], c[k + m])
                found_hull[i] = (cast[0], cast[2], _hull_hits(label[i], float(dia[i]), cast))
    xs = np.full((n, 2), np.inf)
    for i in sorted(found_hull):  # thruster order, however the cache answered
        x0, x1, (share_f, share_r, v, mine) = found_hull[i]
        xs[i, 0], xs[i, 1] = x0, x1
        fwd[i] *= share_f
        rev[i] *= share_r
        violation += v
        hits.extend(mine)

    # Jets against the other thrusters (Dang & Laheij 2004, compiled: every pair on every drag).
    if n > 1:
        size = n * n
        ii, jj = np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64)
        ratio, dist, phi = np.empty(size), np.empty(size), np.empty(size)
        reverse = np.empty(size, dtype=np.int64)
        found = jet_pair_losses(p, d, dia, xs, NOTICE_LOSS, ii, jj, ratio, dist, phi, reverse)
        for m in range(found):
            i, j, r = int(ii[m]), int(jj[m]), float(ratio[m])
            fwd[j] *= r
            rev[j] *= r
            share = JET_REACH_D * float(dia[i]) * (1.0 - r - NOTICE_LOSS)
            violation += share
            side: Side = "reverse" if reverse[m] else "forward"
            hits.append(JetHit(label[i], side, label[j], float(dist[m]), float(phi[m]), r, label[j], share))
    forward_ratio = np.array(fwd)
    reverse_ratio = np.array(rev)
    for arr in (forward_ratio, reverse_ratio):
        arr.setflags(write=False)
    return JetReport(forward_ratio, reverse_ratio, tuple(hits), violation)


def jet_report(design: Design, hull: HullModel) -> JetReport:
    """Return the jet report of ``design``'s thrusters on its hull (casts cached per hull and pose)."""
    thrusters = design.thrusters
    return jets_of_layout(
        hull,
        np.array([t.position_m for t in thrusters], dtype=float),
        np.array([t.direction for t in thrusters], dtype=float),
        propeller_diameters(design),
        np.array([t.mount == "external" for t in thrusters]),
        design.thruster_names,
        poses=[(t.position_m, t.direction) for t in thrusters],
    )
