"""The kernels the simulator and the allocators run per step or per reweighting are compiled without numba's
reference counting (``**BORROWING``: ``_nrt=False``), and none of them returns an array.

numba counts the references of every array a compiled function holds, with an atomic increment and
decrement for each array argument (a NamedTuple's every field) on entry and exit; its pruning cannot pair
them up across a call, and they took 30–45 % of the open and closed loops (``perf``; docs/development.md,
"Reference counts"). A function that allocates nothing needs no counts: its arrays are borrowed from its
caller, who keeps them alive. numba then refuses at compile time to allocate in it, or to return any array
but one passed in; returning one passed in would be unsafe (the caller would release a reference it was
never given), which is what this test rules out. The kernels' numbers are unchanged, bit for bit:
``tests/test_kernel_reference.py``, ``tests/test_least_power_reference.py``, ``tests/test_simulate_assembly.py``.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest
from numba.core.registry import CPUDispatcher
from numba.core.types import Array

from studio.physics.box_qp import BORROWING

ROOT = Path(__file__).resolve().parent.parent / "studio"

#: The kernels that carry the loops' speed; each must stay without reference counts.
PER_STEP = {
    "studio.sim.integrator": ("rk4_step",),
    "studio.sim.dynamics": ("_point_power",),
    "studio.sim.control": ("scheduled_gains", "pose_errors", "control_wrench", "update_integral"),
    "studio.sim.allocator": ("prepare_allocation", "allocate_prepared"),
    "studio.sim.closed_loop": ("_search_least_power", "_cut_traces", "_reweight_held", "_still_holds"),
    "studio.physics.box_qp": ("solve_box_qp", "solve_box_qp_scaled"),
    "studio.physics.power_allocation": (
        "_reweight",
        "_off_search",
        "_refused_before",
        "_allocate_least_power",
        "_memo_find",
    ),
}


def _borrowing(keyword: ast.keyword) -> bool:
    if keyword.arg is None:
        return isinstance(keyword.value, ast.Name) and keyword.value.id == "BORROWING"
    return keyword.arg == "_nrt" and isinstance(keyword.value, ast.Constant) and keyword.value.value is False


def _without_counts(node: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Call) and any(map(_borrowing, d.keywords)) for d in node.decorator_list)


def _kernels_without_counts() -> list[tuple[Path, ast.FunctionDef]]:
    return [
        (path, node)
        for path in sorted(ROOT.rglob("*.py"))
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.FunctionDef) and _without_counts(node)
    ]


def _returned_parameters(node: ast.FunctionDef) -> list[str]:
    """The parameters (or parts of them: a field, a slice) a function returns."""
    params = {a.arg for a in node.args.args}
    bad = []
    for ret in ast.walk(node):
        if not isinstance(ret, ast.Return) or ret.value is None:
            continue
        values = ret.value.elts if isinstance(ret.value, ast.Tuple) else [ret.value]
        for v in values:
            base = v
            while isinstance(base, (ast.Attribute, ast.Subscript)):
                base = base.value
            # An index (x[0], t[j, b, 0]) reads a number; the parameter, its field or a slice may be an array.
            # (An index with fewer entries than the array's dimensions would be a row this cannot see: the
            # kernels with explicit signatures are also checked on their compiled return types below.)
            element = False
            if isinstance(v, ast.Subscript):
                index = v.slice.elts if isinstance(v.slice, ast.Tuple) else [v.slice]
                element = not any(isinstance(i, ast.Slice) for i in index)
            if isinstance(base, ast.Name) and base.id in params and not element:
                bad.append(f"line {ret.lineno}: returns {ast.unparse(v)}")
    return bad


def test_the_kernels_without_reference_counts_return_no_parameter():
    kernels = _kernels_without_counts()
    assert len(kernels) >= 30, [n.name for _, n in kernels]
    problems = {
        f"{path.relative_to(ROOT.parent)}::{node.name}": bad
        for path, node in kernels
        if (bad := _returned_parameters(node))
    }
    assert problems == {}


def test_the_check_finds_a_returned_parameter():
    src = "@njit(cache=True, **BORROWING)\ndef f(a, out, model):\n    return a[0], out, model.b_si, a[1:]\n"
    node = ast.parse(src).body[0]
    assert isinstance(node, ast.FunctionDef) and _without_counts(node)
    assert len(_returned_parameters(node)) == 3


def test_the_compiled_kernels_without_reference_counts_return_no_array():
    seen = 0
    for path, node in _kernels_without_counts():
        module = ".".join(path.relative_to(ROOT.parent).with_suffix("").parts)
        kernel = getattr(importlib.import_module(module), node.name)
        for sig in kernel.nopython_signatures:
            seen += 1
            returned = [sig.return_type, *getattr(sig.return_type, "types", ())]
            assert not any(isinstance(t, Array) for t in returned), (module, node.name, sig)
    assert seen >= 10


@pytest.mark.parametrize(("module", "name"), [(m, n) for m, names in PER_STEP.items() for n in names])
def test_the_per_step_kernels_take_no_reference_counts(module, name):
    kernel = getattr(importlib.import_module(module), name)
    assert isinstance(kernel, CPUDispatcher)
    assert kernel.targetoptions.get("_nrt") is False
    assert BORROWING == {"_nrt": False}
