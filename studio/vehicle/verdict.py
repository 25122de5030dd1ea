"""The verdict on a layout in five lines: what a designer checks first, in words, with its numbers.

One function writes it, so the studio's always-visible verdict, the CLI's ``analyze`` summary and the
report say the same thing:

1. **control** — the rank and the DoF that cannot be controlled (or coupled), in words;
2. **buoyancy** — net buoyancy B − W and what makes the vehicle neutral ("add 750 cm³ of foam or remove
   750 g"), never a signed "ballast −750 g" or a "−0 cm³";
3. **thrust–drag** — the worst offset of a thrust line from its drag line (surge, sway, heave);
4. **conditioning** — the condition number of the moment-scaled allocation matrix;
5. **redundancy** — the worst single-thruster loss: a DoF lost, or the capacity left;
6. **jets** — the jets that meet the hull or another thruster and what each keeps of its thrust (a
   warning: the layout places them so; the analysis and the simulator use the cut limits, and a preset
   whose source's layout does this says so in its header);
7. **trim** — the static roll and pitch the vehicle rests at, the moment at level attitude that tips it
   there, BG and what would level it (``studio.vehicle.trim.static_trim``, as the report): warning beyond
   1°, red beyond 5°, red when the CG is not below the CB;
8. **endurance** — where a battery is set: hover endurance, or the field it still needs
   (``studio.vehicle.endurance.endurance_figure``, as the report).

Each line carries a severity (``ok``, ``warning``, ``error``) for colour, chosen by the same thresholds
the analysis' findings use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from studio.vehicle.analysis import CONDITION_WARNING, NEUTRAL_TOLERANCE, OFFSET_WARNING_M, Analysis
from studio.vehicle.endurance import endurance_figure
from studio.vehicle.trim import TRIM_ERROR_RAD, TRIM_WARNING_RAD, StaticTrim, static_trim

__all__ = ["VerdictLine", "neutral_advice", "plain", "trim_text", "verdict", "verdict_text"]

Level = Literal["ok", "warning", "error"]


@dataclass(frozen=True)
class VerdictLine:
    """One line of the verdict: a short label, the sentence, and how much it matters."""

    key: Literal[
        "control", "buoyancy", "thrust-drag", "conditioning", "redundancy", "jets", "trim", "endurance"
    ]
    label: str
    text: str
    level: Level


def plain(value: float, fmt: str) -> str:
    """Format ``value`` with ``fmt``, never as "-0" (a rounding-zero gets no sign)."""
    text = format(value, fmt)
    stripped = text.lstrip("+-")
    if stripped.replace("0", "").replace(".", "") == "" or float(stripped) == 0.0:
        return format(0.0, fmt.replace("+", ""))
    return text


def _amount(value: float, unit: str) -> str:
    """A positive quantity in the unit that reads best: cm³/L or g/kg."""
    value = abs(value)
    if unit == "m3":
        return f"{value * 1e6:.3g} cm³" if value < 1e-3 else f"{value * 1e3:.3g} L"
    return f"{value * 1e3:.3g} g" if value < 1.0 else f"{value:.3g} kg"


def neutral_advice(net_buoyancy_n: float, volume_m3: float, mass_kg: float) -> str:
    """Say what makes the vehicle neutral: foam to add or mass to remove when it sinks, ballast to add or
    volume to remove when it floats (``volume_m3`` and ``mass_kg`` are the signed changes of the
    hydrostatics: + add, − remove)."""
    if net_buoyancy_n < 0.0:
        return f"add {_amount(volume_m3, 'm3')} of foam or remove {_amount(mass_kg, 'kg')}"
    return f"add {_amount(mass_kg, 'kg')} of ballast or remove {_amount(volume_m3, 'm3')} of buoyant volume"


def _control(a: Analysis) -> VerdictLine:
    alloc = a.allocation
    lost = alloc.describe()
    if not lost:
        return VerdictLine("control", "control", f"rank {alloc.rank}: all six DoF controlled", "ok")
    return VerdictLine("control", "control", f"rank {alloc.rank}: " + "; ".join(lost), "error")


def _buoyancy(a: Analysis) -> VerdictLine:
    hs = a.hydrostatics
    net = hs.net_buoyancy_n
    if abs(net) <= NEUTRAL_TOLERANCE * hs.weight_n:
        return VerdictLine("buoyancy", "buoyancy", f"neutral (B − W = {plain(net, '+.2f')} N)", "ok")
    word = "sinks" if net < 0 else "floats up"
    advice = neutral_advice(net, hs.volume_change_for_neutral_m3, hs.ballast_for_neutral_kg)
    return VerdictLine("buoyancy", "buoyancy", f"{word}: B − W = {net:+.2f} N — {advice}", "warning")


def _offset(a: Analysis) -> VerdictLine:
    worst, which = None, None
    for name, al in zip(("surge", "sway", "heave"), a.alignment):
        if (
            al.attainable
            and al.offset_distance_m is not None
            and (worst is None or al.offset_distance_m > worst)
        ):
            worst, which = al.offset_distance_m, name
    if worst is None:
        return VerdictLine("thrust-drag", "thrust–drag", "no translation can be made", "error")
    level: Level = "warning" if worst > OFFSET_WARNING_M else "ok"
    text = f"worst thrust–drag offset {plain(worst * 1e3, '.1f')} mm ({which})"
    return VerdictLine("thrust-drag", "thrust–drag", text, level)


def _conditioning(a: Analysis) -> VerdictLine:
    cond = a.allocation.condition_number
    if not math.isfinite(cond):
        return VerdictLine("conditioning", "conditioning", "condition number ∞ (rank deficient)", "error")
    level: Level = "warning" if cond > CONDITION_WARNING else "ok"
    return VerdictLine("conditioning", "conditioning", f"condition number {cond:.3g}", level)


def _redundancy(a: Analysis) -> VerdictLine:
    losses = a.n_minus_one
    if not losses:
        return VerdictLine("redundancy", "N−1", "no thrusters", "error")
    fatal = [loss for loss in losses if loss.lost_dofs]
    if fatal:
        worst = fatal[0]
        more = f" (and {len(fatal) - 1} more)" if len(fatal) > 1 else ""
        text = f"losing {worst.name} loses {', '.join(worst.lost_dofs)}{more}"
        return VerdictLine("redundancy", "N−1", text, "warning")
    ratios = [
        (loss.worst_capacity_ratio, loss.name) for loss in losses if np.isfinite(loss.worst_capacity_ratio)
    ]
    if not ratios:
        return VerdictLine("redundancy", "N−1", "worst N−1 loss: undefined", "warning")
    ratio, name = min(ratios)
    text = f"worst N−1: losing {name} leaves {ratio * 100:.0f} % of capacity"
    return VerdictLine("redundancy", "N−1", text, "warning" if ratio < 0.25 else "ok")


def _jets(a: Analysis) -> VerdictLine:
    report = a.jets
    hits = () if report is None else report.hits
    if not hits:
        return VerdictLine("jets", "jets", "no jet meets the hull or another thruster", "ok")
    onto_hull = sum(1 for h in hits if h.target == "hull")
    parts = [
        f"{h.thruster} {h.side} keeps {h.thrust_ratio * 100:.0f} %"
        + ("" if h.target == "hull" else f" (into {h.target})")
        for h in hits
    ]
    text = (
        f"{len(hits)} jet{'s' if len(hits) != 1 else ''} meet{'' if len(hits) != 1 else 's'} "
        f"{'the hull' if onto_hull == len(hits) else 'the hull or a thruster'} as the layout places them, "
        f"thrust cut to what gets through: " + ", ".join(parts)
    )
    return VerdictLine("jets", "jets", text, "warning")


def _moment(value_nm: float, axis: str, plus: str, minus: str) -> str:
    """A level-attitude moment in words: "0.883 N·m nose up"; below 0.5 mN·m "no pitch moment"."""
    if abs(value_nm) < 5e-4:
        return f"no {axis} moment"
    return f"{abs(value_nm):.3g} N·m {plus if value_nm > 0 else minus}"


def trim_text(t: StaticTrim) -> tuple[str, Level]:
    """Say the static trim in words with its level: attitude, the moment at level attitude, BG and what
    would level it (the verdict's trim line and the report's Trim lines)."""
    bg = f"BG {plain(t.bg_m * 1e3, '+.1f')} mm"
    if t.roll_rad is None or t.pitch_rad is None:
        return f"no restoring moment: weight and buoyancy act at one point (W·r_G = B·r_B); {bg}", "error"
    if t.bg_m <= 0.0:
        return (
            f"CG not below CB ({bg}): it rests rolled {plain(math.degrees(t.roll_rad), '+.0f')}°, pitched "
            f"{plain(math.degrees(t.pitch_rad), '+.0f')}° — lower the heavy components or raise the buoyancy",
            "error",
        )
    roll = math.degrees(t.roll_rad)
    pitch = math.degrees(t.pitch_rad)
    attitude = (
        f"pitch {plain(pitch, '+.1f')}°{' nose up' if pitch > 0.05 else ' nose down' if pitch < -0.05 else ''}, "
        f"roll {plain(roll, '+.1f')}°"
    )
    if t.level:
        return f"level ({attitude}), {bg}", "ok"
    level: Level = (
        "error" if t.worst_rad > TRIM_ERROR_RAD else "warning" if t.worst_rad > TRIM_WARNING_RAD else "ok"
    )
    moments = ", ".join(
        (
            _moment(t.pitch_moment_nm, "pitch", "nose up", "nose down"),
            _moment(t.roll_moment_nm, "roll", "starboard down", "port down"),
        )
    )
    return f"rests at {attitude}: {moments} at level; {bg} — to level: {t.leveller.text}", level


def _trim(a: Analysis) -> VerdictLine:
    text, level = trim_text(static_trim(a))
    return VerdictLine("trim", "trim", text, level)


def _endurance(a: Analysis) -> VerdictLine | None:
    if a.design.electrical.battery is None:
        return None  # no battery, no endurance line: the report and Compare name the field it needs
    figure = endurance_figure(a)
    if figure.missing is not None:
        return VerdictLine("endurance", "endurance", figure.text(), "warning")
    return VerdictLine("endurance", "endurance", figure.text(), "ok" if figure.held else "warning")


def verdict(a: Analysis) -> tuple[VerdictLine, ...]:
    """Return the verdict lines of ``a`` (see module doc): seven, and endurance where a battery is set."""
    lines = (
        _control(a),
        _buoyancy(a),
        _trim(a),
        _offset(a),
        _conditioning(a),
        _redundancy(a),
        _jets(a),
        _endurance(a),
    )
    return tuple(line for line in lines if line is not None)


def verdict_text(a: Analysis) -> str:
    """Return the verdict as plain text, one line each, marked ✔ / ! / ✘ by level."""
    marks = {"ok": "ok", "warning": "!!", "error": "XX"}
    return "\n".join(f"  [{marks[v.level]}] {v.label}: {v.text}" for v in verdict(a)) + "\n"
