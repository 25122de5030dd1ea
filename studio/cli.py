"""The ``auv-studio`` command: serve (the default), analyze, simulate, compare, export, optimize, sweep."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import signal
import sys
import tempfile
import threading
from pathlib import Path

from studio.errors import DesignError, shown

__all__ = ["main"]

#: studio.sim.compare.FORMATS and studio.io.exports.EXPORT_FORMATS, spelled out so that building the
#: parser imports neither the simulator nor trimesh (a test keeps them equal).
COMPARE_FORMATS = ("table", "markdown", "csv", "json", "html")
EXPORT_FORMATS = (
    "yaml",
    "csv",
    "tam-yaml",
    "thruster-manager",
    "ardusub",
    "ardusub-json",
    "glb",
    "stl",
    "sdf",
    "urdf",
    "mjcf",
    "ros2",
    "px4",
    "fossen",
)
#: studio.optimize.problem.OBJECTIVE_KINDS and DIRECTION_KINDS, likewise.
OBJECTIVE_KINDS = ("capacity", "sigma-min", "mix", "manoeuvre", "power")
DIRECTION_KINDS = ("free", "tangent", "normal", "axes", "cone")


def _design_from_args(args: argparse.Namespace):
    from studio.io.design_yaml import load_design, loads
    from studio.io.presets import DEFAULT_PRESET, load_preset

    if getattr(args, "design", None) == "-":
        # A design piped in: mesh paths in it resolve against the current folder.
        return loads(sys.stdin.read(), base_dir=Path.cwd())
    if getattr(args, "design", None):
        design = load_design(Path(args.design))
    else:
        design = load_preset(getattr(args, "preset", None) or DEFAULT_PRESET)
    _mesh_added_mass(design, quiet=bool(getattr(args, "quiet", False)))
    return design


def _mesh_added_mass(design, *, quiet: bool) -> None:
    """Solve a mesh hull's boundary-element added mass before the command uses the design.

    With the ``bem`` extra installed and no cached result, this is the one slow step of the first load
    (seconds; a progress bar on standard error); the result is cached on disk, so later loads and the
    analysis itself find it at once. Without the extra the analysis keeps the estimate and says so.
    """
    if design.hull.shape not in ("mesh", "myring"):
        return
    from studio.physics.bem import bem_available
    from studio.vehicle.mesh_added_mass import cached_added_mass, compute_added_mass

    rho = design.water.density_kg_m3
    if not bem_available() or cached_added_mass(design.hull, rho) is not None:
        return
    from tqdm import tqdm

    name = Path(design.hull.file).name if design.hull.file is not None else "the Myring hull"
    with tqdm(
        total=100,
        desc=f"added mass of {name} (BEM)",
        unit="%",
        file=sys.stderr,
        disable=quiet,
        dynamic_ncols=True,
    ) as bar:

        def progress(fraction: float, stage: str) -> None:
            bar.update(round(100 * fraction) - bar.n)
            bar.set_postfix_str(stage, refresh=True)

        result = compute_added_mass(design.hull, rho, progress=progress)
    if not quiet:
        print(f"added mass of {name}: {result.describe()}, cached", file=sys.stderr)


def _input_paths(args: argparse.Namespace) -> list[Path]:
    """The files a command reads, so that no output overwrites one of them."""
    paths = [
        getattr(args, "design", None),
        getattr(args, "spec", None),
        *(getattr(args, "designs", None) or []),
    ]
    return [Path(p) for p in paths if p and p != "-"]


def _output_path(text: str, args: argparse.Namespace, flag: str) -> Path:
    """Return the output file ``text`` once it is safe to write: never an input, never an existing file
    unless ``--force`` was given."""
    out = Path(text)
    for source in _input_paths(args):
        try:
            same = out.exists() and source.exists() and out.samefile(source)
        except OSError:
            same = False
        if same or out.resolve() == source.resolve():
            raise DesignError(flag, f"{text} is also the input {source}; write the result to another file")
    if out.exists() and not getattr(args, "force", False):
        raise DesignError(flag, f"{text} already exists; pass --force to overwrite it")
    if out.is_dir():
        raise DesignError(flag, f"{text} is a folder; give a file name")
    return out


def _checked_outputs(args: argparse.Namespace, outputs: list[tuple[str, str | Path]]) -> list[Path]:
    """Return the output files ``outputs`` ((flag, path) pairs) once all of them are safe to write, before
    any work starts: each passes :func:`_output_path`, its folder exists and takes a new file, and no two
    are the same file (``-o X --report X`` would keep only the last written)."""
    checked: list[Path] = []
    seen: dict[Path, str] = {}
    for flag, text in outputs:
        out = _output_path(str(text), args, flag)
        folder = out.parent
        if not folder.is_dir():
            what = "is not a folder" if folder.exists() else "does not exist"
            raise DesignError(flag, f"the folder {shown(str(folder))} of {text} {what}; create it first")
        try:
            with tempfile.TemporaryFile(dir=folder):
                pass
        except OSError as err:
            raise DesignError(
                flag, f"cannot write into the folder {shown(str(folder))}: {err.strerror or err}"
            ) from None
        key = out.resolve()
        if key in seen:
            raise DesignError(flag, f"{text} is also the {seen[key]} file; give each output its own file")
        seen[key] = flag
        checked.append(out)
    return checked


#: Bounds of the optimiser's and the cluster's counts: far above any useful run, low enough that a typo
#: (--population 100000: 10⁵ members per parameter) is refused instead of running for days.
MAX_GENERATIONS = 100_000
MAX_POPULATION = 1_000
MAX_LOCAL_EVALUATIONS = 10_000_000
MAX_WORKERS = 1_024
MAX_SEED = 2**63 - 1
#: studio.vehicle.design.MAX_THRUSTERS, spelled out for the same reason as the formats (a test keeps them equal).
MAX_THRUSTERS = 64
#: (flag, argument, largest value) of every count a command takes; the smallest is the core's to check.
_COUNT_BOUNDS = (
    ("--thrusters", "thrusters", MAX_THRUSTERS),
    ("--generations", "generations", MAX_GENERATIONS),
    ("--population", "population", MAX_POPULATION),
    ("--local-evaluations", "local_evaluations", MAX_LOCAL_EVALUATIONS),
    ("--seed", "seed", MAX_SEED),
    ("--workers", "workers", MAX_WORKERS),
)


def _check_counts(args: argparse.Namespace) -> None:
    """Refuse a count above its bound, saying the bound, before anything is loaded or started."""
    for flag, name, high in _COUNT_BOUNDS:
        value = getattr(args, name, None)
        if value is not None and value > high:
            raise DesignError(flag, f"must be at most {high}, got {value}")


def _analyze(args: argparse.Namespace) -> int:
    from studio.vehicle.analysis import analyze
    from studio.vehicle.report import text_report

    analysis = analyze(_design_from_args(args))
    if args.json:
        json.dump(_json_safe(analysis.to_dict()), sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text_report(analysis))
    return 0


def _floats(text: str, n: int, name: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise DesignError(name, f"must be {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n:
        raise DesignError(name, f"must be {n} comma-separated numbers, got {len(values)}: {text!r}")
    return values


def _triple(values: tuple[float, ...], start: int = 0) -> tuple[float, float, float]:
    """Return the three values from ``start`` of an already counted ``_floats`` tuple (x, y, z)."""
    return (values[start], values[start + 1], values[start + 2])


def _simulate(args: argparse.Namespace) -> int:
    import math

    from studio.sim.simulate import simulate

    if args.hold_attitude and args.wrench is None:
        raise DesignError(
            "--hold-attitude", "needs --wrench (the forces to apply while the attitude is held)"
        )
    target = None
    if args.target is not None:
        x, y, z, roll, pitch, yaw = _floats(args.target, 6, "--target")
        target = (x, y, z, math.radians(roll), math.radians(pitch), math.radians(yaw))
    result = simulate(
        _design_from_args(args),
        duration_s=args.duration,
        dt=args.dt,
        wrench=None if args.wrench is None else _floats(args.wrench, 6, "--wrench"),
        hold_attitude=args.hold_attitude,
        target=target,
        current_ned_m_s=None if args.current is None else _triple(_floats(args.current, 3, "--current")),
        ideal_thrust=args.ideal_thrust,
    )
    if args.json:
        json.dump(_json_safe(result.to_dict()), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
        return 0
    s = result.summary
    deg = [math.degrees(a) for a in s["final_attitude_rpy_rad"]]
    print(
        f"{result.mode}, {s['duration_s']:.2f} s at dt {s['dt_s']} s"
        + (", ideal thrust" if s["ideal_thrust"] else "")
        + (" — DIVERGED" if s["diverged"] else "")
    )
    print("  final position (NED, m): " + ", ".join(f"{v:+.4f}" for v in s["final_position_m"]))
    print("  final attitude (roll, pitch, yaw, deg): " + ", ".join(f"{v:+.2f}" for v in deg))
    print(
        f"  attitude error from the commanded one (geodesic): final {math.degrees(s['final_attitude_error_rad']):.2f}°, "
        f"max {math.degrees(s['max_attitude_error_rad']):.2f}°"
    )
    print(
        "  mean velocity over the last 1 s (u v w m/s, p q r rad/s): "
        + ", ".join(f"{v:+.4f}" for v in s["mean_velocity_last_1s"])
    )
    print(f"  peak thrust: {s['max_thrust_fraction'] * 100:.0f} % of the limit")
    if s["energy_wh"] is None:
        print("  energy: no figure (a thruster has no power curve)")
    else:
        endurance = (
            f"; endurance at that load {s['endurance_h']:.2f} h (hotel load {s['hotel_load_w']:g} W)"
            if s["endurance_h"] is not None
            else ""
        )
        print(
            f"  energy: {s['energy_wh']:.4g} Wh over the run, mean power {s['mean_power_w']:.3g} W (thrusters)"
            + endurance
        )
    for name, m in s.get("manoeuvre", {}).items():
        if m["rise_time_s"] is not None or m["settling_time_s"] is not None:
            print(
                f"  {name}: rise {m['rise_time_s']} s, overshoot {m['overshoot_percent']:.1f} %, settling "
                f"{m['settling_time_s']} s, steady-state error {m['steady_state_error']:+.4f}"
            )
    for line in s["stability"]["described"]:
        print(f"  stability: {line}")
    for w in result.warnings:
        print(f"  warning: {w}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from studio.io.design_yaml import load_design
    from studio.io.presets import load_preset
    from studio.sim.compare import compare, render

    outputs = _checked_outputs(args, [("--output", args.output)]) if args.output else []
    designs = [load_design(Path(p)) for p in args.designs] + [load_preset(n) for n in args.preset or []]
    if len(designs) < 2:
        raise DesignError("designs", f"compare needs at least two designs, got {len(designs)}")
    text = render(compare(designs, simulate_rows=not args.no_simulation), args.format)
    if outputs:
        outputs[0].write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


def _export(args: argparse.Namespace) -> int:
    from studio.io.exports import export_design, export_file_name, export_files
    from studio.vehicle.analysis import analyze

    design = _design_from_args(args)
    analysis = analyze(design)
    if args.output == "-":
        sys.stdout.buffer.write(export_design(analysis, args.to, bollard_limits=args.bollard_limits))
        return 0
    # The default name is the download name: the design's name made a plain file name in this folder,
    # so a name such as "../x" or "/etc/y" cannot decide where the file goes.
    out = Path(args.output) if args.output else Path(export_file_name(design.name, args.to))
    if out.is_dir() or (args.output or "").endswith(("/", "\\")):
        # A folder: write the format's files into it, unpacked, with their relative paths.
        files = export_files(analysis, args.to, base_dir=out, bollard_limits=args.bollard_limits)
        targets = [_output_path(str(out / name), args, "--output") for name, _ in files.files]
        for target, (_, data) in zip(targets, files.files):
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        print(
            f"wrote {len(files.files)} file(s) under {out} ({args.to}): "
            + ", ".join(n for n, _ in files.files)
        )
        return 0
    out = _output_path(str(out), args, "--output")
    data = export_design(analysis, args.to, base_dir=out.parent, bollard_limits=args.bollard_limits)
    out.write_bytes(data)
    print(f"wrote {out} ({args.to}, {len(data)} bytes)")
    return 0


@contextlib.contextmanager
def _stop_on_interrupt():
    """Turn the first Ctrl-C into a request to stop early (the search then reports its best so far); a
    second Ctrl-C interrupts at once."""
    interrupted = threading.Event()
    previous = signal.getsignal(signal.SIGINT)

    def handler(_signum, _frame) -> None:
        if interrupted.is_set():
            signal.signal(signal.SIGINT, previous)
            raise KeyboardInterrupt
        interrupted.set()
        print("\nstopping after this generation (Ctrl-C again to abort)", file=sys.stderr)

    try:
        signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread (tests call main() from one): no handler, no early stop
        yield interrupted
        return
    try:
        yield interrupted
    finally:
        signal.signal(signal.SIGINT, previous)


def _json_safe(value):
    """Return ``value`` with every non-finite float as None, so the JSON written is valid JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _evaluator(args: argparse.Namespace):
    from studio.parallel import LOCAL, SERIAL, Evaluator

    if args.serial and args.scheduler:
        raise DesignError("--serial", "and --scheduler exclude each other")
    if args.workers is not None and args.workers < 1:
        raise DesignError("--workers", f"must be at least 1, got {args.workers}")
    try:
        return Evaluator(SERIAL if args.serial else (args.scheduler or LOCAL), n_workers=args.workers)
    except ValueError as err:
        raise DesignError("--scheduler", str(err)) from None


#: The flag each core field of an optimisation comes from, so a bad value names what the user typed.
_OPTIMIZE_FLAGS = {
    "count": "--thrusters",
    "dofs": "--dofs",
    "kind": "--objective",
    "offset_m": "--offset-m",
    "min_spacing_m": "--min-spacing-m",
    "model": "--model",
    "frame_m": "--frame",
    "axis": "--cone-axis",
    "angle_deg": "--cone-angle-deg",
    "centre_m": "--keep-out",
    "radius_m": "--keep-out",
    "fixed": "--fixed",
    "name": "--name",
    "seed": "--seed",
    "max_generations": "--generations",
    "population": "--population",
    "local_max_evaluations": "--local-evaluations",
    "symmetric": "--symmetric",
}
#: Flags that describe the problem, which a --spec file describes instead.
_PROBLEM_FLAGS = (
    "thrusters",
    "objective",
    "dofs",
    "directions",
    "cone_axis",
    "cone_angle_deg",
    "symmetric",
    "fixed",
    "model",
    "offset_m",
    "min_spacing_m",
    "keep_out",
    "frame",
    "name",
)


def _as_flag(err: DesignError) -> DesignError:
    """Return ``err`` with the core field replaced by the command-line flag it came from."""
    last = err.field.split(".")[-1].split("[")[0]
    flag = _OPTIMIZE_FLAGS.get(last)
    if flag is None:
        return err
    # A flag that carries several values says which of them is wrong.
    return DesignError(flag, f"{last} {err.problem}" if last in ("centre_m", "radius_m") else err.problem)


def _free_prefix(fixed: tuple[str, ...], count: int) -> str:
    """Return a name prefix whose thruster names do not clash with the thrusters kept fixed."""
    for prefix in ("T", "N", "P", "X"):
        if not any(
            f"{prefix}{k}" in fixed or f"{prefix}{k}s" in fixed or f"{prefix}{k}p" in fixed
            for k in range(1, count + 1)
        ):
            return prefix
    return "new"


def _problem_from_args(args: argparse.Namespace):
    from studio.io.yaml_text import read_yaml_file
    from studio.optimize.problem import (
        DirectionSet,
        KeepOut,
        LayoutProblem,
        Objective,
        ThrusterGroup,
        problem_from_dict,
    )

    if args.spec:
        given = [name for name in _PROBLEM_FLAGS if getattr(args, name) != args.parser_defaults.get(name)]
        if given:
            flag = "--" + given[0].replace("_", "-")
            raise DesignError(
                flag, "describes the problem, which the --spec file describes; give one or the other"
            )
        try:
            data = read_yaml_file(args.spec, what="optimisation spec")
        except DesignError as exc:
            raise DesignError("--spec", exc.problem) from None
        return problem_from_dict(data)
    if args.thrusters is None:
        raise DesignError("--thrusters", "is required (how many thrusters to place), or give a --spec file")
    try:
        directions = {"kind": args.directions}
        if args.directions == "cone":
            directions.update(axis=_floats(args.cone_axis, 3, "--cone-axis"), angle_deg=args.cone_angle_deg)
        keep_out = tuple(
            KeepOut(f"keep-out {i + 1}", "sphere", centre_m=_triple(v), radius_m=v[3])
            for i, v in enumerate(_floats(text, 4, "--keep-out") for text in args.keep_out or [])
        )
        dofs = tuple(d.strip() for d in args.dofs.split(",") if d.strip())
        fixed = tuple(n.strip() for n in (args.fixed or "").split(",") if n.strip())
        frame = None if args.frame is None else _floats(args.frame, 6, "--frame")
        return LayoutProblem(
            groups=(
                ThrusterGroup(
                    args.thrusters,
                    DirectionSet(**directions),
                    symmetric=args.symmetric,
                    model=args.model,
                    name=args.name or _free_prefix(fixed, args.thrusters),
                ),
            ),
            objective=Objective(args.objective, dofs=dofs),
            fixed=fixed,
            offset_m=args.offset_m,
            min_spacing_m=args.min_spacing_m,
            keep_out=keep_out,
            frame_m=None if frame is None else (_triple(frame), _triple(frame, 3)),
        )
    except DesignError as err:
        raise _as_flag(err) from None


def _optimize(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from studio.io.design_yaml import save_design
    from studio.optimize.problem import SearchSettings
    from studio.optimize.search import optimize_layout, prepare

    _check_counts(args)
    out, *reports = _checked_outputs(
        args, [("--output", args.output), *([("--report", args.report)] if args.report else [])]
    )
    report_path = reports[0] if reports else None
    evaluator = _evaluator(args)  # a bad --scheduler is refused before the design is loaded
    design = _design_from_args(args)
    problem = _problem_from_args(args)
    from_flags = not args.spec
    try:
        settings = SearchSettings(
            seed=args.seed,
            max_generations=args.generations,
            population=args.population,
            local_max_evaluations=args.local_evaluations,
        )
        prepared = prepare(
            design, problem
        )  # checks the problem against the design before a cluster is started
    except DesignError as err:
        raise (
            _as_flag(err)
            if from_flags or err.field in ("seed", "max_generations", "population", "local_max_evaluations")
            else err
        ) from None

    def progress(entry, total) -> None:
        best = "none feasible yet" if entry.best_value is None else f"{entry.best_value:.6g}"
        if entry.phase == "global":
            bar.update(1)
        elif bar.n < bar.total - 1:
            bar.update(bar.total - 1 - bar.n)
        bar.set_postfix_str(f"{entry.phase}, best {best}, {entry.evaluations} evaluated", refresh=False)

    with evaluator:
        print(
            f"optimising {problem.n_placed} thruster(s) on {design.name!r} for {problem.objective.kind} "
            f"({', '.join(problem.objective.dofs)}), seed {settings.seed}, on {evaluator.description}",
            file=sys.stderr,
        )
        bar = tqdm(
            total=settings.max_generations + 1,
            desc="optimise",
            unit="gen",
            file=sys.stderr,
            disable=args.quiet,
            dynamic_ncols=True,
        )
        with _stop_on_interrupt() as interrupted:
            result = optimize_layout(
                design,
                problem,
                settings,
                evaluator=evaluator,
                progress=progress,
                prepared=prepared,
                should_stop=interrupted.is_set,
            )
    bar.update(bar.total - bar.n)
    bar.close()
    if report_path is not None:
        report_path.write_text(
            json.dumps(_json_safe(result.to_dict()), indent=2, allow_nan=False), encoding="utf-8"
        )
    if result.best is None:
        print(
            "no layout satisfies the constraints: loosen the spacing, keep-out zones or boxes, or place fewer "
            "thrusters",
            file=sys.stderr,
        )
        return 1
    best = result.best
    s = best.score
    save_design(best.design, out)
    print(
        f"best {problem.objective.kind} = {s.value:.6g} after {result.evaluations} evaluations, "
        f"{result.generations} generations, {result.elapsed_s:.1f} s"
        + (" (stopped early)" if result.stopped else "")
    )
    capacity = (
        f"{s.capacity_n:.4g} of the targets"
        if problem.objective.targets is not None
        else f"{s.capacity_n:.4g} N"
    )
    print(
        f"  worst required capacity {capacity}, σ_min {s.sigma_min_n:.4g} N"
        + (f", offset penalty {s.offset_penalty_n:.4g} N" if problem.objective.kind == "mix" else "")
        + (f", N−1 loss {s.n_minus_one_loss_n:.4g} N" if problem.objective.kind == "mix" else "")
        + (f", manoeuvre {s.manoeuvre_m_s:.4g} m/s" if s.manoeuvre_m_s is not None else "")
    )
    c = best.constraints
    print(
        f"  constraints: violation {c.violation_m:.3g} m"
        + (
            f", closest thrusters {c.min_spacing_m:.4f} m apart (≥ {problem.min_spacing_m} m)"
            if c.min_spacing_m is not None
            else ""
        )
        + (
            f", keep-out clearance {c.keep_out_clearance_m:.4f} m"
            if c.keep_out_clearance_m is not None
            else ""
        )
    )
    for t in best.design.thrusters:
        print(
            f"  {t.name:>6}: at ({', '.join(f'{v:+.4f}' for v in t.position_m)}) m, "
            f"pushing ({', '.join(f'{v:+.4f}' for v in t.direction)})"
        )
    print("  history: " + _history_line(result.history))
    if result.others:
        print(
            "  next best layouts (see --report): " + ", ".join(f"{c.score.value:.6g}" for c in result.others)
        )
    print(f"wrote {out}")
    if interrupted.is_set():
        print("interrupted: the best layout found so far was written", file=sys.stderr)
        return 130
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from studio.sweep.report import render_html
    from studio.sweep.run import run_sweep
    from studio.sweep.spec import load_sweep_spec

    _check_counts(args)
    spec_path = Path(args.spec)
    prefix = Path(args.output) if args.output else Path(spec_path.stem)
    if prefix.is_dir() or prefix.name in ("", ".", ".."):
        prefix = prefix / spec_path.stem
    csv_path, html_path = prefix.with_name(prefix.name + ".csv"), prefix.with_name(prefix.name + ".html")
    csv_path, html_path = _checked_outputs(args, [("--output", csv_path), ("--output", html_path)])
    evaluator = _evaluator(args)
    spec = load_sweep_spec(spec_path)
    with evaluator:
        print(
            f"sweeping {spec.n_variants} variants of {spec.base_design.name!r} on {evaluator.description}",
            file=sys.stderr,
        )
        bar = tqdm(
            total=spec.n_variants,
            desc="sweep",
            unit="variant",
            file=sys.stderr,
            disable=args.quiet,
            dynamic_ncols=True,
        )

        def progress(done: int, total: int) -> None:
            bar.update(done - bar.n)

        result = run_sweep(spec, evaluator=evaluator, progress=progress)
        bar.close()
    csv_path.write_text(result.to_csv(), encoding="utf-8")
    if result.interrupted:
        # The report ranks a complete sweep; the CSV keeps what was done, its first line saying so.
        print(result.summary())
        print(
            f"interrupted: wrote the {len(result.rows)} of {spec.n_variants} variants scored to {csv_path} "
            "(its first line marks it partial); no HTML report",
            file=sys.stderr,
        )
        return 130
    html_path.write_text(render_html(result), encoding="utf-8")
    print(result.summary())
    print(f"wrote {csv_path} and {html_path}")
    return 0


def _history_line(history) -> str:
    """Return the objective history in a line: the best after a few generations and after the refinement."""
    global_steps = [h for h in history if h.phase == "global"]
    picks = global_steps[:: max(1, len(global_steps) // 5)] + global_steps[-1:]
    local = [h for h in history if h.phase == "local"][-1:]
    seen, parts = set(), []
    for h in picks + local:
        key = (h.phase, h.step)
        if key in seen:
            continue
        seen.add(key)
        value = "none feasible" if h.best_value is None else f"{h.best_value:.5g}"
        parts.append(f"{'gen ' + str(h.step) if h.phase == 'global' else 'refined'} {value}")
    return " → ".join(parts)


def _serve(args: argparse.Namespace) -> int:
    from studio.ui.warmup import prestart

    # The simulator's compile process first of all, before the studio imports and analyses anything: on a
    # cold cache it is the long pole (``studio.ui.warmup``).
    prestart()
    from studio.ui.app import serve

    serve(
        _design_from_args(args),
        host=args.host,
        port=args.port,
        design_path=args.design,
        explicit=bool(args.preset),
        allowed_origins=tuple(args.allow_origin),
    )
    return 0


def _version() -> str:
    from studio import __version__

    return __version__


def _design_arguments(parser: argparse.ArgumentParser, verb: str) -> None:
    """The design a command works on: a file, or a preset by name (default: the paper's vehicle)."""
    parser.add_argument(
        "design",
        nargs="?",
        help="design YAML file, '-' to read it from standard input (default: the paper-oval-hover preset)",
    )
    parser.add_argument("--preset", help=f"{verb} a preset by name instead of a file")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="auv-studio", description=__doc__)
    parser.add_argument("--version", action="version", version=f"auv-studio {_version()}")
    sub = parser.add_subparsers(dest="command")

    serve = sub.add_parser("serve", help="start the browser studio (the default command)")
    source = serve.add_mutually_exclusive_group()
    source.add_argument("--design", help="design YAML file to open")
    source.add_argument("--preset", help="preset name (default: paper-oval-hover)")
    serve.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    serve.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    serve.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="URL",
        help="also let pages of this origin (e.g. http://studio.lab:8080) connect, for a deliberate "
        "remote setup; repeatable (default: only the studio's own address)",
    )
    serve.set_defaults(run=_serve)

    analyze = sub.add_parser("analyze", help="print the analysis of a design")
    _design_arguments(analyze, "analyze")
    analyze.add_argument("--json", action="store_true", help="print JSON instead of the text report")
    analyze.set_defaults(run=_analyze)

    sim = sub.add_parser("simulate", help="simulate a design in 6 DoF")
    _design_arguments(sim, "simulate")
    sim.add_argument("--duration", type=float, required=True, help="simulated time, s")
    sim.add_argument("--dt", type=float, default=0.01, help="RK4 step, s (default 0.01)")
    drive = sim.add_mutually_exclusive_group()
    drive.add_argument("--wrench", help="body wrench X,Y,Z,K,M,N (N, N·m) applied through the allocator")
    drive.add_argument("--target", help="pose target x,y,z (m, NED), roll,pitch,yaw (deg) for pose tracking")
    sim.add_argument(
        "--hold-attitude", action="store_true", help="hold the initial attitude while --wrench acts"
    )
    sim.add_argument("--current", help="water velocity in NED, VN,VE,VD (m/s)")
    sim.add_argument(
        "--ideal-thrust",
        action="store_true",
        help="ideal actuators: no thruster lag and no saturation, the wrench acts as commanded",
    )
    sim.add_argument("--json", action="store_true", help="print the run as JSON")
    sim.set_defaults(run=_simulate)

    cmp = sub.add_parser("compare", help="compare designs side by side")
    cmp.add_argument("designs", nargs="*", help="design YAML files")
    cmp.add_argument("--preset", action="append", help="add a preset by name (repeatable)")
    cmp.add_argument(
        "--format", choices=COMPARE_FORMATS, default="table", help="output format (default table)"
    )
    cmp.add_argument("-o", "--output", help="write to this file instead of standard output")
    cmp.add_argument("--force", action="store_true", help="overwrite the output file if it exists")
    cmp.add_argument("--no-simulation", action="store_true", help="skip the simulated rows (faster)")
    cmp.set_defaults(run=_compare)

    exp = sub.add_parser("export", help="export a design for other tools (see docs/exports.md)")
    _design_arguments(exp, "export")
    exp.add_argument("--to", required=True, choices=EXPORT_FORMATS, help="output format")
    exp.add_argument(
        "-o",
        "--output",
        help="output file ('-' for standard output; default the download name, e.g. NAME.sdf.zip), or an "
        "existing folder (or one ending in '/') to write the format's files there unpacked",
    )
    exp.add_argument("--force", action="store_true", help="overwrite the output file(s) if they exist")
    exp.add_argument(
        "--bollard-limits",
        action="store_true",
        help="write the catalog's bollard thrust limits instead of the analysis's (jet shares deducted)",
    )
    exp.set_defaults(run=_export)

    opt = sub.add_parser(
        "optimize", help="place thrusters on the hull for an objective (see docs/optimize.md)"
    )
    _design_arguments(opt, "optimise")
    opt.add_argument(
        "--thrusters",
        type=int,
        help="how many thrusters to place (the design's others are replaced, except --fixed ones)",
    )
    opt.add_argument(
        "--objective",
        choices=OBJECTIVE_KINDS,
        default="capacity",
        help="what to maximise (default capacity: the worst capacity over --dofs)",
    )
    opt.add_argument(
        "--dofs", default="surge,sway,heave,roll,pitch,yaw", help="required DoF, comma-separated"
    )
    opt.add_argument(
        "--directions", choices=DIRECTION_KINDS, default="free", help="allowed thrust directions"
    )
    opt.add_argument("--cone-axis", default="0,0,1", help="axis of --directions cone (default z)")
    opt.add_argument(
        "--cone-angle-deg", type=float, default=90.0, help="angle from the cone axis (default 90)"
    )
    opt.add_argument("--symmetric", action="store_true", help="place port/starboard mirror pairs")
    opt.add_argument("--fixed", help="names of the design's thrusters to keep as they are, comma-separated")
    opt.add_argument("--model", help="catalog thruster model to place (default: the replaced thrusters' own)")
    opt.add_argument(
        "--name", help="name prefix of the placed thrusters (default T, or one free of --fixed names)"
    )
    opt.add_argument(
        "--offset-m", type=float, default=0.03, help="stand-off from the hull surface, m (default 0.03)"
    )
    opt.add_argument("--min-spacing-m", type=float, default=0.1, help="minimum distance between thrusters, m")
    opt.add_argument("--keep-out", action="append", help="keep-out sphere x,y,z,radius (m), repeatable")
    opt.add_argument(
        "--frame",
        help="mount on the faces of this box (an ROV frame) instead of the hull: "
        "xmin,ymin,zmin,xmax,ymax,zmax (m)",
    )
    opt.add_argument(
        "--spec", help="problem YAML (groups, constraints, objective) instead of the flags above"
    )
    opt.add_argument("--seed", type=int, default=0, help="random seed (same seed, same result)")
    opt.add_argument(
        "--generations",
        type=int,
        default=150,
        help="differential-evolution generations",
    )
    opt.add_argument(
        "--population",
        type=int,
        default=10,
        help="population per parameter (scipy's popsize)",
    )
    opt.add_argument(
        "--local-evaluations",
        type=int,
        default=2000,
        help="budget of the local refinement",
    )
    opt.add_argument("-o", "--output", required=True, help="write the best design here (YAML)")
    opt.add_argument("--report", help="write the scores, constraints and objective history here (JSON)")
    opt.add_argument("--force", action="store_true", help="overwrite the output files if they exist")
    opt.add_argument("--quiet", action="store_true", help="no progress bar")
    _cluster_arguments(opt)
    opt.set_defaults(run=_optimize)
    opt.set_defaults(parser_defaults={a.dest: a.default for a in opt._actions})

    swp = sub.add_parser(
        "sweep", help="evaluate a grid or random sample of design variants (see docs/sweep.md)"
    )
    swp.add_argument("spec", help="sweep spec YAML")
    swp.add_argument(
        "-o",
        "--output",
        help="output path prefix: writes PREFIX.csv and PREFIX.html "
        "(default: the spec's name in the current directory)",
    )
    swp.add_argument("--quiet", action="store_true", help="no progress bar")
    swp.add_argument(
        "--force", action="store_true", help="overwrite PREFIX.csv and PREFIX.html if they exist"
    )
    _cluster_arguments(swp)
    swp.set_defaults(run=_sweep)
    return parser


def _cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """Where candidates are evaluated: a local Dask cluster (default), an existing one, or this process."""
    where = parser.add_argument_group("evaluation")
    where.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://host:8786)")
    where.add_argument("--serial", action="store_true", help="evaluate in this process, no cluster")
    where.add_argument(
        "--workers",
        type=int,
        help="worker processes of the local cluster (default: one per core)",
    )


_VECTOR_OPTIONS = ("--wrench", "--target", "--current", "--cone-axis", "--keep-out", "--frame")


def _join_vector_values(argv: list[str]) -> list[str]:
    """Write ``--current -0.4,0,0`` as ``--current=-0.4,0,0``: argparse takes a leading minus for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in _VECTOR_OPTIONS and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the command line. Exit status: 0 done, 1 bad data (a design, a file, a server that cannot be
    reached — one line on standard error, no traceback), 2 bad usage (argparse, or an option's value),
    130 interrupted."""
    parser = _parser()
    argv = _join_vector_values(sys.argv[1:] if argv is None else list(argv))
    # Plain `auv-studio` (or `auv-studio --port 9000`) is `auv-studio serve …`.
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version")):
        argv = ["serve", *argv]
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except DesignError as err:
        print(f"auv-studio: error: {err}", file=sys.stderr)
        # A bad option value (its field is the flag) is a usage error; anything in the data is not.
        return 2 if err.field.startswith("--") else 1
    except (OSError, TimeoutError) as err:  # ConnectionError is an OSError
        print(f"auv-studio: error: {type(err).__name__}: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("auv-studio: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
