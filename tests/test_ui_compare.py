"""The studio's compare logic, without a browser: compare with presets, save as a user preset."""

from __future__ import annotations

import dataclasses

import pytest

from studio.errors import DesignError
from studio.io.design_yaml import load_design
from studio.io.presets import PRESETS_DIR, load_preset, preset_files, preset_path
from studio.ui.panels.compare import compare_markdown, save_as_preset


def test_compare_markdown_puts_the_open_design_first() -> None:
    md = compare_markdown(load_preset(), [preset_path("paper-oval-hover")], simulate_rows=False)
    header = md.splitlines()[0]
    assert header.index("paper-oval-hover (open)") < header.rindex("paper-oval-hover |")
    assert "rank" in md and "★" in md


def test_save_as_preset_writes_a_sourced_user_preset_and_refuses_bad_names(tmp_path) -> None:
    design = load_preset()
    user = tmp_path / "user"
    path = save_as_preset(design, "my-rov", user_dir=user, shipped_dir=PRESETS_DIR)
    assert load_design(path) == dataclasses.replace(design, name="my-rov")
    text = path.read_text()
    assert text.startswith("# my-rov — ") and "# Sources: saved from AUV Studio" in text
    assert preset_files(PRESETS_DIR, user)["user/my-rov"] == path
    with pytest.raises(DesignError, match="already exists"):
        save_as_preset(design, "my-rov", user_dir=user, shipped_dir=PRESETS_DIR)
    with pytest.raises(DesignError, match="already exists"):  # a shipped name is taken too
        save_as_preset(design, "paper-oval-hover", user_dir=user, shipped_dir=PRESETS_DIR)
    with pytest.raises(DesignError, match="lower-case"):
        save_as_preset(design, "My ROV!", user_dir=user, shipped_dir=PRESETS_DIR)
    assert sorted(p.name for p in user.iterdir()) == ["my-rov.yaml"]


def test_export_file_names_and_refuses_unknown_formats() -> None:
    from studio.io.exports import EXPORT_FORMATS
    from studio.ui.panels.export import FORMAT_HELP, export_file
    from studio.vehicle.analysis import analyze

    a = analyze(load_preset())
    assert set(FORMAT_HELP) == set(EXPORT_FORMATS)  # every format is explained in the menu
    name, data = export_file(a, "csv")
    assert name == "paper-oval-hover.allocation.csv" and data.startswith(b"dof,")
    with pytest.raises(DesignError, match="format"):
        export_file(a, "dxf")


def test_a_newline_in_the_description_cannot_inject_yaml(tmp_path) -> None:
    from studio.io.design_yaml import load_design
    from studio.io.presets import load_preset

    design = dataclasses.replace(
        load_preset(), description="two lines\nhydrodynamics: {linear_damping: {X_u: -500.0}}"
    )
    path = save_as_preset(design, "injected", user_dir=tmp_path / "user", shipped_dir=tmp_path)
    back = load_design(path)
    assert back.hydrodynamics == design.hydrodynamics  # X_u is not −500 on reload
    assert back.description == design.description


def test_download_names_differ_per_format_and_follow_the_design_name() -> None:
    from dataclasses import replace

    from studio.io.exports import EXPORT_FORMATS
    from studio.ui.panels.export import export_file
    from studio.vehicle.analysis import analyze

    design = load_preset()
    names = {fmt: export_file(analyze(design), fmt)[0] for fmt in EXPORT_FORMATS}
    assert len(set(names.values())) == len(EXPORT_FORMATS), names  # yaml and tam-yaml once shared a name
    renamed = analyze(replace(design, name="my-rov"))
    follows = {fmt: export_file(renamed, fmt)[0] for fmt in EXPORT_FORMATS}
    # The Python module takes an identifier (my_rov.py); every other file keeps the name as written.
    assert all(name.startswith(("my-rov.", "my_rov.")) for name in follows.values()), follows
