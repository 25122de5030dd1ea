"""Print the type variants of every kernel of the package after running what the studio runs (issue 23).

Usage: python -m tests.kernel_variants   (from the repository root; prints one line of JSON, name → signatures)

Runs the warm-up's ``exercise`` on the default preset (the closed loop through every drive, its
allocators) and ``analyze`` with the power report of every preset, then lists the signatures of every
kernel the ``_COMPILED`` modules define (``compiled_dispatchers``).

On a warm numba cache a kernel is loaded, not compiled, and loading it does not show the variants of the
kernels it calls (they are linked into its machine code): ``run_closed_loop`` loaded from the cache leaves
``branch_power`` with no signature at all. So every signature found is typed again with numba's own
front end and type inference (the untyped passes and ``NopythonTypeInference``, no code generation), which
resolves each call inside it as the real compile did: each kernel it calls is asked for that call's
argument types, and loads (or compiles) that variant, which then shows. Repeated until no new signature
appears, this finds what a compile from an empty cache finds, for the price of typing each variant once.
"""

from __future__ import annotations

import json
from typing import Any

from numba.core import compiler
from numba.core.compiler_machinery import FunctionPass, register_pass
from numba.core.typed_passes import NopythonTypeInference

from studio._numba_cache import _COMPILED


@register_pass(mutates_CFG=False, analysis_only=True)
class _StopAfterTyping(FunctionPass):
    """End the pipeline once the function is typed (nothing is lowered or compiled)."""

    _name = "stop_after_typing"

    def __init__(self) -> None:
        FunctionPass.__init__(self)

    def run_pass(self, state: Any) -> bool:
        raise compiler._EarlyPipelineCompletion(True)  # pyright: ignore[reportPrivateUsage]


class _TypeOnly(compiler.Compiler):
    """numba's nopython pipeline up to and including type inference."""

    def define_pipelines(self) -> list[Any]:
        pm = compiler.DefaultPassBuilder.define_untyped_pipeline(self.state)
        pm.add_pass(NopythonTypeInference, "nopython frontend")
        pm.add_pass(_StopAfterTyping, "stop after typing")
        pm.finalize()
        return [pm]


def _type_again(dispatcher: Any, args: tuple[Any, ...]) -> None:
    """Type ``dispatcher``'s function for ``args`` as its compiler would, without generating code."""
    own = dispatcher._compiler
    flags = compiler.Flags()
    own.targetdescr.options.parse_as_flags(flags, own.targetoptions)
    flags = own._customize_flags(flags)
    compiler.compile_extra(
        own.targetdescr.typing_context,
        own.targetdescr.target_context,
        dispatcher.py_func,
        args=args,
        return_type=None,
        flags=flags,
        locals=own.locals,
        pipeline_class=_TypeOnly,
    )


def compiled_dispatchers() -> dict[str, Any]:
    """Return every numba kernel the package defines, qualified name → its dispatcher.

    The kernels are the module attributes of ``studio._numba_cache._COMPILED``'s modules that are numba dispatchers defined in
    that module (one re-exported by another module is counted once, where it is defined). Imports those
    modules, and numba; not called at package import."""
    import importlib

    from numba.core.dispatcher import Dispatcher

    found: dict[str, Any] = {}
    for pattern in _COMPILED:  # the package's own list of its kernel modules
        name = "studio." + pattern.removesuffix(".py").replace("/", ".")
        module = importlib.import_module(name)
        for attribute, value in vars(module).items():
            if isinstance(value, Dispatcher) and value.py_func.__module__ == name:
                found[f"{name}.{attribute}"] = value
    return found


def signatures_reached() -> dict[str, list[str]]:
    """Every kernel's signatures, closed under the calls each signature makes (module doc)."""
    kernels = compiled_dispatchers()
    typed: set[tuple[str, tuple[Any, ...]]] = set()
    while True:
        todo = [(n, d, s) for n, d in kernels.items() for s in d.signatures if (n, tuple(s)) not in typed]
        if not todo:
            break
        for name, dispatcher, args in todo:
            typed.add((name, tuple(args)))
            _type_again(dispatcher, tuple(args))
    return {name: [str(s) for s in d.signatures] for name, d in kernels.items()}


def main() -> None:
    """Run what the studio runs and print every kernel's signatures as one line of JSON."""
    from studio.io.presets import load_preset, preset_names
    from studio.ui.warmup import exercise
    from studio.vehicle.analysis import analyze

    exercise(analyze(load_preset()))
    for name in preset_names():
        _ = analyze(load_preset(name)).performance
    print(json.dumps(signatures_reached()))


if __name__ == "__main__":
    main()
