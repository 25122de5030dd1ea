"""Saves the disk refuses: a read-only working folder and a full disk keep the design in memory, say so in the
page, and never leave half a file — checked on real file systems (a read-only bind mount and a 64 KiB tmpfs,
which need root; elsewhere these tests are skipped)."""

from __future__ import annotations

import dataclasses
import subprocess
from pathlib import Path

import pytest

from studio.io.design_yaml import load_design
from studio.io.presets import load_preset, preset_path
from studio.ui.session import DesignSession

from .viser_client import wait_for


def _run(*command: str) -> bool:
    return subprocess.run(command, capture_output=True).returncode == 0


@pytest.fixture
def read_only(tmp_path):
    """Make a folder read-only (a read-only bind mount over it) and writable again, as a context."""
    mounted: list[Path] = []

    class ReadOnly:
        def on(self, folder: Path) -> None:
            if not (_run("mount", "--bind", str(folder), str(folder))):
                pytest.skip("cannot bind-mount here (needs root)")
            mounted.append(folder)
            assert _run("mount", "-o", "remount,bind,ro", str(folder), str(folder))

        def off(self) -> None:
            while mounted:
                assert _run("umount", str(mounted.pop()))

    ro = ReadOnly()
    yield ro
    ro.off()


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KiB tmpfs."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if not _run("mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)):
        pytest.skip("cannot mount a tmpfs here (needs root)")
    yield disk
    _run("umount", "-l", str(disk))


def _renamed(design, name):
    return dataclasses.replace(design, name=name)


def test_a_read_only_folder_keeps_the_edit_in_memory_and_says_why(tmp_path, read_only) -> None:
    folder = tmp_path / "work"
    session = DesignSession(load_preset(), working_file=folder / "design.yaml")
    saved = session.working_file.read_bytes()
    read_only.on(folder)
    edited = session.edit(lambda d: _renamed(d, "kept-in-memory"), label="rename")
    assert session.design == edited and session.design.name == "kept-in-memory"
    assert session.save_error is not None and "Read-only file system" in session.save_error
    assert session.working_file.read_bytes() == saved  # the file as it was, not half a file
    assert session.undo() and session.redo()  # the history works on in memory
    read_only.off()
    session.edit(lambda d: _renamed(d, "saved-again"), label="rename")
    assert session.save_error is None
    assert load_design(session.working_file) == session.design
    session.close()


def test_a_full_disk_leaves_no_half_backup_and_keeps_the_edit(small_disk: Path) -> None:
    designer = small_disk / "mine.yaml"
    designer.write_bytes(preset_path("paper-oval-hover").read_bytes())
    original = designer.read_bytes()
    session = DesignSession(load_design(designer), working_file=designer, designer_file=True)
    filler = small_disk / "filler"
    with filler.open("wb", buffering=0) as out:  # fill the disk to the last byte
        try:
            while True:
                out.write(b"\0" * 512)
        except OSError:
            pass
    edited = session.edit(lambda d: _renamed(d, "full-disk"), label="rename")
    assert session.design == edited
    assert session.save_error is not None and "No space left" in session.save_error
    backup = small_disk / "mine.backup.yaml"
    assert not backup.exists() or backup.read_bytes() == original  # never a truncated backup
    assert designer.read_bytes() == original
    assert sorted(p.name for p in small_disk.iterdir()) == ["filler", "mine.yaml", "mine.yaml.lock"]
    filler.unlink()
    session.edit(lambda d: _renamed(d, "room-again"), label="rename")
    assert session.save_error is None
    assert backup.read_bytes() == original
    assert load_design(designer) == session.design
    session.close()


def test_the_page_says_a_save_failed_and_when_it_works_again(studio, tab, read_only) -> None:
    folder = studio.session.working_file.parent
    read_only.on(folder)
    ok, _, _ = studio.edit(lambda d: _renamed(d, "unsaved"), "rename")
    assert ok and studio.session.design.name == "unsaved"
    assert wait_for(lambda: "Not saved" in tab.verdict.status.content)
    assert "kept in memory" in tab.verdict.status.content
    read_only.off()
    studio.edit(lambda d: _renamed(d, "saved"), "rename")
    assert wait_for(lambda: "Not saved" not in tab.verdict.status.content)
    assert load_design(studio.session.working_file).name == "saved"
