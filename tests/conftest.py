"""Shared fixtures: the default preset's text and a helper that edits it as YAML data."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from studio.presets import preset_path

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def paper_data() -> dict[str, Any]:
    """The paper-oval-hover preset as parsed YAML data (copy before editing)."""
    return yaml.safe_load(preset_path("paper-oval-hover").read_text())


@pytest.fixture
def edited(paper_data: dict[str, Any]) -> Callable[..., dict[str, Any]]:
    """Return a function that applies ``fn`` to a deep copy of the paper preset's data."""

    def make(fn: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
        data = copy.deepcopy(paper_data)
        fn(data)
        return data

    return make
