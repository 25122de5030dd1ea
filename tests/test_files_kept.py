"""Nothing the designer wrote is lost or silently rewritten: their file keeps its comments and gets a
backup, outputs never overwrite an input or an existing file unasked, one studio per working file, and
Ctrl-C during an optimisation keeps the best layout found."""

from __future__ import annotations

import dataclasses
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from studio.cli import main
from studio.errors import DesignError
from studio.io.design_yaml import load_design
from studio.io.presets import preset_path
from studio.ui.session import DesignSession

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def designer_file(tmp_path) -> Path:
    path = tmp_path / "my-vehicle.yaml"
    shutil.copy(preset_path("paper-oval-hover"), path)
    return path


def _comment_lines(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines() if line.startswith("#")]


def test_opening_a_designers_file_writes_nothing_and_an_edit_keeps_its_comments(designer_file) -> None:
    original = designer_file.read_bytes()
    comments = _comment_lines(designer_file)
    assert len(comments) >= 20
    session = DesignSession(load_design(designer_file), working_file=designer_file, designer_file=True)
    try:
        assert designer_file.read_bytes() == original  # opened, not rewritten
        session.edit(lambda d: dataclasses.replace(d, name="edited"), label="rename")
        assert _comment_lines(designer_file)[: len(comments)] == comments  # the header survives
        assert load_design(designer_file).name == "edited"
        assert session.backup_file is not None and session.backup_file.read_bytes() == original
        session.edit(lambda d: dataclasses.replace(d, name="edited again"), label="rename")
        assert session.backup_file.read_bytes() == original  # the backup is the file before the studio
    finally:
        session.close()


def test_a_second_studio_on_the_same_file_is_refused(designer_file) -> None:
    first = DesignSession(load_design(designer_file), working_file=designer_file, designer_file=True)
    try:
        with pytest.raises(DesignError, match="open in another AUV Studio"):
            DesignSession(load_design(designer_file), working_file=designer_file, designer_file=True)
    finally:
        first.close()
    DesignSession(load_design(designer_file), working_file=designer_file, designer_file=True).close()


def test_a_second_studio_on_the_default_working_file_uses_its_own(tmp_path) -> None:
    design = load_design(preset_path("paper-oval-hover"))
    working = tmp_path / "working-design.yaml"
    first = DesignSession.resume(working, fallback=design)
    second = DesignSession.resume(working, fallback=design)
    try:
        assert first.working_file == working.resolve()
        assert second.working_file == (tmp_path / "working-design-2.yaml").resolve()
        first.edit(lambda d: dataclasses.replace(d, name="first"), label="a")
        second.edit(lambda d: dataclasses.replace(d, name="second"), label="b")
        assert load_design(first.working_file).name == "first"  # neither overwrote the other
        assert load_design(second.working_file).name == "second"
    finally:
        first.close()
        second.close()


def test_outputs_never_overwrite_an_input_or_an_existing_file(tmp_path, designer_file, capsys) -> None:
    before = designer_file.read_bytes()
    assert main(["export", str(designer_file), "--to", "yaml", "-o", str(designer_file)]) == 2
    assert "also the input" in capsys.readouterr().err
    assert designer_file.read_bytes() == before
    out = tmp_path / "layout.csv"
    out.write_text("keep me")
    assert main(["export", str(designer_file), "--to", "csv", "-o", str(out)]) == 2
    assert "--force" in capsys.readouterr().err and out.read_text() == "keep me"
    assert main(["export", str(designer_file), "--to", "csv", "-o", str(out), "--force"]) == 0
    assert out.read_text().startswith("dof,")  # overwritten with --force
    compared = tmp_path / "cmp.md"
    compared.write_text("keep")
    assert (
        main(
            [
                "compare",
                "--preset",
                "simple-3-rov",
                "--preset",
                "torpedo-auv",
                "--no-simulation",
                "-o",
                str(compared),
            ]
        )
        == 2
    )
    assert compared.read_text() == "keep"


def test_the_design_name_does_not_decide_where_export_writes(tmp_path, designer_file, monkeypatch) -> None:
    text = designer_file.read_text().replace("name: paper-oval-hover", "name: ../../escaped")
    designer_file.write_text(text)
    work = tmp_path / "out"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["export", str(designer_file), "--to", "csv"]) == 0
    assert [p.name for p in work.iterdir()] == ["escaped.allocation.csv"]
    assert not list(tmp_path.parent.glob("escaped*"))


def test_an_unreachable_scheduler_is_one_line_and_exit_1(tmp_path, capsys, monkeypatch) -> None:
    import studio.parallel

    # Give up on the unreachable address after 2 s rather than the default 30 s.
    real = studio.parallel.Evaluator.__init__
    monkeypatch.setattr(
        studio.parallel.Evaluator, "__init__", lambda self, *a, **k: real(self, *a, **{**k, "timeout_s": 2.0})
    )
    code = main(
        [
            "optimize",
            "--preset",
            "paper-sphere-hover",
            "--thrusters",
            "6",
            "--generations",
            "1",
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--quiet",
            "-o",
            str(tmp_path / "x.yaml"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "127.0.0.1:9" in err


def test_ctrl_c_during_optimize_keeps_the_best_layout_and_exits_130(tmp_path) -> None:
    out = tmp_path / "best.yaml"
    with subprocess.Popen(
        [
            sys.executable,
            "-m",
            "studio",
            "optimize",
            "--preset",
            "paper-sphere-hover",
            "--thrusters",
            "6",
            "--objective",
            "sigma-min",
            "--generations",
            "100000",
            "--serial",
            "-o",
            str(out),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    ) as proc:
        piped_out, piped_err = proc.stdout, proc.stderr
        assert piped_out is not None and piped_err is not None
        # Wait until the progress bar reports a scored generation (a best layout exists), then Ctrl-C once.
        chunks: list[str] = []
        reader = threading.Thread(
            target=lambda: chunks.extend(iter(lambda: piped_err.read(1), "")), daemon=True
        )
        reader.start()
        deadline = time.monotonic() + 180
        while "evaluated" not in "".join(chunks) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert "evaluated" in "".join(chunks), "".join(chunks)
        proc.send_signal(signal.SIGINT)
        stdout = piped_out.read()
        proc.wait(timeout=240)
        reader.join(timeout=10)
        stderr = "".join(chunks)
    assert proc.returncode == 130, stderr[-2000:]
    assert "Traceback" not in stderr
    assert "stopped early" in stdout
    best = load_design(out)
    assert len(best.thrusters) == 6
