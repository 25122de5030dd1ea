"""The ``auv-studio`` command: serve (the default), analyze."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from studio.errors import DesignError

__all__ = ["main"]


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


def _serve(args: argparse.Namespace) -> int:
    from studio.ui.app import serve

    serve(_design_from_args(args), host=args.host, port=args.port, design_path=args.design)
    return 0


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
    analyze.add_argument("design", nargs="?", help="design YAML file (default: the paper-oval-hover preset)")
    analyze.add_argument("--preset", help="analyze a preset by name instead of a file")
    analyze.add_argument("--json", action="store_true", help="print JSON instead of the text report")
    analyze.set_defaults(run=_analyze)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; a bad design prints its error and exits with status 2."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["serve", *(argv or [])])
    try:
        return args.run(args)
    except DesignError as err:
        print(f"auv-studio: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
