"""Evaluation on Dask: the same results serially, on a local cluster and on a scheduler in another process."""

from __future__ import annotations

import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from studio.io.presets import load_preset
from studio.optimize import LayoutProblem, Objective, SearchSettings, ThrusterGroup, optimize_layout
from studio.optimize.search import energy, prepare
from studio.parallel import LOCAL, SERIAL, Evaluator

SETTINGS = SearchSettings(seed=11, max_generations=6, population=5, local_max_evaluations=150)


@pytest.fixture(scope="module")
def problem_and_design():
    design = load_preset("paper-oval-hover")
    problem = LayoutProblem(groups=(ThrusterGroup(6, symmetric=True),), objective=Objective("mix"))
    return design, problem


@pytest.fixture(scope="module")
def serial_result(problem_and_design):
    design, problem = problem_and_design
    return optimize_layout(design, problem, SETTINGS, evaluator=Evaluator(SERIAL))


def _same(a, b) -> None:
    assert a.best.parameters == b.best.parameters
    assert a.best.score == b.best.score
    assert [h.best_value for h in a.history] == [h.best_value for h in b.history]
    assert [c.parameters for c in a.others] == [c.parameters for c in b.others]
    assert a.evaluations == b.evaluations


def test_local_cluster_gives_the_serial_result(problem_and_design, serial_result):
    design, problem = problem_and_design
    with Evaluator(LOCAL, n_workers=2) as ev:
        assert ev.n_workers == 2
        assert "local Dask cluster" in ev.description
        result = optimize_layout(design, problem, SETTINGS, evaluator=ev)
        # The map itself: order kept, every item scored on its own.
        prepared = prepare(design, problem)
        rng = np.random.default_rng(0)
        lo, hi = np.array(prepared.bounds).T
        xs = list(rng.uniform(lo, hi, size=(37, len(lo))))
        assert ev.map(energy, prepared, xs) == [energy(prepared, x) for x in xs]
        # No dashboard, and nothing on the dashboard's port 8787: the scheduler's health routes sit on a
        # free loopback port.
        assert ev._cluster is not None and ev._cluster.scheduler is not None
        http = ev._cluster.scheduler.http_server
        host, port = http.address, http.port
        assert host == "127.0.0.1" and port != 8787
        with pytest.raises(urllib.error.HTTPError) as missing:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=10)
        assert missing.value.code == 404
        missing.value.close()
    _same(result, serial_result)


@pytest.fixture
def scheduler_in_another_process(tmp_path: Path):
    """A ``dask scheduler`` and one ``dask worker`` in their own processes, on loopback."""
    scheduler_file = tmp_path / "scheduler.json"
    common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    scheduler = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "dask",
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(scheduler_file),
        ],
        **common,
    )
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() or not scheduler_file.read_text().strip():
            if time.monotonic() > deadline or scheduler.poll() is not None:
                raise RuntimeError("the dask scheduler did not start")
            time.sleep(0.05)
        import json

        address = json.loads(scheduler_file.read_text())["address"]
        worker = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dask",
                "worker",
                address,
                "--host",
                "127.0.0.1",
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
            **common,
        )
        yield address
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    proc.kill()


def test_a_scheduler_in_another_process_gives_the_serial_result(
    problem_and_design, serial_result, scheduler_in_another_process, tmp_path
):
    design, problem = problem_and_design
    address = scheduler_in_another_process
    assert address.startswith("tcp://127.0.0.1:")
    with Evaluator(address, timeout_s=60) as ev:
        assert address in ev.description and ev.n_workers == 1
        result = optimize_layout(design, problem, SETTINGS, evaluator=ev)
    _same(result, serial_result)
    # The command line: --scheduler ADDRESS writes the same design as --serial.
    from studio.cli import main

    common = [
        "optimize",
        "--thrusters",
        "6",
        "--symmetric",
        "--objective",
        "mix",
        "--seed",
        "11",
        "--generations",
        "6",
        "--population",
        "5",
        "--local-evaluations",
        "150",
        "--quiet",
    ]
    assert main([*common, "--scheduler", address, "-o", str(tmp_path / "cluster.yaml")]) == 0
    assert main([*common, "--serial", "-o", str(tmp_path / "serial.yaml")]) == 0
    assert (tmp_path / "cluster.yaml").read_text() == (tmp_path / "serial.yaml").read_text()


def test_bad_scheduler_addresses_are_refused():
    with pytest.raises(ValueError, match="scheduler"):
        Evaluator("  ")
    with pytest.raises(ValueError, match="n_workers"):
        Evaluator(LOCAL, n_workers=0)
    with pytest.raises(ConnectionError, match=r"127\.0\.0\.1:9"):
        Evaluator("tcp://127.0.0.1:9", timeout_s=1).start()


def test_serial_evaluator_needs_no_cluster():
    ev = Evaluator(SERIAL)
    assert ev.map(pow, 2, [1, 2, 3]) == [2, 4, 8]
    assert ev.map(pow, 2, []) == []
    assert ev.n_workers == 1 and ev.description.startswith("serial")
