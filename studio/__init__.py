"""AUV Studio: hull and thruster layout design for hovering (6-DoF) AUVs."""

from __future__ import annotations

__version__ = "0.1.0"

from studio._numba_cache import drop_stale_numba_cache as _drop_stale_numba_cache

_drop_stale_numba_cache()
