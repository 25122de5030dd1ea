"""The stale-kernel guard looks where numba really caches: ``$NUMBA_CACHE_DIR`` when it is set.

The reference is numba itself: a small package laid out like ours has a ``cache=True`` kernel compiled
in a child process, and the files numba wrote are what the guard must keep (sources unchanged) or drop
(a compiled module edited).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import studio._numba_cache as cache

KERNEL = """\
from numba import njit


@njit(cache=True)
def twice(x):
    return {factor} * x
"""


def _compile(root: Path, cache_dir: Path | None) -> None:
    """Run the kernel in ``root/sim/dynamics.py`` once in a child process, so numba caches it."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    subprocess.run(
        [sys.executable, "-c", "import dynamics; assert dynamics.twice(2.0) > 0"],
        cwd=root / "sim",
        env=env,
        check=True,
        timeout=300,
    )


def _kernels(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc")}


def _kernels_for_root() -> set[Path]:
    """The kernels in the cache folders numba reads for the package folder ``cache._ROOT`` names."""
    return set().union(*(_kernels(folder) for folder in cache._cache_folders() if folder.exists()))


@pytest.fixture
def package(tmp_path, monkeypatch) -> Path:
    """A package folder with one compiled module (``sim/dynamics.py``) and one plain module."""
    root = tmp_path / "pkg"
    (root / "sim").mkdir(parents=True)
    (root / "physics").mkdir()
    (root / "sim" / "dynamics.py").write_text(KERNEL.format(factor=2.0))
    (root / "physics" / "quaternion.py").write_text("y = 2\n")
    monkeypatch.setattr(cache, "_ROOT", root)
    return root


def test_with_numba_cache_dir_the_kernels_numba_wrote_there_are_kept_then_dropped_on_an_edit(
    package, tmp_path, monkeypatch
) -> None:
    cache_dir = tmp_path / "numba-cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache_dir))
    assert cache.drop_stale_numba_cache()  # first sight: no stamp for this cache, nothing trusted
    _compile(package, cache_dir)
    written = _kernels(cache_dir)
    assert written, "numba wrote no kernel into NUMBA_CACHE_DIR"
    assert {p.parent for p in written} <= set(cache._cache_folders())
    assert not _kernels(package)  # nothing in the package's own __pycache__: the override is used
    assert not cache.drop_stale_numba_cache() and _kernels(cache_dir) == written  # unchanged: kept
    (package / "sim" / "dynamics.py").write_text(KERNEL.format(factor=3.0))
    assert cache.drop_stale_numba_cache()
    assert not _kernels(cache_dir)  # the edit dropped what numba had cached there


def test_an_edit_drops_only_this_packages_kernels_from_a_shared_numba_cache_dir(
    package, tmp_path, monkeypatch
) -> None:
    cache_dir = tmp_path / "numba-cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache_dir))
    other = cache_dir / "sim_0123456789abcdef0123456789abcdef01234567" / "other.twice-5.py311.nbi"
    other.parent.mkdir(parents=True)
    other.write_text("another checkout's kernel")
    assert cache.drop_stale_numba_cache()
    assert other.exists()


def test_without_numba_cache_dir_the_kernels_beside_the_sources_are_the_ones_checked(
    package, monkeypatch
) -> None:
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    assert cache.drop_stale_numba_cache()
    _compile(package, None)
    written = _kernels(package / "sim" / "__pycache__")
    assert written
    assert not cache.drop_stale_numba_cache() and _kernels(package) == written
    (package / "physics" / "quaternion.py").write_text("y = 3\n")  # any compiled module counts
    assert cache.drop_stale_numba_cache()
    assert not _kernels(package)


def test_an_empty_numba_cache_dir_means_unset_as_numba_reads_it(package, monkeypatch) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", "")
    assert cache._cache_folders()[0] == package / "sim" / "__pycache__"
    assert cache._stamp() == package / "__pycache__" / "numba-sources.sha1"


def test_the_warm_stamp_names_the_machine_numba_compiles_for(tmp_path, monkeypatch) -> None:
    """A cache warmed on one CPU is not warm on another: numba keys its cached kernels on the CPU's name
    and features (its codegen's ``magic_tuple``), so there it would compile everything afresh."""
    from numba.core.registry import cpu_target

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    context: Any = cpu_target.target_context  # a cached property numba's types do not see through
    triple, cpu_name, features = context.codegen().magic_tuple()
    cache.mark_warm()
    stamp = cache.warm_stamp().read_text()
    assert cpu_name in stamp and features in stamp and triple in stamp
    assert cache.is_warm()
    monkeypatch.setattr(cache, "_machine", lambda: f"{triple} another-cpu {features}")
    assert not cache.is_warm()


def test_a_cache_warmed_for_one_checkout_is_not_warm_for_another_of_the_same_sources(
    package, tmp_path, monkeypatch
) -> None:
    """numba files a kernel under its source folder's absolute path: the same sources in another folder (a
    moved checkout, a git worktree) find no kernel in the cache the first one warmed, so the stamp must not
    say warm there (its studio skipped the warm-up and compiled under its first tab)."""
    import shutil

    cache_dir = tmp_path / "numba-cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache_dir))
    cache.drop_stale_numba_cache()
    _compile(package, cache_dir)
    cache.mark_warm()
    assert cache.is_warm()
    assert _kernels_for_root()
    other = tmp_path / "elsewhere" / "pkg"
    shutil.copytree(package, other)
    monkeypatch.setattr(cache, "_ROOT", other)
    assert not _kernels_for_root(), (
        "numba found the first checkout's kernels for the second: the stamp could then stay"
    )
    assert not cache.is_warm()
    _compile(other, cache_dir)  # what the studio's warm-up does there, then says so
    cache.mark_warm()
    assert cache.is_warm()
    assert _kernels_for_root()
