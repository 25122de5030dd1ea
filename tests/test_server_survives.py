"""The studio survives what crashed it: many threads querying one hull mesh, and quick gizmo drags from two
tabs at once, sent over real websockets to ``auv-studio serve`` running in its own process."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from studio.geometry.surface import HullSurface
from studio.io.design_yaml import load_design
from studio.io.presets import load_preset, preset_path
from studio.vehicle.analysis import analyze

from .served import ServedStudio
from .viser_client import ViserClient

ROOT = Path(__file__).resolve().parent.parent

#: Rounds of slide, cast and depth query per thread. With the lock in studio.geometry.mesh_queries taken
#: out, 40 rounds crashed the child 5 runs of 5 ("double free or corruption", SIGSEGV) and 30 rounds 4 of 4,
#: on the 2-core machine; 150 rounds (48 s of the suite) bought no more certainty than that.
ROUNDS = 40

STRESS = textwrap.dedent("""
    import threading, numpy as np
    from studio.vehicle.analysis import analyze
    from studio.vehicle.checks import depth_inside_hull_m
    from studio.geometry.surface import HullSurface, slide
    from studio.io.presets import load_preset
    a = analyze(load_preset())
    surface = HullSurface(a.hull.mesh)
    t = a.design.thrusters[0]
    errors = []
    def work(k):
        rng = np.random.default_rng(k)
        try:
            for _ in range(ROUNDS):
                slide(surface, np.array(t.position_m), np.array(t.direction), rng.normal(size=3) * 0.2, mode="free")
                surface.cast(rng.normal(size=3), rng.normal(size=3))
                depth_inside_hull_m(a.hull.mesh, rng.normal(size=(4, 3)) * 0.2)
        except Exception as err:
            errors.append(repr(err))
    threads = [threading.Thread(target=work, args=(k,)) for k in range(16)]
    [th.start() for th in threads]
    [th.join() for th in threads]
    print("errors", errors)
""").replace("ROUNDS", str(ROUNDS))


def test_sixteen_threads_sliding_on_one_hull_do_not_crash() -> None:
    # In child processes: before the fix this segfaulted or aborted ("double free or corruption"), which
    # would take pytest down with it. Two runs, side by side: each is one process whose threads share one
    # GIL, so the two together use the machine's two cores in the time of one.
    runs = [
        subprocess.Popen(
            [sys.executable, "-c", STRESS],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        for _ in range(2)
    ]
    try:
        for run in runs:
            out, err = run.communicate(timeout=300)
            assert run.returncode == 0, f"exit {run.returncode}: {err[-2000:]}"
            assert "errors []" in out, out
    finally:
        for run in runs:
            if run.poll() is None:
                run.kill()
                run.communicate()


def test_only_mesh_queries_touches_trimeshs_spatial_index() -> None:
    """Every R-tree query goes through studio.geometry.mesh_queries, which holds the lock."""
    spatial = ("proximity", "ray", "triangles_tree", "nearest")
    offenders = [
        f"{path.relative_to(ROOT)}:{node.lineno} .{node.attr}"
        for path in (ROOT / "studio").rglob("*.py")
        if path.name != "mesh_queries.py"
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path)))
        if isinstance(node, ast.Attribute) and node.attr in spatial
    ]
    assert offenders == []


@pytest.fixture(scope="module")
def served(tmp_path_factory, simulator_compiled):
    root = tmp_path_factory.mktemp("served")
    design = root / "design.yaml"
    shutil.copy(preset_path("paper-oval-hover"), design)
    studio = ServedStudio(design, root / "home", "--allow-origin", "http://studio.lab:8443")
    yield studio
    studio.stop()


def _path(start, end, n):
    return [start + (end - start) * k / (n - 1) for k in range(n)]


def test_quick_drags_from_two_tabs_leave_the_server_up_and_the_design_consistent(served) -> None:
    a = analyze(load_preset())
    surface = HullSurface(a.hull.mesh)
    names = ("v-top-front", "h-front-starboard")
    thrusters = {t.name: t for t in a.design.thrusters}
    offsets = {n: surface.offset_of(thrusters[n].position_m) for n in names}
    tabs = [ViserClient(served.ws_url, decode=True), ViserClient(served.ws_url, decode=True)]
    ends = {}
    rng = np.random.default_rng(7)
    for _ in range(4):  # repeated: the crash came in 6 of 11 runs
        for tab, name in zip(tabs, names):
            owner = tab.select_thruster(name)  # each tab drags its own selected thruster's gizmo
            start = np.array(thrusters[name].position_m)
            end = start + rng.normal(size=3) * 0.04
            tab.drag(f"/vehicle/drag/{name}", _path(start, end, 120), owner=owner)  # back to back, no pacing
            ends[name] = end
        # Both tabs also fight over the same thruster; either release may reach the server last.
        fight = []
        for tab in tabs:
            owner = tab.select_thruster(names[0])
            end = np.array(thrusters[names[0]].position_m) + rng.normal(size=3) * 0.03
            tab.drag(
                f"/vehicle/drag/{names[0]}",
                _path(np.array(thrusters[names[0]].position_m), end, 60),
                owner=owner,
            )
            fight.append(end)

    def on_hull_at(position, name, end) -> bool:
        return np.allclose(position, surface.snap(end, offset_m=offsets[name]).position_m, atol=1e-6)

    def settled() -> bool:
        try:
            design = load_design(served.design)
        except Exception:  # noqa: BLE001 - the file is being replaced
            return False
        placed = {t.name: np.array(t.position_m) for t in design.thrusters}
        return on_hull_at(placed[names[1]], names[1], ends[names[1]]) and any(
            on_hull_at(placed[names[0]], names[0], end) for end in fight
        )

    assert served.wait_until(settled, timeout_s=60.0), served.log()[-3000:]
    assert served.alive(), served.log()[-3000:]
    for tab in tabs:
        assert not tab.closed
        tab.close()
    fresh = ViserClient(served.ws_url)  # and it still answers a new tab
    assert served.wait_until(lambda: fresh.received > 0)
    fresh.close()
    assert "Traceback" not in served.log(), served.log()[-3000:]


def test_serve_refuses_foreign_origins_and_admits_the_allowed_one(served) -> None:
    from websockets.exceptions import InvalidStatus

    with pytest.raises(InvalidStatus):
        ViserClient(served.ws_url, origin="http://evil.example")
    allowed = ViserClient(served.ws_url, origin="http://studio.lab:8443")
    assert not allowed.closed
    allowed.close()
