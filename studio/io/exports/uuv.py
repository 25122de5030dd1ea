"""uuv_simulator's thruster manager (ROS 1): ``tam-yaml`` (its ``TAM.yaml``) and ``thruster-manager``
(its ``thruster_manager.yaml``), both in ROS's body frame FLU.

Facts from ``uuvsimulator/uuv_simulator`` (``uuv_control/uuv_thruster_manager``): ``thruster_manager.py``
reads the private parameter ``~tam`` into ``numpy.array(tam)`` (6 rows x, y, z, roll, pitch, yaw; one
column per thruster) and the mapping ``thruster_manager`` with ``tf_prefix``, ``base_link``,
``thruster_topic_prefix``, ``thruster_topic_suffix``, ``thruster_frame_base``, ``max_thrust`` (a number,
or a list with one entry per thruster: each thrust is clipped to ±max_thrust[i]), ``timeout``,
``update_rate``, ``conversion_fcn`` and ``conversion_fcn_params``; ``models/thruster_custom.py`` turns a
thrust into a command with ``numpy.interp(thrust, output, input)`` over the sample lists ``input`` and
``output``, so a curve through (−1, −reverse), (0, 0), (1, forward) carries asymmetric limits exactly.
"""

from __future__ import annotations

import numpy as np
import yaml

from studio.io.exports.frames import WRENCH_FRD_TO_FLU, clean
from studio.io.exports.limits import ExportLimits, export_limits
from studio.vehicle.analysis import Analysis

__all__ = ["UUV_COMMAND_SAMPLES", "tam_flu", "uuv_tam_yaml", "uuv_thruster_manager_yaml"]

#: Normalised thruster command samples (−1 = full reverse, +1 = full forward) of the thrust curve that
#: the thruster manager (``conversion_fcn: custom``) and the URDF's thruster plugins (``LinearInterp``)
#: share, so both ends agree on what a command means.
UUV_COMMAND_SAMPLES = (-1.0, 0.0, 1.0)


def tam_flu(analysis: Analysis) -> np.ndarray:
    """Return the thruster allocation matrix (6, N) in ROS's FLU body frame: WRENCH_FRD_TO_FLU · B."""
    return WRENCH_FRD_TO_FLU @ np.asarray(analysis.allocation_matrix, dtype=float)


def uuv_tam_yaml(analysis: Analysis, *, limits: ExportLimits | None = None) -> bytes:
    """Return a uuv_simulator ``TAM.yaml``: ``tam:`` with rows x, y, z, roll, pitch, yaw (FLU), N columns.

    The thruster manager (``uuv_thrusters/thruster_manager.py``) reads the private parameter ``~tam``
    into ``numpy.array(tam)`` and takes the number of thrusters from its columns; column i drives the
    topic ``<thruster_topic_prefix><i><thruster_topic_suffix>``, so the columns are in the design's
    thruster order, listed in the comment header. Moments are about the body origin, which must be
    the origin of the vehicle's ``base_link`` frame.
    """
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    tam = tam_flu(analysis)
    lines = [
        f"# Thruster allocation matrix of {design.name!r}, written by AUV Studio for uuv_simulator's",
        "# uuv_thruster_manager (load it as the thruster_allocator node's private parameter ~tam).",
        "# Frame: ROS body frame FLU (REP 103: x forward, y left, z up) = diag(1, -1, -1) * the studio's FRD.",
        "# Rows: x, y, z force (N per N of thrust); roll, pitch, yaw moment (N*m per N) about the body",
        f"# origin ({design.body_origin}), which must be the origin of base_link.",
        "# Columns (thruster index i -> <thruster_topic_prefix>i<thruster_topic_suffix>):",
    ]
    for i, t in enumerate(design.thrusters):
        fwd, rev = float(lim.forward_n[i]), float(lim.reverse_n[i])
        lines.append(f"#   {i}: {t.name} (max {fwd:.4g} N forward, {rev:.4g} N reverse)")
    lines.append(f"# {lim.note()}.")
    body = yaml.safe_dump(
        {"tam": [[clean(v) for v in row] for row in tam]}, default_flow_style=None, sort_keys=False
    )
    return ("\n".join(lines) + "\n" + body).encode("utf-8")


def thrust_samples(max_forward_n: float, max_reverse_n: float) -> list[float]:
    """Return the thrust (N) at each of UUV_COMMAND_SAMPLES: −reverse, 0, +forward."""
    return [clean(-max_reverse_n), 0.0, clean(max_forward_n)]


def uuv_thruster_manager_yaml(analysis: Analysis, *, limits: ExportLimits | None = None) -> bytes:
    """Return uuv_simulator's ``thruster_manager.yaml`` for this design (beside ``TAM.yaml``).

    ``max_thrust`` lists each thruster's forward limit (the manager clips ±max_thrust[i]); the
    ``custom`` conversion interpolates a normalised command in −1…+1 from the thrust, through
    −reverse, 0 and +forward, so a thrust beyond the reverse limit ends at −1 (full reverse). The same
    curve is in the URDF export's thruster plugins (``LinearInterp``), so both ends agree. The limits
    are ``limits`` (default: the analysis's, ``export_limits``).
    """
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    params = [
        {
            "input": list(UUV_COMMAND_SAMPLES),
            "output": thrust_samples(float(fwd), float(rev)),
        }
        for fwd, rev in zip(lim.forward_n, lim.reverse_n)
    ]
    config = {
        "thruster_manager": {
            "tf_prefix": "",
            "base_link": "base_link",
            "thruster_topic_prefix": "thrusters/",
            "thruster_topic_suffix": "/input",
            "thruster_frame_base": "thruster_",
            "max_thrust": [clean(float(v)) for v in lim.forward_n],
            "timeout": -1,
            "update_rate": 50,
            "conversion_fcn": ["custom"] * len(design.thrusters),
            "conversion_fcn_params": params,
        }
    }
    lines = [
        f"# uuv_simulator thruster manager configuration of {design.name!r}, written by AUV Studio.",
        "# Pair it with the tam-yaml export (TAM.yaml, FLU) and the urdf export (links thruster_<i>).",
        "# max_thrust: each thruster's forward limit in N (the manager clips each thrust to +/-max_thrust[i]).",
        "# conversion_fcn custom: command = interp(thrust, output, input), a normalised command in -1..+1;",
        "# output runs from -reverse to +forward, so the asymmetric limits are carried exactly.",
        f"# {lim.note()}.",
        "# Set tf_prefix to the vehicle's namespace (with a trailing '/') when it is spawned in one.",
    ]
    for i, t in enumerate(design.thrusters):
        lines.append(f"#   thruster_{i}: {t.name}")
    body = yaml.safe_dump(config, default_flow_style=None, sort_keys=False)
    return ("\n".join(lines) + "\n" + body).encode("utf-8")
