"""The ``auv-studio`` command: serve (the default), analyze, simulate, compare, export."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from studio.errors import DesignError

__all__ = ["main"]

#: studio.compare.FORMATS and studio.io.exports.EXPORT_FORMATS, spelled out so that building the
#: parser imports neither the simulator nor trimesh (a test keeps them equal).
COMPARE_FORMATS = ("table", "markdown", "csv", "json", "html")
EXPORT_FORMATS = ("yaml", "csv", "tam-yaml", "ardusub", "ardusub-json", "glb", "stl")


def _design_from_args(args: argparse.Namespace):
    from studio.io.design_yaml import load_design
    from studio.presets import DEFAULT_PRESET, load_preset

    if getattr(args, "design", None):
        return load_design(Path(args.design))
    return load_preset(getattr(args, "preset", None) or DEFAULT_PRESET)


def _analyze(args: argparse.Namespace) -> int:
    from studio.analysis import analyze
    from studio.report import text_report

    analysis = analyze(_design_from_args(args))
    if args.json:
        json.dump(analysis.to_dict(), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text_report(analysis))
    return 0


def _floats(text: str, n: int, name: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise DesignError(name, f"must be {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n:
        raise DesignError(name, f"must be {n} comma-separated numbers, got {len(values)}: {text!r}")
    return values


def _simulate(args: argparse.Namespace) -> int:
    import math

    from studio.sim.simulate import simulate

    if args.hold_attitude and args.wrench is None:
        raise DesignError("--hold-attitude", "needs --wrench (the forces to apply while the attitude is held)")
    target = None
    if args.target is not None:
        x, y, z, roll, pitch, yaw = _floats(args.target, 6, "--target")
        target = (x, y, z, math.radians(roll), math.radians(pitch), math.radians(yaw))
    result = simulate(
        _design_from_args(args),
        duration_s=args.duration,
        dt=args.dt,
        wrench=None if args.wrench is None else _floats(args.wrench, 6, "--wrench"),
        hold_attitude=args.hold_attitude,
        target=target,
        current_ned_m_s=None if args.current is None else _floats(args.current, 3, "--current"),
    )
    if args.json:
        json.dump(result.to_dict(), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
        return 0
    s = result.summary
    deg = [math.degrees(a) for a in s["final_attitude_rpy_rad"]]
    print(f"{result.mode}, {s['duration_s']:.2f} s at dt {s['dt_s']} s" + (" — DIVERGED" if s["diverged"] else ""))
    print("  final position (NED, m): " + ", ".join(f"{v:+.4f}" for v in s["final_position_m"]))
    print("  final attitude (roll, pitch, yaw, deg): " + ", ".join(f"{v:+.2f}" for v in deg))
    print("  mean velocity over the last 1 s (u v w m/s, p q r rad/s): "
          + ", ".join(f"{v:+.4f}" for v in s["mean_velocity_last_1s"]))
    print(f"  peak thrust: {s['max_thrust_fraction'] * 100:.0f} % of the limit")
    for name, m in s.get("manoeuvre", {}).items():
        if m["rise_time_s"] is not None or m["settling_time_s"] is not None:
            print(f"  {name}: rise {m['rise_time_s']} s, overshoot {m['overshoot_percent']:.1f} %, settling "
                  f"{m['settling_time_s']} s, steady-state error {m['steady_state_error']:+.4f}")
    for line in s["stability"]["described"]:
        print(f"  stability: {line}")
    for w in result.warnings:
        print(f"  warning: {w}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from studio.compare import compare, render
    from studio.io.design_yaml import load_design
    from studio.presets import load_preset

    designs = [load_design(Path(p)) for p in args.designs] + [load_preset(n) for n in args.preset or []]
    if len(designs) < 2:
        raise DesignError("designs", f"compare needs at least two designs, got {len(designs)}")
    text = render(compare(designs, simulate_rows=not args.no_simulation), args.format)
    if args.output:
        Path(args.output).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


def _export(args: argparse.Namespace) -> int:
    from studio.analysis import analyze
    from studio.io.exports import EXPORT_SUFFIXES, export_design

    design = _design_from_args(args)
    out = Path(args.output) if args.output else Path(f"{design.name}{EXPORT_SUFFIXES[args.to]}")
    data = export_design(analyze(design), args.to, base_dir=out.parent)
    if args.output == "-":
        sys.stdout.buffer.write(data)
        return 0
    out.write_bytes(data)
    print(f"wrote {out} ({args.to}, {len(data)} bytes)")
    return 0


def _serve(args: argparse.Namespace) -> int:
    from studio.ui.app import serve

    serve(_design_from_args(args), host=args.host, port=args.port, design_path=args.design)
    return 0


def _design_arguments(parser: argparse.ArgumentParser, verb: str) -> None:
    """The design a command works on: a file, or a preset by name (default: the paper's vehicle)."""
    parser.add_argument("design", nargs="?", help="design YAML file (default: the paper-oval-hover preset)")
    parser.add_argument("--preset", help=f"{verb} a preset by name instead of a file")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="auv-studio", description=__doc__)
    sub = parser.add_subparsers(dest="command")

    serve = sub.add_parser("serve", help="start the browser studio (the default command)")
    source = serve.add_mutually_exclusive_group()
    source.add_argument("--design", help="design YAML file to open")
    source.add_argument("--preset", help="preset name (default: paper-oval-hover)")
    serve.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    serve.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    serve.set_defaults(run=_serve)

    analyze = sub.add_parser("analyze", help="print the analysis of a design")
    _design_arguments(analyze, "analyze")
    analyze.add_argument("--json", action="store_true", help="print JSON instead of the text report")
    analyze.set_defaults(run=_analyze)

    sim = sub.add_parser("simulate", help="simulate a design in 6 DoF")
    _design_arguments(sim, "simulate")
    sim.add_argument("--duration", type=float, required=True, help="simulated time, s")
    sim.add_argument("--dt", type=float, default=0.01, help="RK4 step, s (default 0.01)")
    drive = sim.add_mutually_exclusive_group()
    drive.add_argument("--wrench", help="body wrench X,Y,Z,K,M,N (N, N·m) applied through the allocator")
    drive.add_argument("--target", help="pose target x,y,z (m, NED), roll,pitch,yaw (deg) for pose tracking")
    sim.add_argument("--hold-attitude", action="store_true", help="hold the initial attitude while --wrench acts")
    sim.add_argument("--current", help="water velocity in NED, VN,VE,VD (m/s)")
    sim.add_argument("--json", action="store_true", help="print the run as JSON")
    sim.set_defaults(run=_simulate)

    cmp = sub.add_parser("compare", help="compare designs side by side")
    cmp.add_argument("designs", nargs="*", help="design YAML files")
    cmp.add_argument("--preset", action="append", help="add a preset by name (repeatable)")
    cmp.add_argument("--format", choices=COMPARE_FORMATS, default="table", help="output format (default table)")
    cmp.add_argument("-o", "--output", help="write to this file instead of standard output")
    cmp.add_argument("--no-simulation", action="store_true", help="skip the simulated rows (faster)")
    cmp.set_defaults(run=_compare)

    exp = sub.add_parser("export", help="export a design for other tools (see docs/exports.md)")
    _design_arguments(exp, "export")
    exp.add_argument("--to", required=True, choices=EXPORT_FORMATS, help="output format")
    exp.add_argument("-o", "--output", help="output file ('-' for standard output; default NAME.suffix)")
    exp.set_defaults(run=_export)
    return parser


_VECTOR_OPTIONS = ("--wrench", "--target", "--current")


def _join_vector_values(argv: list[str]) -> list[str]:
    """Write ``--current -0.4,0,0`` as ``--current=-0.4,0,0``: argparse takes a leading minus for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in _VECTOR_OPTIONS and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the command line; a bad design prints its error and exits with status 2."""
    parser = _parser()
    argv = _join_vector_values(sys.argv[1:] if argv is None else list(argv))
    # Plain `auv-studio` (or `auv-studio --port 9000`) is `auv-studio serve …`.
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["serve", *argv]
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except DesignError as err:
        print(f"auv-studio: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
