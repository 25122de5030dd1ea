"""``px4``: PX4 control-allocation geometry as a QGroundControl parameter file (``.params``).

What PX4 reads (``PX4/PX4-Autopilot`` ``src/modules/control_allocator/module.yaml``): ``CA_ROTOR_COUNT``;
per rotor i (from 0) ``CA_ROTORi_PX/PY/PZ`` — the position along the body axes (m), ``CA_ROTORi_AX/AY/AZ``
— the thrust axis ("only the direction is considered"), ``CA_ROTORi_CT`` — thrust = CT·u² for the output
u, ``CA_ROTORi_KM`` — reaction torque = KM·thrust; ``CA_R_REV`` — a bitmask of bidirectional motors;
``CA_AIRFRAME`` 7 — "Motors (6DOF)". PX4's body frame is FRD like ours, and its allocation takes moments
about the centre of gravity, so positions are written relative to the CG, not the body origin.

QGroundControl loads lines ``<vehicle id> <component id> <name> <value> <type>`` separated by tabs, with
``#`` comment lines; type 6 is MAV_PARAM_TYPE_INT32, 9 is MAV_PARAM_TYPE_REAL32.
"""

from __future__ import annotations

import numpy as np

from studio.errors import DesignError
from studio.io.exports.limits import ExportLimits, export_limits
from studio.vehicle.analysis import Analysis

__all__ = ["CA_AIRFRAME_6DOF", "PX4_MAX_ROTORS", "px4_parameters", "px4_params"]

#: ``CA_AIRFRAME`` value "Motors (6DOF)".
CA_AIRFRAME_6DOF = 7
#: Rotors the control allocator takes (``__max_num_mc_motors`` in its module.yaml, 12 in current PX4;
#: older releases take 8).
PX4_MAX_ROTORS = 12
_INT32, _REAL32 = 6, 9


def px4_parameters(
    analysis: Analysis, *, limits: ExportLimits | None = None
) -> list[tuple[str, float | int, int]]:
    """Return (name, value, MAVLink type) for the vehicle's control-allocation parameters."""
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    n = len(design.thrusters)
    if n > PX4_MAX_ROTORS:
        raise DesignError(
            "thrusters", f"has {n} thrusters; PX4's control allocator takes at most {PX4_MAX_ROTORS} rotors"
        )
    cg = np.asarray(analysis.mass.centre_of_gravity_m, dtype=float)
    reversible = sum(1 << i for i in range(n) if lim.reverse_n[i] > 0.0)
    params: list[tuple[str, float | int, int]] = [
        ("CA_AIRFRAME", CA_AIRFRAME_6DOF, _INT32),
        ("CA_ROTOR_COUNT", n, _INT32),
        ("CA_R_REV", reversible, _INT32),
    ]
    for i, t in enumerate(design.thrusters):
        position = np.asarray(t.position_m, dtype=float) - cg
        for axis, value in zip("XYZ", position):
            params.append((f"CA_ROTOR{i}_P{axis}", float(value) + 0.0, _REAL32))
        for axis, value in zip("XYZ", t.direction):
            params.append((f"CA_ROTOR{i}_A{axis}", float(value) + 0.0, _REAL32))
        params.append((f"CA_ROTOR{i}_CT", float(lim.forward_n[i]), _REAL32))
        params.append((f"CA_ROTOR{i}_KM", 0.0, _REAL32))
    return params


def px4_params(analysis: Analysis, *, limits: ExportLimits | None = None) -> bytes:
    """Return the QGroundControl parameter file (tab-separated, ``#`` comments)."""
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    cg = analysis.mass.centre_of_gravity_m
    lines = [
        f"# PX4 control allocation for {design.name!r}, written by AUV Studio.",
        "# Body frame FRD; CA_ROTORi_P* are positions relative to the centre of gravity",
        f"# ({', '.join(f'{v:.6g}' for v in cg)} m from the body origin, {design.body_origin}).",
        "# CA_ROTORi_CT = the thruster's forward limit (N at full output); PX4 treats a bidirectional motor",
        "# as symmetric, so a thruster weaker in reverse gives less there than PX4 expects.",
        "# CA_ROTORi_KM = 0: the design holds no propeller reaction torque.",
        f"# {lim.note()}.",
        *(f"# rotor {i}: {t.name}" for i, t in enumerate(design.thrusters)),
        "#",
        "# Vehicle-Id\tComponent-Id\tName\tValue\tType",
    ]
    for name, value, kind in px4_parameters(analysis, limits=lim):
        text = str(value) if kind == _INT32 else f"{value:.9g}"
        lines.append(f"1\t1\t{name}\t{text}\t{kind}")
    return ("\n".join(lines) + "\n").encode("utf-8")
