"""Design sweeps: evaluate a grid or a random sample of variants of one design, in parallel or serially.

``spec`` reads what to vary, ``variants`` makes each variant's design (checked like a designer's file),
``metrics`` reduces an analysed variant to one row of figures, ``run`` scores them all through an
``Evaluator`` and ``report`` writes the offline HTML page. ``spec.load_sweep_spec`` reads a spec file.
"""

from __future__ import annotations

from studio.sweep.metrics import KEY_METRICS, METRIC_COLUMNS, KeyMetric, variant_metrics
from studio.sweep.run import SweepResult, evaluate_variant, run_sweep
from studio.sweep.spec import (
    MAX_VARIANTS,
    SweepRange,
    SweepSpec,
    SweepVariable,
    Variant,
    load_sweep_spec,
    sweep_spec_from_dict,
)
from studio.sweep.variants import pinned_base, variant_design, variants

__all__ = [
    "KEY_METRICS",
    "MAX_VARIANTS",
    "METRIC_COLUMNS",
    "KeyMetric",
    "SweepRange",
    "SweepResult",
    "SweepSpec",
    "SweepVariable",
    "Variant",
    "evaluate_variant",
    "load_sweep_spec",
    "pinned_base",
    "run_sweep",
    "sweep_spec_from_dict",
    "variant_design",
    "variant_metrics",
    "variants",
]
