"""The studio's Optimise tab driven from Python (a real viser server, no browser): run, compare, preview,
accept and undo, discard, stop, and refused settings."""

from __future__ import annotations

import time
from collections.abc import Callable

import pytest

from studio.io.presets import load_preset
from studio.optimize import Objective
from studio.ui.panels.optimise import ACCEPT_LABEL, TABLE_HINT, design_score
from studio.ui.text import md_text

#: Settings of a search that ends in about a second on the 8-thruster default preset.
QUICK = {"generations": 15, "population": 6, "refinement": 200, "evaluate": "this process"}


def wait_until(condition: Callable[[], bool], timeout_s: float = 30.0) -> None:
    """Poll ``condition`` until it holds; fail the test after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"condition not met within {timeout_s} s")
        time.sleep(0.01)


def quick(tab, **values):
    """Set the Optimise controls to a small search (plus ``values``) and return the panel."""
    panel = tab.optimise
    for name, value in {**QUICK, **values}.items():
        getattr(panel.controls, name).value = value
    return panel


def run_to_end(panel) -> None:
    assert panel.run()
    wait_until(lambda: not panel.running)


def test_a_small_run_completes_and_shows_the_comparison(studio, tab) -> None:
    panel = quick(tab, count=6)
    run_to_end(panel)
    out = panel.outcome
    assert out is not None and out.result.best is not None and not out.result.stopped
    names = out.candidate.design.thruster_names
    assert names == ("T1s", "T1p", "T2s", "T2p", "T3s", "T3p")
    table = panel.controls.table.content
    assert "| | open design | optimised |" in table
    for row in ("objective: capacity", "rank · lost", "σ_min (N)", "thrust–drag offsets", "yaw (N·m)"):
        assert row in table
    assert ", ".join(names) in table
    assert "**Done**" in panel.controls.status.content
    assert panel.controls.progress.value == 100.0
    # The open design's objective is scored as the optimiser scores its candidates: scoring the
    # candidate's own analysis the same way gives back the optimiser's value.
    again = design_score(out.candidate, out.problem.objective)
    assert again.value == pytest.approx(out.result.best.score.value, rel=1e-6)
    assert out.base_score.value == pytest.approx(
        min(
            min(-out.base.max_wrench[k, 0], out.base.max_wrench[k, 1])
            / (1.0 if k < 3 else out.base.reference_length_m)
            for k in range(6)
        ),
        rel=1e-6,
    )
    # The preview: one arrow set, a mount and a label per placed thruster, under /vehicle/optimise.
    ghosts = panel.ghost_names
    assert len(ghosts) == 1 + 2 * len(names) and all(n.startswith("/vehicle/optimise/") for n in ghosts)
    panel.controls.preview.value = False
    assert panel.ghost_names == ()
    panel.controls.preview.value = True
    assert len(panel.ghost_names) == len(ghosts)
    # Nothing is applied until Accept.
    assert studio.session.design.thruster_names == load_preset().thruster_names


def test_accept_applies_the_layout_as_one_undo_step(studio, tab) -> None:
    before = studio.session.design
    panel = quick(tab, count=6)
    run_to_end(panel)
    best = panel.outcome.result.best.design
    assert panel.accept()
    assert studio.session.design == best
    assert studio.session.history_labels[-1] == ACCEPT_LABEL
    assert panel.outcome is None and panel.ghost_names == ()
    assert set(tab.thrusters.pick.options) == set(best.thruster_names)  # the studio shows the new layout
    assert studio.report_shown() and "without T1s" in tab.analysis_panel.report.content
    assert studio.session.undo()
    assert studio.session.design == before


def test_keeping_thrusters_fixed_keeps_them_in_the_result(studio, tab) -> None:
    kept = ("v-top-front", "v-top-aft")
    panel = quick(tab, count=4, fixed=", ".join(kept))
    run_to_end(panel)
    design = panel.outcome.result.best.design
    assert design.thruster_names[:2] == kept
    old = {t.name: t for t in studio.session.design.thrusters}
    assert all(t == old[t.name] for t in design.thrusters[:2])
    assert len(panel.ghost_names) == 1 + 2 * 4  # only the placed thrusters are drawn as ghosts


def test_discard_leaves_the_design_unchanged(studio, tab) -> None:
    before = studio.session.design
    revision = studio.session.revision
    panel = quick(tab, count=6)
    run_to_end(panel)
    assert panel.ghost_names
    panel.discard()
    assert panel.outcome is None and panel.ghost_names == ()
    assert studio.session.design == before and studio.session.revision == revision
    assert panel.controls.table.content == TABLE_HINT
    assert "unchanged" in panel.controls.status.content
    assert not panel.accept()  # nothing left to accept
    assert studio.session.design == before


def test_stop_ends_a_long_run_early_with_the_best_so_far(studio, tab) -> None:
    panel = quick(tab, count=6, generations=5000)
    assert panel.run()
    assert not panel.controls.stop.disabled and panel.controls.run.disabled
    wait_until(lambda: "generation" in panel.controls.status.content)
    panel.stop()
    wait_until(lambda: not panel.running, timeout_s=20.0)
    out = panel.outcome
    assert out is not None and out.result.stopped and out.result.generations < 5000
    assert "stopped early" in panel.controls.table.content
    assert "**Stopped**" in panel.controls.status.content
    assert not panel.controls.run.disabled and panel.controls.stop.disabled


def test_a_second_run_is_refused_while_one_is_going(studio, tab) -> None:
    panel = quick(tab, count=6, generations=5000)
    assert panel.run()
    assert not panel.run()
    assert "already" in panel.controls.status.content
    panel.stop()
    wait_until(lambda: not panel.running, timeout_s=20.0)


@pytest.mark.parametrize(
    ("values", "message"),
    [
        (
            {"fixed": "h-front-starboard, no-such-thruster"},
            "fixed[1]: names no thruster of the design: 'no-such-thruster'",
        ),
        ({"count": 0}, "thrusters to place: must be a whole number ≥ 1, got 0"),
        ({"count": 5}, "count: a symmetric group places mirror pairs"),
        ({"min_spacing_m": -0.1}, "min spacing (m): must be a distance ≥ 0 m"),
        ({"population": 3}, "population per parameter: must be a whole number ≥ 4, got 3"),
    ],
)
def test_a_bad_setting_shows_the_error_and_starts_nothing(studio, tab, values, message) -> None:
    before = studio.session.design
    panel = quick(tab, **values)
    assert not panel.run()
    assert not panel.running and panel.outcome is None
    status = panel.controls.status.content
    assert status.startswith("**Not started:**") and md_text(message) in status  # escaped for Markdown
    assert studio.session.design == before
    assert panel.controls.table.content == TABLE_HINT


def test_no_required_dof_is_refused(studio, tab) -> None:
    panel = quick(tab)
    for box in panel.controls.dofs.values():
        box.value = False
    assert not panel.run()
    assert "required DoF: tick at least one DoF" in panel.controls.status.content


def test_accept_is_refused_when_the_design_changed_during_the_run(studio, tab) -> None:
    panel = quick(tab, count=6)
    run_to_end(panel)
    tab.select("h-aft-port")
    tab.delete()
    edited = studio.session.design
    assert "h-aft-port" not in edited.thruster_names
    assert not panel.accept()
    assert "changed since this run started" in panel.controls.status.content
    assert studio.session.design == edited


def test_the_sigma_min_objective_scores_its_own_rows(studio, tab) -> None:
    panel = quick(tab, count=6, objective="sigma-min")
    for dof in ("roll", "pitch"):
        panel.controls.dofs[dof].value = False
    run_to_end(panel)
    out = panel.outcome
    assert out.problem.objective == Objective("sigma-min", dofs=("surge", "sway", "heave", "yaw"))
    assert out.result.best.score.value == pytest.approx(out.result.best.score.sigma_min_n)
    assert "objective: sigma-min" in panel.controls.table.content
    assert "**roll" not in panel.controls.table.content and "**surge" in panel.controls.table.content


def test_the_default_local_cluster_gives_the_serial_layout(studio, tab) -> None:
    panel = quick(tab, count=6)
    run_to_end(panel)
    serial = panel.outcome.result
    panel.discard()
    panel.controls.evaluate.value = "local Dask cluster"
    run_to_end(panel)
    clustered = panel.outcome.result
    assert (
        "local Dask cluster" in clustered.evaluator
        and "on local Dask cluster" in panel.controls.table.content
    )
    assert clustered.best.parameters == serial.best.parameters
    assert clustered.best.score == serial.best.score
    # The cluster is kept for the next run, and stopped with the studio.
    kept = panel._evaluator
    panel.discard()
    run_to_end(panel)
    assert panel._evaluator is kept


def test_an_unreachable_scheduler_is_reported_and_changes_nothing(studio, tab) -> None:
    before = studio.session.design
    panel = quick(tab, count=6, evaluate="Dask scheduler", scheduler="")
    assert not panel.run()
    assert "scheduler address" in panel.controls.status.content
    panel.controls.scheduler.value = "tcp://127.0.0.1:9"
    panel._evaluator_timeout_s = 1.0
    run_to_end(panel)
    assert "**Not run:**" in panel.controls.status.content and "127.0.0.1:9" in panel.controls.status.content
    assert panel.outcome is None and studio.session.design == before
