"""Boundary-element added mass of a mesh or Myring hull: computed once, off the calling thread if wanted,
cached on disk.

A designer's mesh, and the Myring torpedo profile, have no closed-form added mass; the boundary-element solve (:mod:`studio.physics.bem`,
the ``bem`` extra) takes seconds, so its result is kept:

- in this process, per mesh content, scale, water density and panel budget;
- on disk, one JSON file per key under :func:`cache_dir` (``$AUV_STUDIO_BEM_CACHE``, else the user's data
  folder), so the next load, another process or a dask worker finds it instantly.

:func:`cached_added_mass` only looks (the hull model calls it on every analysis, within microseconds);
:func:`compute_added_mass` solves in the calling thread (the CLI, with a progress bar);
:func:`start_added_mass` solves in a child process — the solver holds the GIL for seconds at a time, so a
thread would freeze a server — and returns a :class:`BemJob` whose future completes with the result.

The result is about the mesh's own volume centroid in the file's (scaled) coordinates, so it does not
depend on where the design places the hull; :func:`studio.vehicle.hull_model.hull_model` moves it to the
body origin. A Myring hull is solved as the body of revolution it is (Capytaine's rotation symmetry,
:func:`studio.physics.bem.added_mass_bem_axisymmetric`) on its exact meridian, about its volume centroid,
at ``MYRING_PANELS_PER_DIAMETER`` panels across: within 0.3 % of twice as fine on REMUS 100
(tests/test_myring.py checks it against a 3-D solve of the same body).
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import sys
import threading
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from queue import Empty
from typing import Any

import numpy as np

from studio.geometry import load_hull_mesh
from studio.geometry.myring import myring_profile_xr
from studio.geometry.panels import sectors_for_panel_size
from studio.physics.bem import (
    DEFAULT_MAX_PANELS,
    BemAddedMass,
    BemUnavailableError,
    ProgressCallback,
    added_mass_bem,
    added_mass_bem_axisymmetric,
    bem_available,
    capytaine_version,
)
from studio.vehicle.design import Hull

__all__ = [
    "CACHE_ENV",
    "MYRING_PANELS_PER_DIAMETER",
    "BemJob",
    "cache_dir",
    "cache_key",
    "cached_added_mass",
    "compute_added_mass",
    "start_added_mass",
]

#: Environment variable naming the cache folder (tests point it at a temporary one).
CACHE_ENV = "AUV_STUDIO_BEM_CACHE"
#: Bump when the remeshing or the solve changes what a key's result would be.
CACHE_VERSION = 1
#: Panel size of a Myring hull's axisymmetric solve, as a fraction of its diameter: on REMUS 100, 10 and 20
#: panels across differ by 0.8 % in surge and under 0.1 % in sway and pitch, and 16 sits within 0.3 % of 20.
MYRING_PANELS_PER_DIAMETER = 16

_lock = threading.Lock()
_results: dict[str, BemAddedMass] = {}
_jobs: dict[str, BemJob] = {}
_digests: dict[tuple[str, int, int], str] = {}


def cache_dir() -> Path:
    """Return the folder of cached results: ``$AUV_STUDIO_BEM_CACHE`` or the user's data folder.

    The user's data folder is ``%LOCALAPPDATA%`` on Windows, ``~/Library/Application Support`` on macOS
    and ``$XDG_DATA_HOME`` (default ``~/.local/share``) elsewhere, with ``auv-studio/bem-added-mass``.
    """
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override)
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return base / "auv-studio" / "bem-added-mass"


def _require_mesh_hull(hull: Hull) -> tuple[Path, float]:
    if hull.shape != "mesh" or hull.file is None or hull.scale_m_per_unit is None:
        raise ValueError(
            f"boundary-element added mass is for mesh and Myring hulls, got shape {hull.shape!r}"
        )
    return Path(hull.file), float(hull.scale_m_per_unit)


def _myring_panels(hull: Hull) -> tuple[np.ndarray, int]:
    """The meridian and the sectors of a Myring hull's axisymmetric panel mesh."""
    shape = hull.myring
    panel_m = shape.diameter_m / MYRING_PANELS_PER_DIAMETER
    return myring_profile_xr(shape, panel_m=panel_m), sectors_for_panel_size(shape.diameter_m, panel_m)


def _file_digest(path: Path) -> str:
    """Return the SHA-256 of the file's bytes, remembered per (path, mtime, size)."""
    st = path.stat()
    memo = (str(path), st.st_mtime_ns, st.st_size)
    digest = _digests.get(memo)
    if digest is None:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        _digests[memo] = digest
    return digest


def cache_key(hull: Hull, rho_kg_m3: float, *, max_panels: int = DEFAULT_MAX_PANELS) -> str:
    """Return the cache key of a hull's result: its content (mesh bytes and scale, or the Myring profile's
    numbers), ρ, panel budget and solver."""
    parts: dict[str, Any] = {
        "rho_kg_m3": repr(float(rho_kg_m3)),
        "solver": capytaine_version(),
        "cache_version": CACHE_VERSION,
    }
    if hull.shape == "myring":
        parts["myring"] = [repr(float(v)) for v in hull.myring.__dict__.values()]
        parts["panels_per_diameter"] = MYRING_PANELS_PER_DIAMETER
    else:
        path, scale = _require_mesh_hull(hull)
        parts.update(mesh_sha256=_file_digest(path), scale_m_per_unit=repr(scale), max_panels=int(max_panels))
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:32]


def _cache_file(key: str) -> Path:
    return cache_dir() / f"{key}.json"


def cached_added_mass(
    hull: Hull, rho_kg_m3: float, *, max_panels: int = DEFAULT_MAX_PANELS
) -> BemAddedMass | None:
    """Return the known result for this mesh hull (this process, then the disk cache), or None.

    Never solves. Costs a ``stat`` of the mesh file and a dictionary lookup once the result is in memory.
    A damaged cache file is ignored (and solved again when asked).
    """
    try:
        key = cache_key(hull, rho_kg_m3, max_panels=max_panels)
    except OSError:
        return None
    with _lock:
        hit = _results.get(key)
    if hit is not None:
        return hit
    path = _cache_file(key)
    if not path.is_file():
        return None
    try:
        result = BemAddedMass.from_dict(json.loads(path.read_text(encoding="utf-8"))["result"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    with _lock:
        return _results.setdefault(key, result)


def _store(key: str, hull: Hull, result: BemAddedMass) -> BemAddedMass:
    """Keep a result in memory and write it to the disk cache atomically (a failed write is not fatal)."""
    with _lock:
        result = _results.setdefault(key, result)
    record = {
        "key": key,
        "mesh_file": Path(hull.file or "").name if hull.shape == "mesh" else "myring",
        "scale_m_per_unit": hull.scale_m_per_unit,
        "result": result.to_dict(),
    }
    target = _cache_file(key)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps(record, indent=1), encoding="utf-8")
        os.replace(tmp, target)
    except OSError:
        # A read-only or full disk costs the next load a new solve, nothing more.
        pass
    return result


def _solve_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    rho_kg_m3: float,
    max_panels: int,
    progress: ProgressCallback | None,
) -> BemAddedMass:
    """Remesh the hull to the panel budget and solve about its volume centroid."""
    import trimesh

    from studio.geometry.panels import bem_panel_mesh

    if progress is not None:
        progress(0.0, "remeshing")
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    cx, cy, cz = (float(c) for c in mesh.center_mass)
    centre = (cx, cy, cz)
    panels = bem_panel_mesh(mesh, max_panels=max_panels)

    def scaled(fraction: float, stage: str) -> None:
        if progress is not None:
            progress(0.05 + 0.95 * fraction, stage)

    result = added_mass_bem(
        np.asarray(panels.vertices),
        np.asarray(panels.faces),
        rho_kg_m3=rho_kg_m3,
        rotation_centre_m=centre,
        progress=scaled,
    )
    ratio = float(panels.metadata["volume_ratio"])
    return BemAddedMass(
        matrix=result.matrix,
        rotation_centre_m=result.rotation_centre_m,
        rho_kg_m3=result.rho_kg_m3,
        panels=result.panels,
        solver=result.solver,
        elapsed_s=result.elapsed_s,
        asymmetry=result.asymmetry,
        method=result.method,
        notes=(f"remeshed from {len(faces)} faces, volume ratio {ratio:.4f}",),
    )


def _load(hull: Hull) -> tuple[np.ndarray, np.ndarray]:
    """What the solve needs: a mesh's (vertices, faces), or a Myring's (meridian, [sectors])."""
    if hull.shape == "myring":
        profile, sectors = _myring_panels(hull)
        return profile, np.array([sectors], dtype=np.int64)
    path, scale = _require_mesh_hull(hull)
    mesh = load_hull_mesh(path, scale_m_per_unit=scale, field="hull.file")
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)


def _solve(
    points: np.ndarray,
    cells: np.ndarray,
    rho_kg_m3: float,
    max_panels: int,
    progress: ProgressCallback | None,
) -> BemAddedMass:
    """Solve what :func:`_load` gave: a body of revolution when ``cells`` holds only its sector count."""
    if points.shape[1] == 2:
        return added_mass_bem_axisymmetric(
            points, sectors=int(cells[0]), rho_kg_m3=rho_kg_m3, progress=progress
        )
    return _solve_mesh(points, cells, rho_kg_m3, max_panels, progress)


def compute_added_mass(
    hull: Hull,
    rho_kg_m3: float,
    *,
    max_panels: int = DEFAULT_MAX_PANELS,
    progress: ProgressCallback | None = None,
) -> BemAddedMass:
    """Return this mesh hull's boundary-element added mass, solving in this thread unless known.

    Raises
    ------
    BemUnavailableError
        If the ``bem`` extra is not installed.
    DesignError
        If the mesh file cannot be used (``hull.file``).
    """
    known = cached_added_mass(hull, rho_kg_m3, max_panels=max_panels)
    if known is not None:
        if progress is not None:
            progress(1.0, "done (cached)")
        return known
    if not bem_available():
        raise BemUnavailableError()
    key = cache_key(hull, rho_kg_m3, max_panels=max_panels)
    vertices, faces = _load(hull)
    return _store(key, hull, _solve(vertices, faces, rho_kg_m3, max_panels, progress))


def _child(vertices: np.ndarray, faces: np.ndarray, rho: float, max_panels: int, queue: Any) -> None:
    """Child-process entry: solve and send progress and the result (or the error) back."""
    try:
        result = _solve(
            vertices, faces, rho, max_panels, lambda fraction, stage: queue.put(("progress", fraction, stage))
        )
        queue.put(("done", result.to_dict()))
    except BaseException as err:  # noqa: BLE001 - the parent must hear of any failure, or its future never ends
        queue.put(("error", f"{type(err).__name__}: {err}"))


class BemJob:
    """A boundary-element solve running in a child process.

    ``future`` completes with the :class:`~studio.physics.bem.BemAddedMass` (also cached, so the next
    analysis of the hull uses it) or with the error; ``cancel()`` stops the child.
    """

    def __init__(self, key: str, future: Future) -> None:
        self.key = key
        self.future = future
        self._process: Any = None

    @property
    def done(self) -> bool:
        """True once the solve finished, failed or was cancelled."""
        return self.future.done()

    def cancel(self) -> None:
        """Stop the solve: the future is cancelled, the child ended, nothing cached."""
        self.future.cancel()
        process = self._process
        if process is not None and process.is_alive():
            process.terminate()


def start_added_mass(
    hull: Hull,
    rho_kg_m3: float,
    *,
    max_panels: int = DEFAULT_MAX_PANELS,
    progress: ProgressCallback | None = None,
    on_done: Callable[[Future], None] | None = None,
) -> BemJob:
    """Solve this mesh hull's added mass in a child process and return the job at once.

    A known result completes the job immediately; a solve already running for the same key is shared
    (its progress goes to the first caller's callback). ``progress(fraction, stage)`` and ``on_done(future)``
    are called from a watcher thread of this process, so a UI must hand them to its own loop if needed.

    Raises
    ------
    BemUnavailableError
        If the ``bem`` extra is not installed.
    DesignError
        If the mesh file cannot be used.
    """
    key = cache_key(hull, rho_kg_m3, max_panels=max_panels)
    known = cached_added_mass(hull, rho_kg_m3, max_panels=max_panels)
    future: Future = Future()
    if on_done is not None:
        future.add_done_callback(on_done)
    if known is not None:
        if progress is not None:
            progress(1.0, "done (cached)")
        future.set_result(known)
        return BemJob(key, future)
    if not bem_available():
        raise BemUnavailableError()
    with _lock:
        running = _jobs.get(key)
        if running is not None and not running.done:
            if on_done is not None:
                running.future.add_done_callback(on_done)
            return running
        job = BemJob(key, future)
        _jobs[key] = job
    vertices, faces = _load(hull)
    # Spawn, not fork: a server process has threads (and sockets) that a forked child must not inherit.
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(
        target=_child, args=(vertices, faces, float(rho_kg_m3), int(max_panels), queue), daemon=True
    )
    job._process = process
    process.start()

    def watch() -> None:
        try:
            while True:
                if future.cancelled():
                    process.terminate()
                    return
                try:
                    message = queue.get(timeout=0.5)
                except Empty:  # nothing within 0.5 s: check the child is still there
                    if not process.is_alive():
                        if not future.done():
                            code = process.exitcode
                            future.set_exception(
                                RuntimeError(f"the boundary-element solve stopped (exit {code})")
                            )
                        return
                    continue
                kind = message[0]
                if kind == "progress":
                    if progress is not None:
                        progress(float(message[1]), str(message[2]))
                elif kind == "done":
                    result = _store(key, hull, BemAddedMass.from_dict(message[1]))
                    if not future.done():
                        future.set_result(result)
                    return
                else:
                    if not future.done():
                        future.set_exception(RuntimeError(f"the boundary-element solve failed: {message[1]}"))
                    return
        finally:
            process.join(timeout=5.0)
            with _lock:
                if _jobs.get(key) is job:
                    del _jobs[key]

    threading.Thread(target=watch, name=f"bem-{key[:8]}", daemon=True).start()
    return job
