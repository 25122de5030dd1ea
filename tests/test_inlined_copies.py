"""The equations of motion are inlined into two kernels only, once each (the cold compile, CI's time).

numba compiles a function marked ``inline="always"`` into every caller anew, at its own IR level: each
copy is inlined, typed and lowered again, and that, not LLVM, was most of a cold compile. Stop 30 inlined
the RK4 step, with four copies of ``dynamics.derivative_of``, into the open loop and into both batch
kernels as well as ``rk4_step``: 16 copies, and the cold compile of the batch took 212 s of CPU and the
open loop 83 s (``benchmarks/compile.py --groups``; 8.5 s for ``rk4_step`` with one copy). Now every loop
calls ``rk4_step``, which evaluates its four stages through one copy, and ``state_derivative`` has the
other. This test counts the copies from the source (through every ``inline="always"`` function between a
kernel and ``derivative_of``), so a new inlined copy is a decision someone takes with the compile's cost
in view, not an accident.
"""

from __future__ import annotations

import ast
from pathlib import Path

from studio._numba_cache import _COMPILED

ROOT = Path(__file__).resolve().parent.parent / "studio"
#: The kernels allowed a copy of the equations of motion, and how many each may hold.
ALLOWED = {"rk4_step": 1, "state_derivative": 1}


def _kernels() -> tuple[dict[str, ast.FunctionDef], set[str]]:
    """Every function compiled by numba in the package (name → definition), and those inlined always."""
    found: dict[str, ast.FunctionDef] = {}
    inlined: set[str] = set()
    for pattern in _COMPILED:
        for path in sorted(ROOT.glob(pattern)):
            for node in ast.walk(ast.parse(path.read_text())):
                if not isinstance(node, ast.FunctionDef):
                    continue
                for decorator in node.decorator_list:
                    call = decorator if isinstance(decorator, ast.Call) else None
                    target = call.func if call is not None else decorator
                    if not (isinstance(target, ast.Name) and target.id == "njit"):
                        continue
                    assert node.name not in found, f"two kernels named {node.name}: the count needs names"
                    found[node.name] = node
                    for keyword in call.keywords if call is not None else ():
                        if keyword.arg == "inline" and ast.literal_eval(keyword.value) == "always":
                            inlined.add(node.name)
    return found, inlined


def _copies(name: str, kernels: dict[str, ast.FunctionDef], inlined: set[str]) -> int:
    """How many copies of ``derivative_of`` the compiled ``name`` holds, through inlined callees."""
    count = 0
    for node in ast.walk(kernels[name]):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            callee = node.func.id
            if callee == "derivative_of":
                count += 1
            elif callee in inlined and callee != name:
                count += _copies(callee, kernels, inlined)
    return count


def test_the_package_has_the_kernels_the_count_reads() -> None:
    kernels, inlined = _kernels()
    assert {"derivative_of", "rk4_step", "run_open_loop", "_run_batch", "run_closed_loop"} <= set(kernels)
    assert "derivative_of" in inlined


def test_the_equations_of_motion_are_inlined_once_into_rk4_step_and_state_derivative_only() -> None:
    kernels, inlined = _kernels()
    held = {
        name: count
        for name in kernels
        if name not in inlined and (count := _copies(name, kernels, inlined)) > 0
    }
    assert held == ALLOWED, f"compiled kernels holding copies of derivative_of: {held}"
