"""The Myring hull: the torpedo profile of REMUS and most survey AUVs, with its exact integrals.

Myring (1976) joins an elliptic-power nose, a parallel mid-body and a cubic tail that ends in a point
at a chosen half-angle. Measured from the nose tip ``s`` aft, with ``R = d/2``:

* nose, 0 ≤ s ≤ a: r = R·[1 − ((s − a)/a)²]^(1/n);
* mid-body, a ≤ s ≤ a + b: r = R;
* tail, ξ = s − a − b in [0, c]: r = R − K·ξ² + L·ξ³, K = 3R/c² − tanθ/c, L = 2R/c³ − tanθ/c²
  (that is, Myring's d/2 − (3d/(2c²) − tanθ/c)·ξ² + (d/c³ − tanθ/c²)·ξ³).

The tail meets the mid-body with zero slope and the axis at ``−tanθ``; it stays between the axis and
the mid-body radius exactly when ``0 ≤ tanθ ≤ 3R/c`` (K ≥ 0), which is checked. Volume, centre of
buoyancy, side area and its centroid are closed forms: the nose's integrals are Beta functions,
∫₀¹ (1 − t²)^k dt = √π·Γ(k + 1) / (2·Γ(k + 3/2)), and the tail's are polynomials. Every mesh and number
here is placed as the other parametric hulls are: body x forward, the volume centroid at the origin.

Sources: Myring, D. F. (1976), "A theoretical study of body drag in subcritical axisymmetric flow",
*Aeronautical Quarterly* 27(3), 186–194; Prestero, T. (2001), *Verification of a six-degree of freedom
simulation model for the REMUS autonomous underwater vehicle*, MIT/WHOI thesis, §3.1 (REMUS 100: a
0.191, b 0.654, c 0.541, d 0.191 m, n 2, θ 25°).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

from studio.errors import DesignError

__all__ = ["MyringShape", "myring_mesh", "myring_profile_xr"]

#: A nose exponent outside this range is a typing slip: n = 1 is an ellipse's square root (sharp), n = 2
#: the classic elliptic nose, larger n ever blunter; Myring's study spans 1–5.
NOSE_EXPONENT_RANGE = (0.5, 10.0)


def _beta_integral(k: float) -> float:
    """Return ∫₀¹ (1 − t²)^k dt = √π·Γ(k + 1) / (2·Γ(k + 3/2)) for k > −1."""
    return 0.5 * math.sqrt(math.pi) * math.exp(math.lgamma(k + 1.0) - math.lgamma(k + 1.5))


def _length(field: str, value: float, *, allow_zero: bool = False) -> float:
    number = float(value)
    if not math.isfinite(number) or number < 0.0 or (number == 0.0 and not allow_zero):
        bound = "≥ 0" if allow_zero else "> 0"
        raise DesignError(field, f"must be a finite length {bound} m, got {value!r}")
    return number


@dataclass(frozen=True)
class MyringShape:
    """A Myring profile: nose ``a``, mid-body ``b``, tail ``c`` and diameter ``d`` in metres, nose
    exponent ``n`` and tail half-angle ``θ`` in radians (field names as in the design's hull)."""

    nose_length_m: float
    mid_length_m: float
    tail_length_m: float
    diameter_m: float
    nose_exponent: float
    tail_half_angle_rad: float

    def __post_init__(self) -> None:
        _length("nose_length_m", self.nose_length_m)
        _length("mid_length_m", self.mid_length_m, allow_zero=True)
        _length("tail_length_m", self.tail_length_m)
        _length("diameter_m", self.diameter_m)
        low, high = NOSE_EXPONENT_RANGE
        n = float(self.nose_exponent)
        if not (math.isfinite(n) and low <= n <= high):
            raise DesignError(
                "nose_exponent", f"must be between {low:g} and {high:g}, got {self.nose_exponent!r}"
            )
        theta = float(self.tail_half_angle_rad)
        steepest = math.atan(1.5 * self.diameter_m / self.tail_length_m)
        if not (math.isfinite(theta) and 0.0 <= theta <= steepest):
            raise DesignError(
                "tail_half_angle_rad",
                f"must be between 0 and {steepest:.4g} rad ({math.degrees(steepest):.1f}°) for a tail "
                f"{self.tail_length_m:g} m long and {self.diameter_m:g} m across — a steeper tail would bulge "
                f"out past the mid-body (tan θ ≤ 3·(d/2)/c), got {self.tail_half_angle_rad!r}",
            )

    # -- the profile --------------------------------------------------------------------------------
    @property
    def length_m(self) -> float:
        """Overall length a + b + c."""
        return self.nose_length_m + self.mid_length_m + self.tail_length_m

    @property
    def _tail_coefficients(self) -> tuple[float, float, float]:
        radius = 0.5 * self.diameter_m
        c = self.tail_length_m
        tan_theta = math.tan(self.tail_half_angle_rad)
        return radius, 3.0 * radius / c**2 - tan_theta / c, 2.0 * radius / c**3 - tan_theta / c**2

    def radius_m(self, s_m: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Return the radius at distances ``s_m`` aft of the nose tip (0 outside the body)."""
        s = np.asarray(s_m, dtype=float)
        a, b, c = self.nose_length_m, self.mid_length_m, self.tail_length_m
        radius, k, ell = self._tail_coefficients
        t = np.clip((a - s) / a, 0.0, 1.0)
        nose = radius * np.power(np.clip(1.0 - t * t, 0.0, 1.0), 1.0 / self.nose_exponent)
        xi = np.clip(s - a - b, 0.0, c)
        tail = np.maximum(radius - k * xi**2 + ell * xi**3, 0.0)
        r = np.where(s < a, nose, np.where(s <= a + b, radius, tail))
        return np.where((s < 0.0) | (s > a + b + c), 0.0, r)

    # -- exact integrals ----------------------------------------------------------------------------
    def _tail_power_moments(self, power: int) -> tuple[float, float]:
        """Return (∫₀ᶜ r^p dξ, ∫₀ᶜ ξ·r^p dξ) of the tail's polynomial r(ξ) for p = 1 or 2, exactly."""
        radius, k, ell = self._tail_coefficients
        poly = np.polynomial.Polynomial([radius, 0.0, -k, ell]) ** power
        c = self.tail_length_m
        area = poly.integ()(c) - poly.integ()(0.0)
        moment_poly = (poly * np.polynomial.Polynomial([0.0, 1.0])).integ()
        return float(area), float(moment_poly(c) - moment_poly(0.0))

    def _moments(self, power: int) -> tuple[float, float]:
        """Return (∫ r^p ds, ∫ s·r^p ds) over the whole body, s from the nose tip, p = 1 or 2."""
        a, b = self.nose_length_m, self.mid_length_m
        radius = 0.5 * self.diameter_m
        k = power / self.nose_exponent
        # Nose: s = a·(1 − t), ds = −a·dt, r^p = R^p·(1 − t²)^k; ∫₀¹ t·(1 − t²)^k dt = 1 / (2(k + 1)).
        nose_area = radius**power * a * _beta_integral(k)
        nose_moment = radius**power * a * a * (_beta_integral(k) - 0.5 / (k + 1.0))
        mid_area = radius**power * b
        mid_moment = mid_area * (a + 0.5 * b)
        tail_area, tail_moment_local = self._tail_power_moments(power)
        tail_moment = (a + b) * tail_area + tail_moment_local
        return nose_area + mid_area + tail_area, nose_moment + mid_moment + tail_moment

    @property
    def volume_m3(self) -> float:
        """Displaced volume π·∫r² ds (exact)."""
        return math.pi * self._moments(2)[0]

    @property
    def centroid_from_nose_m(self) -> float:
        """Distance of the volume centroid (the centre of buoyancy) aft of the nose tip (exact)."""
        area, moment = self._moments(2)
        return moment / area

    @property
    def side_area_m2(self) -> float:
        """Shadow area seen from the side (or from above): 2·∫r ds (exact)."""
        return 2.0 * self._moments(1)[0]

    @property
    def side_centroid_from_nose_m(self) -> float:
        """Distance of the side shadow's centroid — the centre of cross-flow drag — aft of the nose tip."""
        area, moment = self._moments(1)
        return moment / area

    def projected_areas_m2(self) -> NDArray[np.float64]:
        """Return the shadow areas for flow along body x, y and z: π·R², then the side area twice."""
        side = self.side_area_m2
        return np.array([math.pi * (0.5 * self.diameter_m) ** 2, side, side])

    def body_x_m(self, s_m: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Return body x (forward, volume centroid at 0) of points ``s_m`` aft of the nose tip."""
        return self.centroid_from_nose_m - np.asarray(s_m, dtype=float)


def _stations_from_nose(shape: MyringShape, *, panel_m: float) -> NDArray[np.float64]:
    """Stations along the body, clustered at the nose and the tail's tip, about ``panel_m`` apart."""
    a, b, c = shape.nose_length_m, shape.mid_length_m, shape.tail_length_m
    radius = 0.5 * shape.diameter_m
    # The nose is an arc of length ~ (a + R)·π/4: even steps in the elliptic angle put stations close
    # where the radius turns fastest (the blunt tip).
    n_nose = max(6, math.ceil(0.5 * math.pi * max(a, radius) / panel_m))
    angle = np.linspace(0.0, 0.5 * math.pi, n_nose + 1)
    nose = a * (1.0 - np.sin(angle))[::-1]  # 0 at the tip … a
    n_mid = max(1, math.ceil(b / panel_m)) if b > 0.0 else 0
    mid = a + np.linspace(0.0, b, n_mid + 1)[1:] if n_mid else np.zeros(0)
    n_tail = max(6, math.ceil(c / panel_m))
    tail = a + b + c * np.sin(0.5 * math.pi * np.linspace(0.0, 1.0, n_tail + 1))[1:]
    return np.concatenate([np.sort(nose), mid, tail])


def myring_profile_xr(shape: MyringShape, *, panel_m: float) -> NDArray[np.float64]:
    """Return the meridian (x, r) in body x (centroid at 0) from the tail's tip to the nose tip.

    ``x`` does not decrease along the rows (the order :func:`studio.physics.bem.added_mass_bem_axisymmetric`
    takes); both poles have r = 0.
    """
    if not (math.isfinite(panel_m) and panel_m > 0.0):
        raise ValueError(f"panel_m must be positive, got {panel_m}")
    s = _stations_from_nose(shape, panel_m=panel_m)
    r = shape.radius_m(s)
    # A pointed nose (n ≤ 1) or a level tail (θ = 0) closes on the axis so gently that the stations next to
    # a pole can sit a fraction of a millimetre off it: rings that small make slivers of near-zero area that
    # break the mesh. Keep the poles and the rings at least a tenth of a panel across (what is left out is
    # a cone holding ~1e-7 of the volume).
    keep = np.ones(len(s), dtype=bool)
    keep[1:-1] = r[1:-1] > 0.1 * panel_m
    s, r = s[keep], r[keep]
    r[0] = 0.0
    r[-1] = 0.0
    points = np.column_stack([shape.body_x_m(s), r])[::-1]
    return np.ascontiguousarray(points)


def myring_mesh(shape: MyringShape, *, sections: int = 64, panel_m: float | None = None) -> trimesh.Trimesh:
    """Build a watertight mesh of the Myring body of revolution, centroid at the origin, axis along x.

    Parameters
    ----------
    shape : MyringShape
        The profile.
    sections : int
        Facets around the circumference (at least 8).
    panel_m : float, optional
        Station spacing along the body; by default a 64th of the overall length.
    """
    if sections < 8:
        raise DesignError("sections", f"must be at least 8, got {sections}")
    profile = myring_profile_xr(shape, panel_m=panel_m or shape.length_m / 64.0)
    # trimesh revolves a (radius, height) line about +z; the profile runs from the tail (x low) to the
    # nose, so height = x and a quarter turn about +y then lays +z on +x.
    line = np.column_stack([profile[:, 1], profile[:, 0]])
    mesh = trimesh.creation.revolve(line, sections=int(sections))
    mesh.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2.0, [0.0, 1.0, 0.0]))
    mesh.merge_vertices()
    mesh.remove_unreferenced_vertices()
    if mesh.volume < 0.0:
        mesh.invert()
    return mesh
