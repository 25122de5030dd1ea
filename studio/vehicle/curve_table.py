"""Thruster curve tables: the catalog's data-file format, read strictly, for the catalog and a designer's own.

A curve table is CSV text in the format of the catalog's own files (``studio/data/thrusters/t200.csv``):
``#`` comment lines first (where the figures come from), then the header line

    voltage_v,command_us,rpm,current_a,power_w,thrust_kgf

and one row per (supply voltage V, ESC command µs): shaft speed rev/min, supply current A, electrical power W
and signed bollard thrust kgf (reverse < 0, commands below the 1500 µs neutral; forward > 0 above it). Rows
run voltage by voltage, each voltage's commands increasing, and every voltage gives the same commands. The
studio takes electrical power from ``power_w`` (current is kept for the record; the T200's source has a
slip in it, see t200.csv).

:class:`CurveTable` is such a table held in a design (a designer's uploaded curve, saved inline so the design
file is self-contained); :func:`curve_from_rows` turns the rows of either kind into the one
:class:`~studio.physics.thruster_curve.ThrusterCurve` every figure is taken from.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from studio.errors import DesignError, shown
from studio.physics.thruster_curve import KGF_N, ThrusterCurve

__all__ = [
    "CURVE_COLUMNS",
    "MAX_CURVE_BYTES",
    "MAX_CURVE_ROWS",
    "CurveTable",
    "curve_from_rows",
    "parse_curve_csv",
]

#: The columns of a curve table, in order, each with its unit in its name.
CURVE_COLUMNS: tuple[str, ...] = ("voltage_v", "command_us", "rpm", "current_a", "power_w", "thrust_kgf")
#: Bounds on an uploaded table: the T200's six voltages × 201 commands are 1206 rows (49 kB). A design keeps its
#: curves inline, so these (with ``Design``'s at most four curves) keep a saved design inside the 1 MiB and
#: 200 000 values a design file may have (``studio.io.yaml_text``): it always reads back.
MAX_CURVE_BYTES = 256 * 2**10
MAX_CURVE_ROWS = 2500
MAX_CURVE_VOLTAGES = 32
MAX_SOURCE_CHARS = 2000
NEUTRAL_US = 1500.0
#: Sane ranges per column (inclusive): an ESC's pulse widths, and what a thruster a vehicle carries can do.
_RANGES: dict[str, tuple[float, float, str]] = {
    "voltage_v": (1.0, 1000.0, "V"),
    "command_us": (500.0, 2500.0, "µs"),
    "rpm": (0.0, 100_000.0, "rev/min"),
    "current_a": (0.0, 1000.0, "A"),
    "power_w": (0.0, 100_000.0, "W"),
    "thrust_kgf": (-1000.0, 1000.0, "kgf"),
}

Row = tuple[float, float, float, float, float, float]


def _g(x: float) -> str:
    """A table value as written (14, not 14.0)."""
    return f"{x:g}"


def _check_rows(rows: tuple[Row, ...], where: list[str]) -> None:
    """Raise DesignError (field ``where[k]`` of row k, e.g. ``line 12``) unless ``rows`` is a complete, ordered,
    sane table: ranges, order, the same commands at every voltage, thrust signs, thrust on both branches."""
    if len(rows) > MAX_CURVE_ROWS:
        raise DesignError("rows", f"has {len(rows)} rows; a curve table may have at most {MAX_CURVE_ROWS}")
    if len(rows) < 3:
        raise DesignError("rows", f"has {len(rows)} rows; a curve needs at least 3 commands at a voltage")
    for k, row in enumerate(rows):
        for name, value in zip(CURVE_COLUMNS, row):
            lo, hi, unit = _RANGES[name]
            if not (math.isfinite(value) and lo <= value <= hi):
                raise DesignError(
                    f"{where[k]}, column {name}", f"must be {lo:g} to {hi:g} {unit}, got {shown(value)}"
                )
        command, thrust = row[1], row[5]
        if (command < NEUTRAL_US and thrust > 0.0) or (command > NEUTRAL_US and thrust < 0.0):
            raise DesignError(
                f"{where[k]}, column thrust_kgf",
                f"{_g(thrust)} kgf at {_g(command)} µs has the wrong sign: thrust is negative (reverse) "
                f"below the {NEUTRAL_US:g} µs neutral and positive (forward) above it",
            )
    commands: list[float] = []
    voltages: list[float] = []
    first = 0
    for k, row in enumerate(rows):
        v, c = row[0], row[1]
        if not voltages or v != voltages[-1]:
            if voltages and v < voltages[-1]:
                raise DesignError(
                    f"{where[k]}, column voltage_v",
                    f"{_g(v)} V comes after {_g(voltages[-1])} V: give the voltages in increasing order, "
                    "each voltage's rows together",
                )
            if voltages and k - first != len(commands):
                raise DesignError(
                    f"{where[k]}, column voltage_v",
                    f"{_g(voltages[-1])} V stops after {k - first} commands where {_g(voltages[0])} V gives "
                    f"{len(commands)}: every voltage must give the same commands",
                )
            voltages.append(v)
            if len(voltages) > MAX_CURVE_VOLTAGES:
                raise DesignError(
                    f"{where[k]}, column voltage_v",
                    f"a curve table may give at most {MAX_CURVE_VOLTAGES} voltages",
                )
            first = k
        elif c <= rows[k - 1][1]:
            raise DesignError(
                f"{where[k]}, column command_us",
                f"{_g(c)} µs is not above the row before it ({_g(rows[k - 1][1])} µs) at {_g(v)} V: "
                "give each voltage's commands in increasing order, each once",
            )
        i = k - first
        if len(voltages) == 1:
            commands.append(c)
        elif i >= len(commands) or c != commands[i]:
            expected = f"{_g(commands[i])} µs" if i < len(commands) else f"only {len(commands)} commands"
            raise DesignError(
                f"{where[k]}, column command_us",
                f"{_g(c)} µs at {_g(v)} V where {_g(voltages[0])} V has {expected}: every voltage "
                "must give the same commands",
            )
    if len(rows) - first != len(commands):
        raise DesignError(
            "rows",
            f"the last voltage, {_g(voltages[-1])} V, gives {len(rows) - first} commands where "
            f"{_g(voltages[0])} V gives {len(commands)}: every voltage must give the same commands",
        )
    if len(commands) < 3:
        raise DesignError("rows", f"each voltage gives {len(commands)} commands; a curve needs at least 3")
    if not commands[0] < NEUTRAL_US < commands[-1]:
        raise DesignError(
            "rows",
            f"the commands run {_g(commands[0])} to {_g(commands[-1])} µs; they must span the "
            f"{NEUTRAL_US:g} µs neutral, reverse below it and forward above",
        )
    table = np.asarray(rows, dtype=float).reshape(len(voltages), len(commands), len(CURVE_COLUMNS))
    for j, v in enumerate(voltages):
        thrust = table[j, :, 5]
        for branch, some in (("forward", thrust > 0.0), ("reverse", thrust < 0.0)):
            if not some.any():
                raise DesignError("rows", f"the table at {_g(v)} V has no {branch} thrust")


def curve_from_rows(rows: np.ndarray, *, name: str, source: str) -> ThrusterCurve:
    """Return the curve of a checked table's rows ``(n, 6)``: thrust from kgf (×9.80665 N), power from
    ``power_w``, shaft speed from rev/min (/60): the one conversion the catalog and a designer's file share."""
    rows = np.asarray(rows, dtype=float)
    voltages = np.unique(rows[:, 0])
    commands = np.unique(rows[:, 1])
    grid = np.full((voltages.size, commands.size, 3), np.nan)
    vi = np.searchsorted(voltages, rows[:, 0])
    ci = np.searchsorted(commands, rows[:, 1])
    grid[vi, ci] = np.column_stack([rows[:, 5] * KGF_N, rows[:, 4], rows[:, 2] / 60.0])
    if np.isnan(grid).any():
        raise DesignError("rows", f"the {name} table does not cover every command at every voltage")
    return ThrusterCurve(
        name=name,
        voltages_v=voltages,
        command_us=commands,
        thrust_n=grid[:, :, 0],
        power_w=grid[:, :, 1],
        shaft_speed_rps=grid[:, :, 2],
        source=source,
        neutral_us=NEUTRAL_US,
    )


@dataclass(frozen=True)
class CurveTable:
    """A designer's thruster curve, held in the design (``thruster_curves``), named for its thrusters' model.

    ``rows`` are the table's rows in :data:`CURVE_COLUMNS` order; ``source`` says where it came from (the
    uploaded file's name and its comment lines). The model follows the design's supply voltage; with none
    named it runs at the table's highest voltage (its full rating).
    """

    name: str
    rows: tuple[Row, ...]
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or len(self.name) > 64:
            raise DesignError("name", f"must be a name of 1 to 64 characters, got {shown(self.name)}")
        if not isinstance(self.source, str) or len(self.source) > MAX_SOURCE_CHARS:
            raise DesignError("source", f"must be text of at most {MAX_SOURCE_CHARS} characters")
        try:
            rows = tuple(tuple(float(x) for x in row) for row in self.rows)
        except (TypeError, ValueError):
            raise DesignError("rows", "must be rows of six numbers") from None
        for k, row in enumerate(rows):
            if len(row) != len(CURVE_COLUMNS):
                raise DesignError(
                    f"rows[{k}]",
                    f"has {len(row)} values; a row gives the {len(CURVE_COLUMNS)} columns "
                    + ", ".join(CURVE_COLUMNS),
                )
        _check_rows(rows, [f"rows[{k}]" for k in range(len(rows))])  # pyright: ignore[reportArgumentType]
        object.__setattr__(self, "rows", rows)

    @functools.cached_property
    def curve(self) -> ThrusterCurve:
        """The table as the curve every figure of its thrusters comes from."""
        return curve_from_rows(np.asarray(self.rows), name=self.name, source=self.source or self.name)

    @property
    def nominal_voltage_v(self) -> float:
        """The voltage its thrusters run at when the design names no supply: the highest tabulated, V."""
        return float(self.rows[-1][0])


def parse_curve_csv(text: str, *, name: str, file_name: str) -> CurveTable:
    """Read a curve table's CSV text (the catalog's format, see the module docstring) as :class:`CurveTable`.

    Raises DesignError whose field names the line (and column) at fault — ``line 14, column power_w`` — so the
    designer can find it; nothing is kept of a table that fails.
    """
    if len(text.encode("utf-8")) > MAX_CURVE_BYTES:
        raise DesignError(
            file_name,
            f"is {len(text.encode('utf-8')) / 2**10:.0f} KiB; a curve file may be at most "
            f"{MAX_CURVE_BYTES // 2**10} KiB",
        )
    lines = text.splitlines()
    notes: list[str] = []
    header_at = None
    for n, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            if header_at is None:
                notes.append(stripped[1:].strip())
                continue
            raise DesignError(
                f"{file_name} line {n}", "a comment must come before the header line, not among the rows"
            )
        if header_at is None:
            columns = [c.strip() for c in stripped.split(",")]
            if tuple(columns) != CURVE_COLUMNS:
                raise DesignError(
                    f"{file_name} line {n}",
                    f"the header must be exactly {','.join(CURVE_COLUMNS)} (units in the names: V, µs, rev/min, "
                    f"A, W, kgf), got {shown(stripped[:200])}",
                )
            header_at = n
            break
    if header_at is None:
        raise DesignError(file_name, f"has no header line {','.join(CURVE_COLUMNS)}; is it a thruster curve?")
    rows: list[Row] = []
    where: list[str] = []
    for n, line in enumerate(lines[header_at:], start=header_at + 1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            raise DesignError(
                f"{file_name} line {n}", "a comment must come before the header line, not among the rows"
            )
        cells = [c.strip() for c in stripped.split(",")]
        if len(cells) != len(CURVE_COLUMNS):
            raise DesignError(
                f"{file_name} line {n}",
                f"has {len(cells)} values; each row gives the {len(CURVE_COLUMNS)} columns {','.join(CURVE_COLUMNS)}",
            )
        values = []
        for column, cell in zip(CURVE_COLUMNS, cells):
            try:
                values.append(float(cell))
            except ValueError:
                raise DesignError(
                    f"{file_name} line {n}, column {column}", f"must be a number, got {shown(cell[:40])}"
                ) from None
        rows.append(tuple(values))  # pyright: ignore[reportArgumentType]
        where.append(f"{file_name} line {n}")
        if len(rows) > MAX_CURVE_ROWS:
            raise DesignError(
                file_name, f"has more than {MAX_CURVE_ROWS} rows; a curve table may have at most that"
            )
    _check_rows(tuple(rows), where)
    source = f"{file_name}: " + " ".join(notes) if notes else file_name
    try:
        return CurveTable(name=name, rows=tuple(rows), source=source[:MAX_SOURCE_CHARS])
    except DesignError as err:
        raise DesignError(f"{file_name} {err.field}", err.problem) from None
