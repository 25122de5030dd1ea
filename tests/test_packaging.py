"""The package installs and runs anywhere: a wheel built from the tracked files, installed into a fresh
virtual environment, run from an unrelated folder — version, analysis of a preset, the studio's page
and every export."""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import urllib.request
import zipfile
from pathlib import Path

import pytest

from studio.cli import EXPORT_FORMATS

ROOT = Path(__file__).resolve().parent.parent


def _run(args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(args, capture_output=True, text=True, timeout=600, **kwargs)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv python, auv-studio script, an unrelated work folder) with the built wheel installed."""
    root = tmp_path_factory.mktemp("pkg")
    tracked = _run(["git", "ls-files", "-z"], cwd=ROOT)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout: the wheel is built from the tracked files")
    src = root / "src"
    for name in filter(None, tracked.stdout.split("\0")):
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, src / name)
    dist = root / "dist"
    built = _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", str(dist), str(src)]
    )
    assert built.returncode == 0, built.stderr[-3000:]
    (wheel,) = dist.glob("auv_studio-*.whl")
    venv = root / "venv"
    made = _run([sys.executable, "-m", "venv", str(venv)])
    assert made.returncode == 0, made.stderr
    python = venv / "bin" / "python"
    # The dependencies (numpy, numba, viser, ...) come from the environment running the tests, the
    # package itself only from the wheel. `--system-site-packages` would give the *base* interpreter's
    # packages, which is not this environment when the tests run in a virtual environment (a newcomer's
    # `python -m venv .venv`): a .pth file adds this environment's own site folders instead, after the
    # fresh venv's, so the wheel installed there comes first.
    site_dir = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"])
    assert site_dir.returncode == 0, site_dir.stderr
    Path(site_dir.stdout.strip(), "_test_dependencies.pth").write_text(
        "".join(f"{d}\n" for d in _dependency_dirs()), encoding="utf-8"
    )
    inst = _run([str(python), "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)])
    assert inst.returncode == 0, inst.stderr[-3000:]
    work = root / "elsewhere"
    work.mkdir()
    return python, venv / "bin" / "auv-studio", work, wheel


def _dependency_dirs() -> list[str]:
    """Return the folders this interpreter imports installed packages from, the checkout left out.

    Plain paths in a .pth file are added to sys.path without processing the .pth files inside them, so
    an editable install of this checkout there does not reach the fresh environment.
    """
    site_dirs = {*site.getsitepackages(), site.getusersitepackages()}
    site_dirs.update(sysconfig.get_path(k) for k in ("purelib", "platlib"))
    out = []
    for entry in sys.path:
        path = Path(entry or ".").resolve()
        if not path.is_dir() or path == ROOT or ROOT in path.parents:
            continue
        # Site folders (and what their .pth files add, such as Debian's dist-packages), not the
        # standard library, which the fresh environment has of its own.
        if str(path) in site_dirs or path.name in ("site-packages", "dist-packages"):
            out.append(str(path))
    return list(dict.fromkeys(out))


def test_the_fresh_environment_is_not_this_one(installed) -> None:
    python, _, work, _ = installed
    prefix = _run([str(python), "-c", "import sys; print(sys.prefix)"], cwd=work, env=_env(work))
    assert Path(prefix.stdout.strip()) != Path(sys.prefix)
    # The dependencies resolve (trimesh was what a venv's run could not import).
    deps = _run(
        [str(python), "-c", "import numpy, scipy, trimesh, viser, numba, yaml"], cwd=work, env=_env(work)
    )
    assert deps.returncode == 0, deps.stderr[-2000:]


def _env(work: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env["AUV_STUDIO_HOME"] = str(work / "home")
    return env


def test_the_wheel_carries_the_presets_meshes_licence_and_type_marker(installed) -> None:
    *_, wheel = installed
    names = zipfile.ZipFile(wheel).namelist()
    assert "studio/_data/presets/paper-oval-hover.yaml" in names
    assert any(n.startswith("studio/_data/meshes/") and n.endswith(".stl") for n in names)
    assert "studio/py.typed" in names
    assert any(n.endswith("licenses/LICENSE") for n in names)
    metadata = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("METADATA"))).decode()
    assert "License-Expression: Apache-2.0" in metadata


def test_the_installed_command_runs_from_an_unrelated_folder(installed) -> None:
    python, script, work, _ = installed
    where = _run([str(python), "-c", "import studio; print(studio.__file__)"], cwd=work, env=_env(work))
    assert "venv" in where.stdout, where.stdout  # the installed package, not the checkout
    version = _run([str(script), "--version"], cwd=work, env=_env(work))
    assert version.returncode == 0 and version.stdout.strip().startswith("auv-studio 0.")
    analysis = _run(
        [str(script), "analyze", "--preset", "paper-oval-hover", "--json"], cwd=work, env=_env(work)
    )
    assert analysis.returncode == 0, analysis.stderr[-2000:]
    assert json.loads(analysis.stdout)["rank"] == 6
    missing = _run([str(script), "analyze", "no-such-file.yaml"], cwd=work, env=_env(work))
    assert missing.returncode == 1 and "Traceback" not in missing.stderr


#: Every export through the installed package's command line, one format after another in one process of
#: the fresh environment: each format's own process would pay the ~3 s start-up (numpy, scipy, trimesh,
#: numba) fourteen times over. ``auv-studio`` itself, the script, is run by the test above.
EXPORT_ALL = """
import sys, traceback
from studio.cli import main
out = sys.argv[1]
for fmt in sys.argv[2:]:
    try:
        code = main(["export", "--preset", "vectored-8-heavy-rov", "--to", fmt, "-o", f"{out}/export-{fmt}"])
    except BaseException:
        traceback.print_exc()
        code = "raised"
    print("exit status", fmt, code)
"""


def test_every_export_runs_from_the_installed_package(installed) -> None:
    python, _, work, _ = installed
    done = _run([str(python), "-c", EXPORT_ALL, str(work), *EXPORT_FORMATS], cwd=work, env=_env(work))
    assert done.returncode == 0, done.stderr[-2000:]
    codes = dict(line.split()[2:] for line in done.stdout.splitlines() if line.startswith("exit status "))
    assert codes == dict.fromkeys(EXPORT_FORMATS, "0"), done.stderr[-3000:]
    for fmt in EXPORT_FORMATS:
        assert (work / f"export-{fmt}").stat().st_size > 0, fmt


def test_the_installed_studio_serves_its_page(installed) -> None:
    _, script, work, _ = installed
    with subprocess.Popen(
        [str(script), "serve", "--port", "0"],
        cwd=work,
        env=_env(work),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    ) as proc:
        try:
            assert proc.stdout is not None
            url = None
            for line in proc.stdout:
                if "AUV Studio:" in line and " at http://" in line:
                    url = line.split(" at ")[1].split()[0]
                    break
            assert url, "the studio did not start"
            with urllib.request.urlopen(url, timeout=30) as response:
                page = response.read().decode()
            assert "<html" in page.lower()
        finally:
            proc.terminate()
            proc.wait(timeout=30)
