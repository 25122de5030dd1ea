"""Rigid-body mass matrix about the body origin (Fossen 2021, §3.3; the paper's Eq. 1)."""

from __future__ import annotations

import numpy as np

__all__ = ["inertia_about_origin", "rigid_body_mass_matrix", "skew"]


_EYE3 = np.eye(3)
_EYE3.setflags(write=False)


def skew(v: np.ndarray) -> np.ndarray:
    """Return the (3, 3) skew-symmetric matrix S(v) with S(v)·w = v × w (Fossen 2021, Eq. 2.10)."""
    # As Python floats: numpy makes the matrix of nine of them several times faster than of numpy scalars,
    # and negating either is the same exact sign flip.
    x, y, z = np.asarray(v, dtype=float).tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def inertia_about_origin(mass_kg: float, cg_m: np.ndarray, inertia_cg_kg_m2: np.ndarray) -> np.ndarray:
    """Return the (3, 3) inertia about the body origin: I_b = I_g − m·S(r_g)² (parallel axes)."""
    s = skew(cg_m)
    return np.asarray(inertia_cg_kg_m2, dtype=float) - mass_kg * (s @ s)


def rigid_body_mass_matrix(mass_kg: float, cg_m: np.ndarray, inertia_cg_kg_m2: np.ndarray) -> np.ndarray:
    """Return the (6, 6) M_RB about the body origin with the CG at ``cg_m``.

    M_RB = [[m·I₃, −m·S(r_g)], [m·S(r_g), I_b]] (Fossen 2021, Eq. 3.44). The paper's Eq. 1 is the
    same matrix written out; its printed signs of the m·y_G terms are typographical slips.
    """
    s = skew(cg_m)
    m = np.empty((6, 6))
    m[:3, :3] = mass_kg * _EYE3
    m_s = mass_kg * s
    m[:3, 3:] = -m_s  # (−m)·s and −(m·s) are the same numbers: negation is exact
    m[3:, :3] = m_s
    # I_b = I_g − m·S(r_g)², as inertia_about_origin, with the one S(r_g).
    m[3:, 3:] = np.asarray(inertia_cg_kg_m2, dtype=float) - mass_kg * (s @ s)
    return m
