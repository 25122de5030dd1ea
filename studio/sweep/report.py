"""The HTML summary of a design sweep: one self-contained page, readable offline.

The page holds the spec, the best variants by the key figures (``studio.sweep.KEY_METRICS``), inline-SVG
plots of those figures against each swept variable (a line for a one-variable sweep, a scatter otherwise,
variants that lost a DoF drawn in a second colour), the invalid variants with their errors, and the whole
table. No scripts, style sheets or fonts are fetched: the page names no URL at all, so it opens the same
on a machine without a network.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from typing import Any

from studio.physics.allocation import DOF_NAMES
from studio.sweep.metrics import KEY_METRICS, KeyMetric
from studio.sweep.run import SweepResult

__all__ = ["render_html"]

#: Rows of the full table shown on the page; the CSV always has them all.
MAX_TABLE_ROWS = 1000
TOP_ROWS = 10
MAX_ERRORS_SHOWN = 100
#: What is plotted against each swept variable: the key figures, then the positive capacity per axis.
PLOT_METRICS: tuple[KeyMetric, ...] = (
    *KEY_METRICS,
    *(
        KeyMetric(
            f"capacity_{dof}_pos_{'n' if k < 3 else 'nm'}",
            f"{dof} capacity +",
            "N" if k < 3 else "N·m",
            "higher",
        )
        for k, dof in enumerate(DOF_NAMES)
    ),
)
_FULL = "#1f77b4"
_LOST = "#ff7f0e"
_CSS = """body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:0.5em 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}td.l,th.l{text-align:left}th{background:#eee}
td.err{text-align:left;color:#a00}div.plots{display:flex;flex-wrap:wrap;gap:12px}svg{background:#fafafa;
border:1px solid #ddd}.key span{margin-right:1.5em}"""


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "∞" if v > 0 else ("−∞" if v < 0 else "—")
        # Round-off below a nano-unit is zero, and −0 is 0.
        return f"{(0.0 if abs(v) < 1e-9 else v):.4g}"
    return str(v) if str(v) else "none"


def _esc(v: Any) -> str:
    return html.escape(_fmt(v))


def _label(m: KeyMetric) -> str:
    return f"{m.label} ({m.unit})" if m.unit else m.label


def _nice_ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    """Return round tick values covering [lo, hi] (Heckbert's "nice numbers", Graphics Gems 1990)."""
    if hi <= lo:
        pad = abs(lo) * 0.1 or 1.0
        lo, hi = lo - pad, hi + pad
    raw = (hi - lo) / max(n - 1, 1)
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * mag >= raw)
    first = math.floor(lo / step) * step
    ticks = []
    t = first
    while t <= hi + step * 1e-9:
        ticks.append(0.0 if abs(t) < step * 1e-9 else t)
        t += step
    if ticks[-1] < hi:
        ticks.append(ticks[-1] + step)
    return ticks


def _svg_plot(
    xs: Sequence[float],
    ys: Sequence[float],
    lost: Sequence[bool],
    labels: Sequence[str],
    *,
    title: str,
    x_label: str,
    line: bool,
) -> str:
    """Return one small inline-SVG plot of ys against xs (no scripts; a tooltip per point)."""
    w, h = 330, 230
    left, right, top, bottom = 58, 12, 22, 40
    x_ticks = _nice_ticks(min(xs), max(xs))
    y_ticks = _nice_ticks(min(ys), max(ys))
    x0, x1, y0, y1 = x_ticks[0], x_ticks[-1], y_ticks[0], y_ticks[-1]

    inset = 6  # px between the frame and the outermost ticks, so no point sits on the frame

    def px(x: float) -> float:
        return left + inset + (x - x0) / (x1 - x0) * (w - left - right - 2 * inset)

    def py(y: float) -> float:
        return h - bottom - inset - (y - y0) / (y1 - y0) * (h - top - bottom - 2 * inset)

    parts = [
        f'<svg width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-size="10" role="img">',
        f"<title>{html.escape(title)} against {html.escape(x_label)}</title>",
        f'<text x="{w / 2:.1f}" y="14" text-anchor="middle" font-weight="bold">{html.escape(title)}</text>',
        f'<text x="{(left + w - right) / 2:.1f}" y="{h - 6}" text-anchor="middle">{html.escape(x_label)}</text>',
    ]
    parts.extend(
        f'<line x1="{px(t):.1f}" y1="{top}" x2="{px(t):.1f}" y2="{h - bottom}" stroke="#e4e4e4"/>'
        f'<text x="{px(t):.1f}" y="{h - bottom + 13}" text-anchor="middle">{t:.4g}</text>'
        for t in x_ticks
    )
    parts.extend(
        f'<line x1="{left}" y1="{py(t):.1f}" x2="{w - right}" y2="{py(t):.1f}" stroke="#e4e4e4"/>'
        f'<text x="{left - 4}" y="{py(t) + 3:.1f}" text-anchor="end">{t:.4g}</text>'
        for t in y_ticks
    )
    parts.append(
        f'<rect x="{left}" y="{top}" width="{w - left - right}" height="{h - top - bottom}" fill="none" '
        'stroke="#888"/>'
    )
    if line and len(xs) > 1:
        order = sorted(range(len(xs)), key=lambda i: xs[i])
        pts = " ".join(f"{px(xs[i]):.1f},{py(ys[i]):.1f}" for i in order)
        parts.append(f'<polyline fill="none" stroke="{_FULL}" stroke-width="1.5" points="{pts}"/>')
    radius = 3.0 if len(xs) <= 300 else 2.0
    for x, y, is_lost, text in zip(xs, ys, lost, labels):
        parts.append(
            f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="{radius}" fill="{_LOST if is_lost else _FULL}" '
            f'fill-opacity="0.8"><title>{html.escape(text)}</title></circle>'
        )
    parts.append("</svg>")
    return "".join(parts)


def _plottable(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _constant(result: SweepResult) -> tuple[list[KeyMetric], list[KeyMetric]]:
    """Split PLOT_METRICS into those that vary over the valid variants and those that do not."""
    varying, constant = [], []
    for m in PLOT_METRICS:
        values = [r[m.column] for r in result.valid_rows]
        numbers = [v for v in values if _plottable(v)]
        if not numbers:
            continue
        same = len(numbers) == len(values) and max(numbers) - min(numbers) <= 1e-9 * max(
            1.0, abs(max(numbers))
        )
        (constant if same else varying).append(m)
    return varying, constant


def _plots(result: SweepResult) -> str:
    rows = result.valid_rows
    one_d = len(result.variable_columns) == 1
    varying, constant = _constant(result)
    out = []
    if constant:
        items = "; ".join(
            f"{html.escape(m.label)} = {_esc(rows[0][m.column])}{' ' + m.unit if m.unit else ''}"
            for m in constant
        )
        out.append(f"<p>The same in every analysed variant (not plotted): {items}.</p>")
    for var in result.variable_columns:
        svgs = []
        for m in varying:
            pts = [
                (float(r[var]), float(r[m.column]), r["rank"] < 6, r) for r in rows if _plottable(r[m.column])
            ]
            labels = [f"{result.describe_variant(r)} — {m.label} {_fmt(y)}" for _, y, _, r in pts]
            svgs.append(
                _svg_plot(
                    [p[0] for p in pts],
                    [p[1] for p in pts],
                    [p[2] for p in pts],
                    labels,
                    title=_label(m),
                    x_label=var,
                    line=one_d,
                )
            )
        if svgs:
            out.append(f'<h3>Against {html.escape(var)}</h3><div class="plots">{"".join(svgs)}</div>')
    if not rows:
        return "<p>No variant could be analysed, so there is nothing to plot.</p>"
    return "".join(out)


def _spec(result: SweepResult) -> str:
    spec = result.spec
    lines = [("base design", f"{spec.base} ({spec.base_design.name})"), ("mode", spec.mode)]
    if spec.mode == "random":
        lines += [("samples", str(spec.samples)), ("seed", str(spec.seed))]
    lines.append(
        (
            "variants",
            f"{len(result.rows)}: {len(result.valid_rows)} analysed, {len(result.error_rows)} invalid",
        )
    )
    head = "".join(
        f'<tr><th class="l">{html.escape(k)}</th><td class="l">{html.escape(v)}</td></tr>' for k, v in lines
    )
    variables = "".join(
        f'<tr><td class="l">{html.escape(v.name)}</td><td class="l">{html.escape(v.kind)}</td>'
        f'<td class="l">{html.escape(v.describe())}</td></tr>'
        for v in spec.variables
    )
    return (
        f'<table>{head}</table><table><tr><th class="l">variable</th><th class="l">kind</th>'
        f'<th class="l">values</th></tr>{variables}</table>'
    )


def _best(result: SweepResult) -> str:
    var_heads = "".join(f"<th>{html.escape(c)}</th>" for c in result.variable_columns)
    body = []
    for m in KEY_METRICS:
        top = result.best(m)
        if not top:
            continue
        r = top[0]
        cells = "".join(f"<td>{_esc(r[c])}</td>" for c in result.variable_columns)
        body.append(
            f'<tr><td class="l">{html.escape(_label(m))}</td><td class="l">{m.criterion}</td>'
            f"<td><b>{_esc(r[m.column])}</b></td>"
            f'<td>{r["variant"]}</td>{cells}<td>{r["rank"]}</td><td class="l">{_esc(r["lost_dofs"])}</td></tr>'
        )
    if not body:
        return "<p>No variant could be analysed.</p>"
    return (
        f'<table><tr><th class="l">figure</th><th class="l">best is</th><th>value</th><th>variant</th>{var_heads}<th>rank</th>'
        f'<th class="l">lost DoF</th></tr>{"".join(body)}</table>'
    )


def _top(result: SweepResult) -> str:
    lead = KEY_METRICS[0]
    rows = result.best(lead, TOP_ROWS)
    if not rows:
        return ""
    cols = ["variant", *result.variable_columns]
    heads = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    heads += "".join(f"<th>{html.escape(_label(m))}</th>" for m in KEY_METRICS)
    heads += '<th>rank</th><th class="l">lost DoF</th>'
    body = "".join(
        "<tr>"
        + "".join(f"<td>{_esc(r[c])}</td>" for c in cols)
        + "".join(f"<td>{_esc(r[m.column])}</td>" for m in KEY_METRICS)
        + f'<td>{r["rank"]}</td><td class="l">{_esc(r["lost_dofs"])}</td></tr>'
        for r in rows
    )
    return f"<h2>Top {len(rows)} by {html.escape(lead.label)}</h2><table><tr>{heads}</tr>{body}</table>"


def _errors(result: SweepResult) -> str:
    errors = result.error_rows
    if not errors:
        return "<h2>Invalid variants</h2><p>None: every variant is a valid design.</p>"
    cols = ["variant", *result.variable_columns]
    heads = "".join(f"<th>{html.escape(c)}</th>" for c in cols) + '<th class="l">error</th>'
    body = "".join(
        "<tr>"
        + "".join(f"<td>{_esc(r[c])}</td>" for c in cols)
        + f'<td class="err">{html.escape(r["error"])}</td></tr>'
        for r in errors[:MAX_ERRORS_SHOWN]
    )
    more = (
        f"<p>… and {len(errors) - MAX_ERRORS_SHOWN} more (see the CSV).</p>"
        if len(errors) > MAX_ERRORS_SHOWN
        else ""
    )
    return f"<h2>Invalid variants ({len(errors)})</h2><table><tr>{heads}</tr>{body}</table>{more}"


def _all(result: SweepResult) -> str:
    cols = [c for c in result.columns if c != "error"]
    heads = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join(
        "<tr>" + "".join(f"<td>{_esc(r[c])}</td>" for c in cols) + "</tr>"
        for r in result.rows[:MAX_TABLE_ROWS]
    )
    note = (
        f" (the first {MAX_TABLE_ROWS}; the CSV has all {len(result.rows)})"
        if len(result.rows) > MAX_TABLE_ROWS
        else ""
    )
    return f"<details><summary>All variants{note}</summary><table><tr>{heads}</tr>{body}</table></details>"


def render_html(result: SweepResult) -> str:
    """Return the sweep's summary as one self-contained HTML page (inline CSS and SVG, no scripts)."""
    spec = result.spec
    title = html.escape(spec.title)
    description = f"<p>{html.escape(spec.description)}</p>" if spec.description else ""
    key = (
        f'<p class="key"><span style="color:{_FULL}">● all six DoF controllable</span>'
        f'<span style="color:{_LOST}">● a DoF lost (rank &lt; 6)</span></p>'
    )
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>AUV Studio sweep — {title}</title>
<style>{_CSS}</style></head><body>
<h1>AUV Studio — design sweep: {title}</h1>{description}
<p>SI units; body frame x forward, y starboard, z down. Capacities are the largest pure force or moment per
axis; σ_min is the smallest singular value of the moment-scaled allocation matrix.</p>
<h2>Spec</h2>{_spec(result)}
<h2>Best variant per figure</h2>
<p>A variant that lost a DoF ranks below every variant that did not; hover a plot's point for its variant.</p>
{_best(result)}
{_top(result)}
<h2>Figures against the swept variables</h2>{key}{_plots(result)}
{_errors(result)}
<h2>Table</h2>{_all(result)}
</body></html>
"""
