"""The runnable examples run, as a user runs them, and print the right numbers.

Each script in ``examples/`` runs as a subprocess (``python examples/NAME.py``) against this checkout; the
figures it prints are checked against independent references: the paper's own numbers (13.6 L, +0.18 m/s),
closed forms computed here (the surge steady state, the sphere's σ_min optimum) and the analysis of what the
script wrote.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from studio.io.design_yaml import load_design
from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze
from studio.vehicle.catalog import lookup

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def _run(name: str, *args: str) -> dict[str, str]:
    """Run ``examples/NAME`` with this checkout's package first on the path; return its "key: value" lines."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    lines = {}
    for line in done.stdout.splitlines():
        key, sep, value = line.strip().partition(": ")
        if sep:
            lines[key] = value
    return lines


def _number(text: str) -> float:
    """Return the first number in ``text`` ("+0.1798 m/s over ground" → 0.1798)."""
    found = re.search(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)
    assert found is not None, text
    return float(found.group())


def test_every_example_has_a_usage_line_and_a_main() -> None:
    scripts = sorted(EXAMPLES.glob("*.py"))
    assert [p.name for p in scripts] == ["analyse_preset.py", "fig11_surge.py", "optimise_layout.py"]
    for path in scripts:
        text = path.read_text(encoding="utf-8")
        assert f"Usage: python examples/{path.name}" in text, path.name
        assert "def main(" in text and 'if __name__ == "__main__":' in text, path.name


def test_analyse_preset_prints_the_papers_vehicle() -> None:
    out = _run("analyse_preset.py")
    a = analyze(load_preset("paper-oval-hover"))
    # The paper's hull: V ≈ 13.6 L from its Reynolds numbers (docs: PHYSICS_NOTES).
    assert _number(out["hull volume"]) == pytest.approx(13.6, abs=0.05)
    assert _number(out["displaced volume (hull and thrusters)"]) == pytest.approx(
        a.displaced_volume_m3 * 1e3, abs=0.005
    )
    assert _number(out["net buoyancy B - W"]) == pytest.approx(a.hydrostatics.net_buoyancy_n, abs=5e-4)
    assert out["allocation rank"] == "6 of 6"
    assert _number(out["condition number"]) == pytest.approx(a.allocation.condition_number, abs=5e-4)
    low, high = (float(v) for v in re.findall(r"[-+]\d+\.\d+", out["capacity surge"]))
    assert (low, high) == pytest.approx(tuple(a.max_wrench[0]), abs=0.005)
    assert out["warnings"].startswith(f"{len(a.warnings)} ")


def test_analyse_preset_takes_any_shipped_preset_and_refuses_others() -> None:
    out = _run("analyse_preset.py", "vectored-6-rov")
    assert out["preset"] == "vectored-6-rov"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    bad = subprocess.run(
        [sys.executable, str(EXAMPLES / "analyse_preset.py"), "no-such-preset"],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert bad.returncode == 2 and "unknown preset" in bad.stderr


def test_fig11_surge_settles_where_the_paper_and_the_closed_form_say() -> None:
    out = _run("fig11_surge.py")
    full = _number(out["6-DoF model, attitude held"])
    one_dof = _number(out["paper's 1-DoF model (RK4)"])
    steady = _number(out["1-DoF steady state (closed form)"])
    # The paper's Fig. 11: +0.18 m/s over ground.
    for value in (full, one_dof, steady):
        assert value == pytest.approx(0.18, abs=0.005)
    # Independently: d_l·u_r + d_q·u_r² = 1.5 N solved here, u = u_r − 0.4 m/s.
    a = analyze(load_preset("paper-oval-hover"))
    d_l, d_q = -float(a.linear_damping[0]), -float(a.quadratic_damping[0])
    u_r = (-d_l + math.sqrt(d_l * d_l + 4.0 * d_q * 1.5)) / (2.0 * d_q)
    assert steady == pytest.approx(u_r - 0.4, abs=5e-5)
    assert _number(out["through the water"]) == pytest.approx(u_r, abs=5e-5)
    # After 30 s the full model is within 1 mm/s of its steady state, the 1-DoF model too.
    assert abs(full - steady) < 1e-3 and abs(one_dof - steady) < 1e-3
    assert out["warnings"] == "0"


def test_optimise_layout_reaches_the_spheres_known_optimum(tmp_path: Path) -> None:
    best_file = tmp_path / "best.yaml"
    out = _run("optimise_layout.py", "-o", str(best_file))
    # σ* = T·√2·min(1, ρ/L) for six thrusters at radius ρ (docs/optimize.md), computed here.
    sphere = load_preset("paper-sphere-hover")
    assert sphere.hull.diameter_m is not None
    t200 = lookup("T200-16V")
    rho = sphere.hull.diameter_m / 2 + 0.05
    length = sphere.hull.diameter_m / 2  # the analysis' default: half the hull's largest extent
    optimum = 0.5 * (t200.max_forward_n + t200.max_reverse_n) * math.sqrt(2.0) * min(1.0, rho / length)
    assert _number(out["sigma_min known optimum"]) == pytest.approx(optimum, abs=5e-5)
    found = _number(out["sigma_min found"])
    assert optimum * 0.99 <= found <= optimum + 5e-5
    # What it wrote is six T200s on the sphere of radius ρ, the layout it reported.
    best = load_design(best_file)
    assert len(best.thrusters) == 6 and all(t.model == "T200-16V" for t in best.thrusters)
    radii = [float(np.linalg.norm(t.position_m)) for t in best.thrusters]
    np.testing.assert_allclose(radii, rho, atol=1e-9)
