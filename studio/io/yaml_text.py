"""Read YAML text into plain data, bounded: the one way the studio parses a YAML file.

PyYAML's ``safe_load`` is safe from code execution but not from size: a 2.5 KB file of nested aliases
("billion laughs") expands to 10⁹ nodes, 3,000 levels of nesting overflow the stack, and a duplicate key
silently keeps the last value. Design files, sweep specs and optimisation problems are small hand-written
mappings, so this reader refuses, each with the line and column:

- text longer than ``max_bytes`` (1 MiB by default, far above any real design);
- anchors and aliases (``&name`` / ``*name``): a design states each value where it applies;
- nesting deeper than ``MAX_DEPTH`` and more than ``MAX_NODES`` nodes;
- a key given twice in one mapping;
- a number written with more than ``MAX_NUMBER_CHARS`` characters (Python refuses to convert an integer
  of more than 4,300 digits, and no design quantity needs more than a few dozen);
- an explicit tag other than YAML's core ones (``!!binary``, ``!!set``, ``!!timestamp``…).

Plain scalars are resolved as YAML 1.2's core schema does, not as PyYAML's YAML 1.1 resolver: ``1:30`` is
the text "1:30" (1.1 reads it as the sexagesimal 90), ``017`` is 17 (1.1: octal 15), ``0o17`` and
``0x1F`` are octal and hexadecimal, ``yes``/``no``/``on``/``off`` are text (only ``true``/``false`` are
booleans), ``2024-01-02`` is text (no dates), and ``<<`` is a plain key (no merge). Two extensions to the
core schema are kept: ``1e3`` is the number 1000 (PyYAML would hand back the text "1e3"), and digits may
be grouped with underscores (``1_000``), as in Python.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, ClassVar

import yaml

from studio.errors import DesignError, shown

__all__ = ["MAX_DEPTH", "MAX_NODES", "MAX_NUMBER_CHARS", "MAX_YAML_BYTES", "read_yaml", "read_yaml_file"]

#: Largest YAML text read (bytes of UTF-8).
MAX_YAML_BYTES = 1 << 20
#: Deepest nesting of mappings and lists.
MAX_DEPTH = 32
#: Most nodes (scalars, lists, mappings) in one file.
MAX_NODES = 200_000
#: Longest number literal read (characters, sign and underscores included).
MAX_NUMBER_CHARS = 1000

_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
_STR = "tag:yaml.org,2002:str"
_CORE_TAGS = frozenset({_INT, _FLOAT, _BOOL, _NULL, _STR, "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"})

# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution), plus underscores between
# digits and exponents without a dot.
_DIGITS = r"[0-9](?:_?[0-9])*"
_INT_12 = re.compile(rf"^(?:[-+]?{_DIGITS}|0o[0-7](?:_?[0-7])*|0x[0-9a-fA-F](?:_?[0-9a-fA-F])*)$")
_FLOAT_12 = re.compile(
    rf"^(?:[-+]?(?:\.{_DIGITS}|{_DIGITS}(?:\.(?:{_DIGITS})?)?)(?:[eE][-+]?{_DIGITS})?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
_BOOL_12 = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL_12 = re.compile(r"^(?:~|null|Null|NULL|)$")


class _Refused(yaml.YAMLError):
    def __init__(self, problem: str, mark: yaml.Mark | None) -> None:
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader without aliases, with depth, node and number-length limits, unique keys, core tags
    only and YAML 1.2's resolution of plain scalars."""

    # Replaced below by the YAML 1.2 core resolvers (the class attribute, not SafeLoader's, is changed).
    yaml_implicit_resolvers: ClassVar[dict[Any, list[tuple[str, re.Pattern[str]]]]] = {}

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(
                "anchors and aliases (&name, *name) are not allowed in a design file; write each value out",
                event.start_mark,
            )
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise _Refused(
                f"more than {MAX_NODES} values; this is not a design file", self.peek_event().start_mark
            )
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(f"nested deeper than {MAX_DEPTH} levels", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        if node.tag not in _CORE_TAGS:
            raise _Refused(
                f"the tag {shown(node.tag)} is not allowed; write plain numbers, text, lists and mappings",
                node.start_mark,
            )
        if node.tag in (_INT, _FLOAT) and isinstance(node, yaml.ScalarNode):
            _check_length(node, None)
        return super().construct_object(node, deep=deep)

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, yaml.Node] = {}
        for key_node, value_node in node.value:
            key = self.construct_object(key_node, deep=deep)
            if isinstance(value_node, yaml.ScalarNode) and value_node.tag in (_INT, _FLOAT):
                _check_length(value_node, key)
            try:
                duplicate = key in seen
            except TypeError:
                raise _Refused("a mapping key must be plain text or a number", key_node.start_mark) from None
            if duplicate:
                first = seen[key].start_mark
                raise _Refused(
                    f"key {shown(key)} is given twice in one mapping (first at line {first.line + 1}); keep one",
                    key_node.start_mark,
                )
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def _check_length(node: yaml.ScalarNode, key: object) -> None:
    """Refuse a number literal longer than MAX_NUMBER_CHARS, naming its key when it has one."""
    if len(node.value) > MAX_NUMBER_CHARS:
        what = f"{shown(key)} is" if key is not None else "this is"
        raise _Refused(
            f"{what} a number of {len(node.value)} characters; at most {MAX_NUMBER_CHARS} are read",
            node.start_mark,
        )


def _construct_int(loader: yaml.SafeLoader, node: yaml.Node) -> int:
    """Return the YAML 1.2 integer ``node`` (decimal, ``0o`` octal or ``0x`` hexadecimal)."""
    text = str(loader.construct_scalar(node)).replace("_", "")  # pyright: ignore[reportArgumentType]
    try:
        if text.startswith("0o"):
            return int(text[2:], 8)
        if text.startswith("0x"):
            return int(text[2:], 16)
        return int(text, 10)  # "017" is 17: leading zeros are decimal in YAML 1.2
    except ValueError:  # an explicit !!int on text that is not one
        raise _Refused(f"{shown(text)} is not an integer", node.start_mark) from None


def _construct_float(loader: yaml.SafeLoader, node: yaml.Node) -> float:
    """Return the YAML 1.2 float ``node`` (``.inf``, ``-.inf`` and ``.nan`` included)."""
    text = str(loader.construct_scalar(node)).replace("_", "")  # pyright: ignore[reportArgumentType]
    special = text.lower().lstrip("+-")
    if special in (".inf", ".nan"):
        value = float(special[1:])
        return -value if text.startswith("-") else value
    try:
        return float(text)
    except ValueError:  # an explicit !!float on text that is not one
        raise _Refused(f"{shown(text)} is not a number", node.start_mark) from None


for _tag, _pattern, _first in (
    (_BOOL, _BOOL_12, "tTfF"),
    (_NULL, _NULL_12, ["~", "n", "N", ""]),
    (_INT, _INT_12, "-+0123456789"),
    (_FLOAT, _FLOAT_12, "-+0123456789."),
):
    _BoundedLoader.add_implicit_resolver(_tag, _pattern, list(_first))
_BoundedLoader.add_constructor(_INT, _construct_int)
_BoundedLoader.add_constructor(_FLOAT, _construct_float)


def read_yaml(text: str, *, what: str = "design file", max_bytes: int = MAX_YAML_BYTES) -> Any:
    """Parse ``text`` into plain data (dicts, lists, str, int, float, bool, None).

    Raises
    ------
    DesignError
        Not valid YAML, or beyond the bounds above; the message gives the line and column.
    """
    size = len(text.encode("utf-8", errors="replace"))
    if size > max_bytes:
        raise DesignError(
            "", f"the {what} is {size / 2**20:.1f} MiB; at most {max_bytes / 2**20:.0f} MiB is read"
        )
    if "\x00" in text:
        raise DesignError("", f"the {what} contains a NUL character; it is not a text file")
    loader = _BoundedLoader(text)
    try:
        return loader.get_single_data()
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err)
        raise DesignError("", f"not valid YAML{where}: {problem}") from None
    except RecursionError:
        raise DesignError("", f"not valid YAML: nested deeper than {MAX_DEPTH} levels") from None
    finally:
        loader.dispose()


def read_yaml_file(path: str | Path, *, what: str = "design file", max_bytes: int = MAX_YAML_BYTES) -> Any:
    """Read and parse the YAML file ``path`` (see :func:`read_yaml`); a missing, unreadable, oversized
    or non-UTF-8 file is a DesignError naming it."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise DesignError(
                "",
                f"{what} {shown(str(path))} is {size / 2**20:.1f} MiB; at most "
                f"{max_bytes / 2**20:.0f} MiB is read",
            )
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise DesignError("", f"cannot read {what} {shown(str(path))}: {err}") from None
    return read_yaml(text, what=what, max_bytes=max_bytes)
