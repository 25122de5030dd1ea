"""Read an SDF file with libsdformat, the parser gz-sim itself uses, through the small checker program in
tests/sdf_checker/ (built once per test session with the system's compiler and pkg-config).

Debian ships libsdformat12 (``apt-get install libsdformat-dev``, which .ci/run does). Off CI a machine
without it skips the tests that need it; on CI (``CI`` set) a missing parser is an error, so a green run
always means the files were parsed.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import NoReturn

import pytest

SOURCE = Path(__file__).resolve().parent / "sdf_checker" / "check_sdf.cc"
PKG = "sdformat12"


def _unavailable(reason: str) -> NoReturn:
    if os.environ.get("CI"):
        raise RuntimeError(f"libsdformat checker unavailable on CI: {reason}")
    pytest.skip(f"libsdformat not available: {reason}")


def build_checker() -> Path:
    """Return the checker binary, compiling it (cached by the source's hash) when needed."""
    compiler = shutil.which("g++") or shutil.which("c++")
    if compiler is None or shutil.which("pkg-config") is None:
        _unavailable("no C++ compiler or pkg-config")
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", PKG], capture_output=True, text=True)
    if flags.returncode != 0:
        _unavailable(f"pkg-config knows no {PKG} (apt-get install libsdformat-dev)")
    digest = hashlib.sha256(SOURCE.read_bytes() + flags.stdout.encode()).hexdigest()[:16]
    binary = Path(tempfile.gettempdir()) / f"auv-studio-check-sdf-{digest}"
    if not binary.exists():
        partial = binary.with_suffix(f".{os.getpid()}.part")
        subprocess.run([compiler, "-O1", "-o", str(partial), str(SOURCE), *flags.stdout.split()], check=True)
        partial.replace(binary)
    return binary


def parse_sdf(binary: Path, path: Path) -> dict:
    """Return what libsdformat read from ``path`` (see check_sdf.cc for the fields)."""
    out = subprocess.run([str(binary), str(path)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)
