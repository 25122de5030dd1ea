"""Analyse a shipped preset and print the figures a naval architect checks first.

Usage: python examples/analyse_preset.py [PRESET]

PRESET is one of the shipped designs (default paper-oval-hover, the source paper's vehicle; run with
``--list`` to see them all). The script loads the preset, runs the one-call analysis
(``studio.vehicle.analysis.analyze``) and prints, one figure a line: the hull's and the vehicle's displaced
volume, the net buoyancy, the allocation's rank and condition number, the largest pure force and moment
along each axis in both directions (the wrench envelope), and the codes of the warnings it raised. The
full report is ``auv-studio analyze --preset PRESET``.
"""

from __future__ import annotations

import argparse
import sys

from studio.io.presets import DEFAULT_PRESET, load_preset, preset_names
from studio.physics.allocation import DOF_NAMES
from studio.vehicle.analysis import analyze

#: The unit of each DoF's capacity: forces in N, moments in N·m.
UNITS = ("N", "N", "N", "N·m", "N·m", "N·m")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("preset", nargs="?", default=DEFAULT_PRESET, help="a shipped preset's name")
    parser.add_argument("--list", action="store_true", help="list the shipped presets and stop")
    args = parser.parse_args(argv)
    if args.list:
        print("\n".join(preset_names()))
        return 0
    if args.preset not in preset_names():
        parser.error(f"unknown preset {args.preset!r}; shipped: {', '.join(preset_names())}")

    a = analyze(load_preset(args.preset))
    print(f"preset: {a.design.name}")
    print(f"hull volume: {a.hull.volume_m3 * 1e3:.2f} L")
    print(f"displaced volume (hull and thrusters): {a.displaced_volume_m3 * 1e3:.2f} L")
    print(f"net buoyancy B - W: {a.hydrostatics.net_buoyancy_n:+.3f} N")
    print(f"allocation rank: {a.allocation.rank} of 6")
    print(f"condition number: {a.allocation.condition_number:.3f}")
    for k, dof in enumerate(DOF_NAMES):
        low, high = a.max_wrench[k]
        print(f"capacity {dof}: {low:+.2f} … {high:+.2f} {UNITS[k]}")
    codes = sorted({w.code for w in a.warnings})
    print(f"warnings: {len(a.warnings)} ({', '.join(codes) if codes else 'none'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
