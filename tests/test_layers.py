"""The layers keep their order: an AST walk over every module of the package against the layer map.

Each layer may import only the layers below it (and itself), and the heavy or UI libraries only where
they belong: viser in ``ui``, yaml in ``io`` (and the command line), trimesh from ``geometry`` up, dask
in ``parallel``. The same bans are in ruff's config (TID251 with per-file exceptions); this test also
tests itself on a module that breaks a rule.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "studio"

_BASE = {"studio.errors", "studio.findings"}
#: What each layer may import from the package, besides itself.
ALLOWED: dict[str, set[str]] = {
    "studio.errors": set(),
    "studio.findings": {"studio.errors"},
    "studio.physics": _BASE,
    "studio.geometry": _BASE | {"studio.physics"},
    "studio.vehicle": _BASE | {"studio.physics", "studio.geometry"},
    "studio.io": _BASE | {"studio.physics", "studio.geometry", "studio.vehicle"},
    "studio.sim": _BASE | {"studio.physics", "studio.geometry", "studio.vehicle"},
    "studio.parallel": _BASE,
    "studio.optimize": _BASE
    | {"studio.physics", "studio.geometry", "studio.vehicle", "studio.io", "studio.sim", "studio.parallel"},
    "studio.sweep": _BASE
    | {
        "studio.physics",
        "studio.geometry",
        "studio.vehicle",
        "studio.io",
        "studio.sim",
        "studio.parallel",
        "studio.optimize",
    },
    "studio.ui": _BASE
    | {
        "studio.physics",
        "studio.geometry",
        "studio.vehicle",
        "studio.io",
        "studio.sim",
        "studio.parallel",
        "studio.optimize",
        "studio.sweep",
        "studio._numba_cache",  # the warm-up reads and writes the compiled-cache stamp (a leaf module)
    },
    "studio.cli": {"*"},
    "studio.__main__": {"studio.cli"},
    "studio": {"studio._numba_cache"},
    "studio._numba_cache": set(),
}
#: Where each guarded library may be imported.
LIBRARIES: dict[str, set[str]] = {
    "viser": {"studio.ui"},
    "websockets": {"studio.ui"},
    "yaml": {"studio.io", "studio.cli"},
    "trimesh": {
        "studio.geometry",
        "studio.vehicle",
        "studio.io",
        "studio.ui",
        "studio.optimize",
        "studio.sweep",
    },
    "shapely": {"studio.geometry"},
    "dask": {"studio.parallel"},
    "distributed": {"studio.parallel"},
    # studio._numba_cache keeps numba's on-disk cache honest and asks numba which machine it compiles for.
    "numba": {"studio.physics", "studio.geometry", "studio.vehicle", "studio.sim", "studio._numba_cache"},
    "capytaine": {"studio.geometry", "studio.physics"},
}
#: Files written out for other programs (an export's companion module), not part of the import graph.
TEMPLATES = {PACKAGE / "io" / "exports" / "auv_studio_hydro.py"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _layer(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def layer_violations(path: Path, source: str | None = None) -> list[str]:
    """Return every import in ``path`` (or ``source`` given as that file) that breaks the layer map."""
    module = _module_name(path)
    layer = _layer(module)
    tree = ast.parse(source if source is not None else path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        for name in names:
            if name == "studio" or name.startswith("studio."):
                target = _layer(name)
                allowed = ALLOWED.get(layer)
                if allowed is None:
                    found.append(f"{module}: layer {layer} is not in the layer map")
                elif target != layer and "*" not in allowed and target not in allowed:
                    found.append(f"{module}:{node.lineno} imports {name} ({layer} may not use {target})")
            top = name.split(".")[0]
            if top in LIBRARIES and layer not in LIBRARIES[top]:
                found.append(
                    f"{module}:{node.lineno} imports {top} (only {', '.join(sorted(LIBRARIES[top]))})"
                )
    return found


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if p not in TEMPLATES and "__pycache__" not in p.parts)


def test_every_module_is_in_a_layer_of_the_map() -> None:
    layers = {_layer(_module_name(p)) for p in _modules()}
    assert layers <= set(ALLOWED), sorted(layers - set(ALLOWED))


def test_no_module_imports_above_its_layer_or_a_library_outside_its_place() -> None:
    problems = [v for p in _modules() for v in layer_violations(p)]
    assert problems == []


@pytest.mark.parametrize(
    ("where", "line", "words"),
    [
        ("studio/physics/x.py", "from studio.vehicle.design import Design", "may not use studio.vehicle"),
        ("studio/physics/x.py", "import trimesh", "imports trimesh"),
        ("studio/vehicle/x.py", "import yaml", "imports yaml"),
        ("studio/sim/x.py", "from studio.ui.session import DesignSession", "may not use studio.ui"),
        ("studio/io/x.py", "import viser", "imports viser"),
        ("studio/optimize/x.py", "from dask.distributed import Client", "imports dask"),
        ("studio/geometry/x.py", "from studio.sweep.run import run_sweep", "may not use studio.sweep"),
    ],
)
def test_the_test_catches_a_forbidden_import(where, line, words) -> None:
    found = layer_violations(ROOT / where, source=f"from __future__ import annotations\n{line}\n")
    assert any(words in v for v in found), found


def test_allowed_imports_pass_the_test() -> None:
    assert (
        layer_violations(ROOT / "studio/sim/x.py", source="from studio.vehicle.analysis import analyze\n")
        == []
    )
    assert layer_violations(ROOT / "studio/ui/x.py", source="import viser\nimport yaml as _\n") != []


def expected_ruff_bans(layer: str) -> list[str]:
    """The modules ruff must ban in a layer's folder: the package layers it may not use, and the libraries
    that do not belong there (the same map as the AST test, so the two cannot disagree)."""
    banned = {other for other in ALLOWED if other not in ALLOWED[layer] and other != layer and "." in other}
    banned |= {lib for lib, places in LIBRARIES.items() if layer not in places}
    return sorted(banned - {"studio.__main__", "studio._numba_cache"})


def ruff_config(layer: str) -> str:
    """The text of ``studio/<layer>/ruff.toml`` (written by ``python tests/test_layers.py``)."""
    lines = [
        "# Generated from tests/test_layers.py (python tests/test_layers.py): the imports this layer may not use.",
        'extend = "../../pyproject.toml"',
        "",
        "[lint.flake8-tidy-imports.banned-api]",
    ]
    lines.extend(
        f'"{name}".msg = "{layer} may not import {name} (see tests/test_layers.py)"'
        for name in expected_ruff_bans(layer)
    )
    return "\n".join(lines) + "\n"


FOLDER_LAYERS = [
    f"studio.{p.name}" for p in sorted(PACKAGE.iterdir()) if p.is_dir() and (p / "__init__.py").exists()
]


@pytest.mark.parametrize("layer", FOLDER_LAYERS)
def test_ruff_bans_the_same_imports_in_each_layer_folder(layer) -> None:
    path = PACKAGE / layer.split(".")[1] / "ruff.toml"
    assert path.is_file() and path.read_text() == ruff_config(layer), f"regenerate with: python {__file__}"


if __name__ == "__main__":
    for layer in FOLDER_LAYERS:
        (PACKAGE / layer.split(".")[1] / "ruff.toml").write_text(ruff_config(layer))
