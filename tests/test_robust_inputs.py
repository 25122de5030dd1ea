"""Issue 23's inputs end in one clear line where they came from: a huge integer uploaded into the studio
reaches the uploading tab (and only it); the CLI's output paths are checked before the work starts; every
count is bounded; a bad scheduler address is one line; Ctrl-C during a sweep keeps the rows done."""

from __future__ import annotations

import yaml

from studio.io.presets import preset_path

from .viser_client import ViserClient, wait_for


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
        tab.upload_design("huge.yaml", text.encode())
        assert tab.design == before and studio.session.design == before
        status = tab.files.status.content
        assert "Not opened" in status and "5000 characters" in status and "'mass_kg'" in status
        assert "unchanged" in status
        assert other.files.status.content == other_status  # the other tab is not told of it
    finally:
        other_ws.close()


def test_the_uploaded_preset_unchanged_still_opens(tab) -> None:
    # The control: the same path with the plain preset text opens it (the refusal above is the number's).
    text = preset_path("vectored-6-rov").read_text(encoding="utf-8")
    tab.upload_design("rov.yaml", text.encode())
    assert tab.design.name == yaml.safe_load(text)["name"]
