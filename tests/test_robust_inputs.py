"""Issue 23's inputs end in one clear line where they came from: a huge integer uploaded into the studio
reaches the uploading tab (and only it); the CLI's output paths are checked before the work starts; every
count is bounded; a bad scheduler address is one line; Ctrl-C during a sweep keeps the rows done."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import yaml

from studio.cli import main
from studio.io.design_yaml import load_design, loads
from studio.io.presets import preset_path
from studio.parallel import SERIAL, Evaluator, Interrupted
from studio.sweep.run import run_sweep
from studio.sweep.spec import load_sweep_spec

from .viser_client import ViserClient, wait_for

SWEEPS = Path(__file__).resolve().parent.parent / "sweeps"


def _paper_text_with(old: str, new: str) -> str:
    text = preset_path("paper-oval-hover").read_text(encoding="utf-8")
    assert old in text
    return text.replace(old, new, 1)


def test_a_5000_digit_integer_upload_is_refused_in_the_uploading_tab_only(studio, tab) -> None:
    other_ws = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}")
    try:
        assert wait_for(lambda: len(studio.tabs) >= 2, timeout_s=60.0)
        other = next(v for v in studio.tabs.values() if v is not tab)
        other_status = other.files.status.content
        before = tab.design
        data = yaml.safe_load(preset_path("paper-oval-hover").read_text(encoding="utf-8"))
        text = _paper_text_with(f"mass_kg: {data['mass']['mass_kg']}", "mass_kg: " + "9" * 5000)
        assert len(text.encode()) < 10_000
        tab.file_ops.upload_design("huge.yaml", text.encode())
        assert tab.design == before and studio.session.design == before
        status = tab.files.status.content
        assert (
            "Not opened" in status and "5000 characters" in status and "'mass\\_kg'" in status
        )  # the key, escaped for Markdown
        assert "unchanged" in status
        assert other.files.status.content == other_status  # the other tab is not told of it
    finally:
        other_ws.close()


def test_the_uploaded_preset_unchanged_still_opens(tab) -> None:
    # The control: the same path with the plain preset text opens it (the refusal above is the number's).
    text = preset_path("vectored-6-rov").read_text(encoding="utf-8")
    tab.file_ops.upload_design("rov.yaml", text.encode())
    assert tab.design.name == yaml.safe_load(text)["name"]


# ---- the CLI's outputs, counts and scheduler ----------------------------------------------------------


def _optimize(tmp_path, *extra: str) -> list[str]:
    return ["optimize", "--preset", "paper-sphere-hover", "--thrusters", "4", "--serial", "--quiet", *extra]


def test_optimize_refuses_the_report_and_the_design_in_one_file_before_it_runs(tmp_path, capsys) -> None:
    same = tmp_path / "x.yaml"
    assert main([*_optimize(tmp_path), "-o", str(same), "--report", str(same)]) == 2
    err = capsys.readouterr().err
    assert "--report" in err and "also the --output file" in err and len(err.splitlines()) == 1
    assert not same.exists()
    # The same file by two spellings is the same file.
    other = tmp_path / "sub" / ".." / "x.yaml"
    (tmp_path / "sub").mkdir()
    assert main([*_optimize(tmp_path), "-o", str(same), "--report", str(other)]) == 2
    assert "also the --output file" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["optimize", "sweep", "compare"])
def test_a_missing_output_folder_is_refused_before_the_work_starts(tmp_path, capsys, command) -> None:
    missing = tmp_path / "no-such-folder" / "out"
    argv = {
        "optimize": [*_optimize(tmp_path), "-o", str(missing) + ".yaml"],
        "sweep": ["sweep", str(SWEEPS / "oval-length-mass.yaml"), "--serial", "--quiet", "-o", str(missing)],
        "compare": [
            "compare",
            "--preset",
            "paper-oval-hover",
            "--preset",
            "vectored-6-rov",
            "-o",
            str(missing),
        ],
    }[command]
    # Refused before any work: the optimiser, the sweep and the comparison would each take seconds or
    # minutes; the refusal comes from the path check alone (no progress line was printed before it).
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "does not exist; create it first" in err and "no-such-folder" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "no-such-folder").exists()


def test_an_output_folder_that_cannot_take_a_file_is_refused(tmp_path, capsys) -> None:
    # A file where the folder should be.
    (tmp_path / "plain").write_text("x")
    assert main([*_optimize(tmp_path), "-o", str(tmp_path / "plain" / "x.yaml")]) == 2
    assert "is not a folder" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("flag", "value", "bound"),
    [
        ("--population", "100000", "1000"),
        ("--generations", "10000000", "100000"),
        ("--local-evaluations", "100000000000", "10000000"),
        ("--thrusters", "65", "64"),
        ("--workers", "100000", "1024"),
    ],
)
def test_every_optimiser_count_is_bounded_and_says_the_bound(tmp_path, capsys, flag, value, bound) -> None:
    argv = ["optimize", "--preset", "paper-sphere-hover", "--quiet", "-o", str(tmp_path / "x.yaml")]
    argv += ["--thrusters", "4"] if flag != "--thrusters" else []
    argv += [] if flag == "--workers" else ["--serial"]
    assert main([*argv, flag, value]) == 2
    err = capsys.readouterr().err
    assert f"{flag}: must be at most {bound}, got {value}" in err and len(err.strip().splitlines()) == 1


def test_the_bounds_match_the_core() -> None:
    from studio.cli import MAX_THRUSTERS
    from studio.vehicle.design import MAX_THRUSTERS as CORE_MAX_THRUSTERS

    assert MAX_THRUSTERS == CORE_MAX_THRUSTERS


@pytest.mark.parametrize("command", ["optimize", "sweep"])
@pytest.mark.parametrize("address", ["not-an-address", "tcp://host-without-port", "tcp://h:port"])
def test_a_bad_scheduler_address_is_one_line(tmp_path, capsys, command, address) -> None:
    argv = {
        "optimize": [
            "optimize",
            "--preset",
            "paper-sphere-hover",
            "--thrusters",
            "4",
            "-o",
            str(tmp_path / "x.yaml"),
        ],
        "sweep": ["sweep", str(SWEEPS / "oval-length-mass.yaml"), "-o", str(tmp_path / "x")],
    }[command]
    assert main([*argv, "--quiet", "--scheduler", address]) == 2
    err = capsys.readouterr().err
    assert err.startswith("auv-studio: error: --scheduler: ") and "tcp://host:8786" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


# ---- Ctrl-C during a sweep ------------------------------------------------------------------------------


def _big_spec(tmp_path) -> Path:
    spec = tmp_path / "big.yaml"
    spec.write_text(
        "name: big\nbase: paper-oval-hover\nmode: grid\nvariables:\n"
        "  - field: hull.length_m\n    range: {min: 0.46, max: 0.70, steps: 25}\n"
        "  - field: mass.mass_kg\n    range: {min: 13.5, max: 17.5, steps: 16}\n",
        encoding="utf-8",
    )
    return spec


@pytest.fixture(scope="module")
def big_sweep_rows(tmp_path_factory) -> dict[str, dict[str, str]]:
    """The complete sweep of ``_big_spec``, CSV row by variant: computed once for both places Ctrl-C is
    pressed (the sweep is deterministic and read only; it is 400 variants, ~10 CPU-s)."""
    full = run_sweep(load_sweep_spec(_big_spec(tmp_path_factory.mktemp("big"))))
    return {str(r["variant"]): r for r in csv.DictReader(full.to_csv().splitlines())}


class _CtrlC:
    """Press Ctrl-C (a real SIGINT to this process) once, from another thread, when ``armed`` is set."""

    def __init__(self) -> None:
        self.armed = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        self.armed.wait()
        os.kill(os.getpid(), signal.SIGINT)

    def join(self) -> None:
        self.armed.set()
        self._thread.join()


@pytest.mark.parametrize("where", ["--serial", "--workers=2"])
def test_ctrl_c_during_a_sweep_writes_the_rows_done_marked_partial(
    tmp_path, capsys, where, monkeypatch, big_sweep_rows
) -> None:
    from studio.sweep import run as sweep_run

    spec = _big_spec(tmp_path)
    press = _CtrlC()
    real_map = sweep_run.Evaluator.map
    calls = []

    def map_then_press(self, fn, context, items):
        # Ctrl-C is pressed while the second batch is being evaluated, so it lands inside it.
        calls.append(len(items))
        if len(calls) == 2:
            press.armed.set()
        return real_map(self, fn, context, items)

    monkeypatch.setattr(sweep_run.Evaluator, "map", map_then_press)
    prefix = tmp_path / "out"
    try:
        code = main(["sweep", str(spec), "-o", str(prefix), "--quiet", where])
    finally:
        press.join()
    assert code == 130
    err = capsys.readouterr().err
    assert "interrupted: wrote the" in err and "marks it partial" in err
    lines = (tmp_path / "out.csv").read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# partial: interrupted after ") and lines[0].endswith(
        "the variants missing were not scored"
    )
    done = int(lines[0].split("after ")[1].split(" of ")[0])
    assert 0 < calls[0] <= done < 400 and lines[0].split(" of ")[1].startswith("400 variants")
    assert len(lines) == 2 + done  # the note, the header, one line per variant done
    assert not (tmp_path / "out.html").exists()
    # The rows kept are the rows a complete sweep gives for those variants.
    rows = list(csv.DictReader(lines[1:]))
    assert all(big_sweep_rows[r["variant"]] == r for r in rows)
    assert [int(r["variant"]) for r in rows] == sorted(int(r["variant"]) for r in rows)


def test_a_serial_evaluator_interrupted_keeps_the_results_done() -> None:
    def stop_at_five(_context, item):
        if item == 5:
            raise KeyboardInterrupt
        return item * item

    with pytest.raises(Interrupted) as info:
        Evaluator(SERIAL).map(stop_at_five, None, range(10))
    assert info.value.done == {0: 0, 1: 1, 2: 4, 3: 9, 4: 16}


# ---- serve --preset wins over the autosave --------------------------------------------------------------


def test_serve_preset_opens_the_preset_and_keeps_the_autosave(tmp_path) -> None:
    home = tmp_path / "home"
    home.mkdir()
    autosave = home / "working-design.yaml"
    autosave.write_text(
        _paper_text_with("name: ", "name: my unsaved work  # was: ").replace("\n", "\n", 1), encoding="utf-8"
    )
    before = autosave.read_bytes()
    rov = yaml.safe_load(preset_path("vectored-6-rov").read_text(encoding="utf-8"))["name"]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["AUV_STUDIO_HOME"] = str(home)
    env["PYTHONPATH"] = str(Path(__file__).resolve().parent.parent)
    with subprocess.Popen(
        [sys.executable, "-m", "studio", "serve", "--preset", "vectored-6-rov", "--port", "0"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    ) as proc:
        try:
            assert proc.stdout is not None
            lines = []
            for line in proc.stdout:
                lines.append(line)
                if " at http://" in line:
                    break
            said = "".join(lines)
            assert f"AUV Studio: {rov} at http://" in said, said
            assert "opened" in said and "'my unsaved work'" in said and "is kept" in said
            url = said.split(" at http://")[1].split()[0]
            client = ViserClient(f"ws://{url}", decode=True)
            try:
                assert wait_for(
                    lambda: client.find(
                        "NotificationShowMessage",
                        lambda m: "kept" in str(m.get("props", {}).get("title", "")),
                    ),
                    timeout_s=120.0,
                ), "the page was not told the autosave is kept"
            finally:
                client.close()
        finally:
            proc.terminate()
            proc.wait(timeout=60)
    kept = home / "working-design.kept-1.yaml"
    # The copy holds the design that would have resumed (as the studio wrote it on resuming).
    assert load_design(kept) == loads(before.decode(), base_dir=preset_path("paper-oval-hover").parent)
    assert yaml.safe_load(kept.read_text(encoding="utf-8"))["name"] == "my unsaved work"
    assert yaml.safe_load(autosave.read_text(encoding="utf-8"))["name"] == rov
