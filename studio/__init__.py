"""AUV Studio: hull and thruster layout design for hovering (6-DoF) AUVs."""

from __future__ import annotations

__version__ = "0.1.0"
