"""Keep numba's on-disk cache honest across edits of the compiled modules.

numba keys a cached function on its own source file only: when a compiled function inlines code from
another module (the RK4 loop inlines the equations of motion), editing that module leaves the caller's
cache stale and the old physics runs silently. This drops every cached kernel of the package when any
compiled module changed since the cache was written. It runs at package import, before any kernel is
loaded, and costs a hash of a few source files.

It also keeps a stamp saying the live simulator's kernels were compiled into the cache for these sources
(``warm_stamp``), so the studio knows at start whether it must compile them first (``studio.ui.warmup``).
"""

from __future__ import annotations

import hashlib
import os
import platform
from pathlib import Path
from typing import Any

__all__ = ["drop_stale_numba_cache", "is_warm", "mark_warm", "warm_stamp"]

#: The package folder as Python imported it (``os.path.abspath``, symbolic links kept), which is how numba
#: names a kernel's source folder.
_ROOT = Path(os.path.abspath(os.path.dirname(__file__)))
#: Every module that holds numba kernels (a test keeps the list true): editing any other module — the
#: run summaries, the comparison — leaves the compiled kernels valid and their cache in place.
_COMPILED = (
    "sim/allocator.py",
    "sim/batch.py",
    "sim/closed_loop.py",
    "sim/control.py",
    "sim/departure.py",
    "sim/dynamics.py",
    "sim/integrator.py",
    "physics/quaternion.py",
    "physics/box_qp.py",
    "physics/capacity_kernels.py",
    "physics/power_allocation.py",
    "physics/report_kernels.py",
    "physics/interaction.py",
    "physics/propeller.py",
    "geometry/rays.py",
)


def _cache_dir() -> str | None:
    """numba's cache location override, ``$NUMBA_CACHE_DIR`` (None or empty: unset, as numba reads it)."""
    return os.environ.get("NUMBA_CACHE_DIR") or None


def _cache_folders() -> list[Path]:
    """The folders numba writes this package's kernels to.

    numba (``numba.core.caching``) tries ``UserProvidedCacheLocator`` first: with ``NUMBA_CACHE_DIR`` set,
    the kernels of a source file ``F`` go to ``$NUMBA_CACHE_DIR/<name of F's folder>_<sha1 of F's folder's
    absolute path>``; otherwise ``InTreeCacheLocator`` puts them in the ``__pycache__`` beside ``F``.
    """
    cache_dir = _cache_dir()
    folders: list[Path] = []
    for pattern in _COMPILED:
        source_dir = os.path.dirname(os.path.abspath(_ROOT / pattern))
        if cache_dir is None:
            folder = Path(source_dir) / "__pycache__"
        else:
            digest = hashlib.sha1(source_dir.encode()).hexdigest()
            folder = Path(cache_dir) / f"{os.path.basename(source_dir)}_{digest}"
        if folder not in folders:
            folders.append(folder)
    return folders


def _stamp() -> Path:
    """The file recording which sources the cache in use was written for: beside the kernels, so a cache
    moved with ``NUMBA_CACHE_DIR`` has its own (one per checkout of the package sharing that folder)."""
    cache_dir = _cache_dir()
    if cache_dir is None:
        return _ROOT / "__pycache__" / "numba-sources.sha1"
    root = hashlib.sha1(str(_ROOT).encode()).hexdigest()[:12]
    return Path(cache_dir) / f"auv-studio-{root}-numba-sources.sha1"


def _sources_digest() -> str:
    digest = hashlib.sha1()
    for pattern in _COMPILED:
        for path in sorted(_ROOT.glob(pattern)):
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def drop_stale_numba_cache() -> bool:
    """Delete cached numba kernels if the compiled sources changed; return True if it did.

    Looks where numba caches them now: ``$NUMBA_CACHE_DIR`` when set, else the package's ``__pycache__``
    folders (``_cache_folders``)."""
    current = _sources_digest()
    stamp = _stamp()
    try:
        if stamp.is_file() and stamp.read_text() == current:
            return False
        for folder in _cache_folders():
            for cached in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(current)
    except OSError:
        # A read-only install cannot hold a cache either; numba then compiles in memory.
        return False
    return True


def warm_stamp() -> Path:
    """The file that says the simulator's kernels are in the cache numba uses now ($NUMBA_CACHE_DIR, or
    the package's own ``__pycache__`` folders)."""
    folder = os.environ.get("NUMBA_CACHE_DIR") or str(_ROOT / "__pycache__")
    return Path(folder) / "auv-studio-simulator-warm.txt"


def _machine() -> str:
    """The machine numba compiles for, as its cache tells machines apart: the target triple, the CPU's name
    and its features (numba keys each cached kernel on this ``magic_tuple``; another CPU, or NUMBA_CPU_NAME
    set otherwise, finds no kernel there and compiles afresh)."""
    from numba.core.registry import cpu_target

    context: Any = cpu_target.target_context  # a cached property numba's types do not see through
    return " ".join(map(str, context.codegen().magic_tuple()))


def _warm_key() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        numba_version = version("numba")
    except PackageNotFoundError:
        numba_version = "unknown"
    # The machine too: a cache copied to another CPU (a home folder moved, a CI cache restored) holds no
    # kernel numba would load there, and a stamp saying "warm" would make the studio skip its warm-up and
    # compile in the middle of a designer's first simulation.
    # And the package's folder: with NUMBA_CACHE_DIR set, numba files a kernel under its source folder's
    # absolute path, so a second checkout (a moved one, a git worktree) of the same sources finds no kernel
    # in a cache another checkout warmed; a stamp saying "warm" made its studio skip the warm-up and compile
    # in the middle of its first tab, whose panels then came 30 s late.
    return (
        f"{_sources_digest()} numba {numba_version} python {platform.python_version()} machine {_machine()}"
        f" package {_ROOT}"
    )


def is_warm() -> bool:
    """Whether the live simulator's kernels were compiled into the cache for the present sources."""
    try:
        return warm_stamp().read_text() == _warm_key()
    except OSError:
        return False


def mark_warm() -> None:
    """Record that the live simulator's kernels are in the cache (nothing happens if it cannot be written)."""
    stamp = warm_stamp()
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(_warm_key())
    except OSError:
        pass
