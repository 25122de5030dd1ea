"""Design sweeps, the variants: the grid or the random draws of a spec, and the design each one makes.

Every variant is made by editing the base design's data (the design as ``design_to_dict`` writes it, every
field explicit) and reading it back through the normal loader and hull checks, so a variant is validated
exactly like a designer's file.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from studio.io.design_yaml import design_from_dict, design_to_dict
from studio.sweep.spec import SweepSpec, SweepVariable, Variant
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Design

__all__ = ["checked_design", "pinned_base", "variant_data", "variant_design", "variants"]

# ----------------------------------------------------------------------------------------------------
# Variants.


def variants(spec: SweepSpec) -> list[Variant]:
    """Return the sweep's variants: the grid in row-major order, or ``samples`` seeded random draws.

    Random draws are made variable by variable (all samples of the first, then of the second, ...), so
    adding a variable at the end of a spec leaves the earlier variables' draws as they were.
    """
    if spec.mode == "grid":
        combos = itertools.product(*(v.grid_values() for v in spec.variables))
        return [Variant(i, tuple(c)) for i, c in enumerate(combos)]
    rng = np.random.default_rng(spec.seed)
    columns = [v.sample(rng, spec.draws) for v in spec.variables]
    return [Variant(i, tuple(c)) for i, c in enumerate(zip(*columns))]


def _rotate(d: Sequence[float], axis: str, angle_rad: float) -> list[float]:
    """Turn vector ``d`` right-handedly about body axis ``axis`` (the elementary rotations, Fossen 2021 §2.2)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    x, y, z = (float(v) for v in d)
    if axis == "x":
        return [x, c * y - s * z, s * y + c * z]
    if axis == "y":
        return [c * x + s * z, y, -s * x + c * z]
    return [c * x - s * y, s * x + c * y, z]


def _set(data: Any, path: tuple[str | int, ...], value: float) -> None:
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def variant_data(
    base: dict[str, Any], variables: Sequence[SweepVariable], variant: Variant
) -> dict[str, Any]:
    """Return the design data of ``variant``: fields and angles in spec order, then the thruster count."""
    data = copy.deepcopy(base)
    data["name"] = f"{base['name']} (variant {variant.index})"
    keep = None
    for var, value in zip(variables, variant.values):
        if var.kind == "field":
            _set(data, var.path, float(value))
        elif var.kind == "thruster_angle":
            if var.axis is None:
                raise ValueError(f"variable {var.name} turns thrusters about no axis")
            angle = math.radians(float(value))
            for t in data["thrusters"]:
                if t["name"] in var.thrusters:
                    sign = -1.0 if var.mirror and t["position_m"][1] < 0.0 else 1.0
                    t["direction"] = _rotate(t["direction"], var.axis, sign * angle)
        else:
            keep = int(value)
    if keep is not None:
        data["thrusters"] = data["thrusters"][:keep]
    return data


def checked_design(data: dict[str, Any]) -> Design:
    from studio.vehicle.checks import check_design

    design = design_from_dict(data)
    check_design(design)
    return design


def pinned_base(spec: SweepSpec) -> dict[str, Any]:
    """Return the base design's data with its reference length L written out.

    σ_min and the condition number are taken on the moment-scaled matrix, and L defaults to half the hull's
    largest extent; left to default, a longer hull would look worse-conditioned only because L grew. Every
    variant therefore keeps the base's L (a variable on ``analysis.reference_length_m`` still sets it).
    """
    base = spec.base_design
    if base.analysis.reference_length_m is None:
        length = analyze(base).reference_length_m
        base = dataclasses.replace(
            base, analysis=dataclasses.replace(base.analysis, reference_length_m=length)
        )
    return design_to_dict(base)


def variant_design(spec: SweepSpec, variant: Variant) -> Design:
    """Return the design of ``variant`` (checked like a design file); DesignError if it is invalid."""
    return checked_design(variant_data(pinned_base(spec), spec.variables, variant))
