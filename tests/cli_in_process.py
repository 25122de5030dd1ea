"""Run the ``auv-studio`` command line in the test's own process, as ``python -m studio ARGS`` runs it.

``studio.cli.main`` is what the ``auv-studio`` script and ``python -m studio`` call; calling it here checks
the same parsing, exit status and output without a child process's ~3 s start-up (numpy, scipy, trimesh,
numba). ``python -m studio`` in a process of its own is run by the served-studio tests (tests/served.py),
the examples and the installed package's tests (tests/test_packaging.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from studio.cli import main

__all__ = ["CliRun", "run_cli"]


@dataclass(frozen=True)
class CliRun:
    """What one command line run gave: its exit status and what it wrote to stdout and stderr."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> CliRun:
    """Run ``auv-studio ARGS``; argparse's exit (bad usage) is returned as its status, like a process's."""
    capsys.readouterr()
    try:
        code = main(list(args))
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else 1
    seen = capsys.readouterr()
    return CliRun(code, seen.out, seen.err)
