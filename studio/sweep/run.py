"""Design sweeps, the run: score every variant through an Evaluator and collect the rows.

Variants are scored through :class:`studio.parallel.Evaluator` (serially, on a local Dask cluster or on
the designer's own) by one pure module-level function, ``evaluate_variant``; each variant is scored on its
own, so the rows do not depend on where or in which batch a variant ran. An invalid variant becomes a row
whose ``error`` names the field, not a crash.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from studio.errors import DesignError, shown
from studio.parallel import SERIAL, Evaluator, Interrupted
from studio.sweep.metrics import KEY_METRICS, METRIC_COLUMNS, KeyMetric, variant_metrics
from studio.sweep.spec import SweepSpec, SweepVariable, Variant
from studio.sweep.variants import checked_design, pinned_base, variant_data, variants
from studio.vehicle.analysis import analyze

__all__ = [
    "CLUSTER_BATCH_PER_WORKER",
    "PROGRESS_BATCHES",
    "SweepContext",
    "SweepResult",
    "evaluate_variant",
    "run_sweep",
]

#: Variants are sent to the evaluator in about this many batches, with a progress report after each ...
PROGRESS_BATCHES = 20
#: ... but a cluster gets at least this many variants per worker a batch: each batch costs a round trip
#: of some 30 ms (scheduling, gathering), a variant 3–30 ms, so smaller batches would mostly wait.
CLUSTER_BATCH_PER_WORKER = 64


@dataclass(frozen=True, eq=False)
class SweepContext:
    """What a worker needs to score any variant: the base design's data and the variables. Picklable."""

    base: dict[str, Any]
    variables: tuple[SweepVariable, ...]


def evaluate_variant(context: SweepContext, variant: Variant) -> dict[str, Any]:
    """Return the result row of ``variant``: its number, its values, ``error`` and the figures.

    An invalid variant gives a row whose ``error`` is the loader's message (field path first) and whose
    figures are None. A pure function of its arguments, so it scores a variant the same anywhere.
    """
    row: dict[str, Any] = {"variant": variant.index}
    row.update(zip((v.name for v in context.variables), variant.values))
    try:
        design = checked_design(variant_data(context.base, context.variables, variant))
        metrics = variant_metrics(analyze(design))
    except DesignError as err:
        row["error"] = str(err)
        row.update(dict.fromkeys(METRIC_COLUMNS))
        return row
    except (ArithmeticError, ValueError, LookupError, TypeError, RuntimeError) as err:
        # A variant the loader accepted but the analysis could not handle (a numerical failure) is
        # still one bad row, never the end of the sweep: the other variants are scored as usual.
        row["error"] = f"could not be analysed ({type(err).__name__}: {shown(str(err))})"
        row.update(dict.fromkeys(METRIC_COLUMNS))
        return row
    row["error"] = ""
    row.update(metrics)
    return row


# ----------------------------------------------------------------------------------------------------
# Results.


def _short(value: float) -> str:
    """Return ``value`` to 4 significant digits, round-off below 1e-9 shown as 0 (and never −0)."""
    return f"{(0.0 if abs(value) < 1e-9 else value):.4g}"


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        # repr is the shortest text that reads back as the same float ("inf" included).
        return repr(value)
    return str(value)


@dataclass(frozen=True)
class SweepResult:
    """The rows of a sweep, one per variant in variant order, keyed by ``columns``.

    ``interrupted``: the sweep was stopped (Ctrl-C) before every variant was scored; ``rows`` holds the
    variants done by then, still in variant order.
    """

    spec: SweepSpec
    columns: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]
    interrupted: bool = False

    @property
    def partial_note(self) -> str:
        """Return the line that marks an interrupted sweep's CSV ("" for a complete sweep)."""
        if not self.interrupted:
            return ""
        return (
            f"# partial: interrupted after {len(self.rows)} of {self.spec.n_variants} variants; "
            "the variants missing were not scored"
        )

    @property
    def variable_columns(self) -> tuple[str, ...]:
        """Return the swept variables' columns."""
        return self.spec.variable_names

    @property
    def valid_rows(self) -> tuple[dict[str, Any], ...]:
        """Return the rows of the variants that could be analysed."""
        return tuple(r for r in self.rows if not r["error"])

    @property
    def error_rows(self) -> tuple[dict[str, Any], ...]:
        """Return the rows of the invalid variants."""
        return tuple(r for r in self.rows if r["error"])

    def column(self, name: str) -> list[Any]:
        """Return one column's values, in variant order."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns: {', '.join(self.columns)}")
        return [r[name] for r in self.rows]

    def best(self, metric: KeyMetric, n: int = 1) -> list[dict[str, Any]]:
        """Return up to ``n`` valid rows, best first: by rank (a variant that lost a DoF never beats one
        that did not), then by ``metric``, ties in variant order."""
        ranked = [
            (r["rank"], key, r["variant"], r)
            for r in self.valid_rows
            if (key := metric.key(r[metric.column])) is not None
        ]
        ranked.sort(key=lambda t: (-t[0], -t[1], t[2]))
        return [t[3] for t in ranked[:n]]

    def to_csv(self) -> str:
        """Return the table as CSV: one header row, then one row per variant.

        Numbers are written so they read back exactly; true/false for flags; an empty cell where a figure
        does not exist (an invalid variant, a force that cannot be made). An interrupted sweep's table
        starts with one comment line, ``# partial: interrupted after N of M variants; ...``
        (``pandas.read_csv(path, comment="#")`` skips it).
        """
        buf = io.StringIO()
        if self.interrupted:
            buf.write(self.partial_note + "\n")
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow([_cell(r[c]) for c in self.columns])
        return buf.getvalue()

    def describe_variant(self, row: dict[str, Any]) -> str:
        """Return ``variant 4: hull.length_m = 0.6, mass.mass_kg = 15``."""
        values = ", ".join(f"{c} = {row[c]:g}" for c in self.variable_columns)
        return f"variant {row['variant']}: {values}"

    def summary(self) -> str:
        """Return a few lines of text: what was swept, how many variants were valid, the best ones."""
        spec = self.spec
        how = (
            "grid over " + " × ".join(f"{v.name} ({len(v.grid_values())})" for v in spec.variables)
            if spec.mode == "grid"
            else f"random sample (seed {spec.seed}) over {', '.join(spec.variable_names)}"
        )
        lines = [
            f"{spec.title}: {how}, {len(self.rows)} variants on {spec.base_design.name}"
            + (f" (interrupted: {len(self.rows)} of {spec.n_variants} scored)" if self.interrupted else ""),
            f"{len(self.valid_rows)} analysed, {len(self.error_rows)} invalid",
        ]
        for m in KEY_METRICS:
            top = self.best(m)
            if top:
                unit = f" {m.unit}" if m.unit else ""
                lines.append(
                    f"best {m.label} ({m.criterion}): {_short(top[0][m.column])}{unit} "
                    f"({self.describe_variant(top[0])})"
                )
        lines.extend(f"invalid {self.describe_variant(r)} — {r['error']}" for r in self.error_rows[:5])
        if len(self.error_rows) > 5:
            lines.append(f"... and {len(self.error_rows) - 5} more invalid variants")
        return "\n".join(lines)


def run_sweep(
    spec: SweepSpec,
    *,
    evaluator: Evaluator | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Evaluate every variant of ``spec`` and return the table.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    evaluator : Evaluator or None
        Where variants are scored; None = serially in this process. The rows are the same either way.
    progress : callable(done, total) or None
        Called after each batch of variants: about ``PROGRESS_BATCHES`` of them serially, batches of at
        least ``CLUSTER_BATCH_PER_WORKER`` variants per worker on a cluster.

    Ctrl-C (KeyboardInterrupt) stops the sweep: the result then holds every variant scored by then
    (those of the batch under way included) and ``interrupted`` is True.
    """
    evaluator = evaluator or Evaluator(SERIAL)
    items = variants(spec)
    context = SweepContext(pinned_base(spec), spec.variables)
    total = len(items)
    size = max(1, math.ceil(total / PROGRESS_BATCHES))
    if evaluator.scheduler != SERIAL:
        size = max(size, CLUSTER_BATCH_PER_WORKER * evaluator.n_workers)
    rows: list[dict[str, Any]] = []
    interrupted = False
    for start in range(0, total, size):
        try:
            rows.extend(evaluator.map(evaluate_variant, context, items[start : start + size]))
            if progress is not None:
                progress(len(rows), total)
        except Interrupted as stop:  # Ctrl-C while the batch ran: keep the variants it finished
            rows.extend(row for _, row in sorted(stop.done.items()))
            interrupted = True
            break
        except KeyboardInterrupt:  # Ctrl-C between batches
            interrupted = True
            break
    columns = ("variant", *spec.variable_names, "error", *METRIC_COLUMNS)
    return SweepResult(spec, columns, tuple(rows), interrupted=interrupted)
