"""The preset library: design files shipped in the repository's ``presets/`` folder."""

from __future__ import annotations

from pathlib import Path

from studio.design import Design
from studio.errors import DesignError

__all__ = ["DEFAULT_PRESET", "PRESETS_DIR", "load_preset", "preset_names", "preset_path"]

PRESETS_DIR = Path(__file__).resolve().parent.parent / "presets"
DEFAULT_PRESET = "paper-oval-hover"


def preset_names() -> list[str]:
    """Return the names of the shipped presets (file stems), sorted."""
    return sorted(p.stem for p in PRESETS_DIR.glob("*.yaml"))


def preset_path(name: str) -> Path:
    """Return the file of preset ``name``; DesignError lists the known ones."""
    path = PRESETS_DIR / f"{name}.yaml"
    if not path.is_file():
        raise DesignError("preset", f"unknown preset {name!r}; known presets: {', '.join(preset_names())}")
    return path


def load_preset(name: str = DEFAULT_PRESET) -> Design:
    """Load and check the preset ``name``."""
    from studio.io.design_yaml import load_design

    return load_design(preset_path(name))
