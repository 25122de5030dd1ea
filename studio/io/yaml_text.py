"""Read YAML text into plain data, bounded: the one way the studio parses a YAML file.

PyYAML's ``safe_load`` is safe from code execution but not from size: a 2.5 KB file of nested aliases
("billion laughs") expands to 10⁹ nodes, 3,000 levels of nesting overflow the stack, and a duplicate key
silently keeps the last value. Design files, sweep specs and optimisation problems are small hand-written
mappings, so this reader refuses, each with the line and column:

- text longer than ``max_bytes`` (1 MiB by default, far above any real design);
- anchors and aliases (``&name`` / ``*name``): a design states each value where it applies;
- nesting deeper than ``MAX_DEPTH`` and more than ``MAX_NODES`` nodes;
- a key given twice in one mapping.

It also reads ``1e3`` as the number 1000 (YAML 1.1 demands ``1.0e3`` and PyYAML would hand back the
text "1e3", which the design reader then had to guess at).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from studio.errors import DesignError, shown

__all__ = ["MAX_DEPTH", "MAX_NODES", "MAX_YAML_BYTES", "read_yaml", "read_yaml_file"]

#: Largest YAML text read (bytes of UTF-8).
MAX_YAML_BYTES = 1 << 20
#: Deepest nesting of mappings and lists.
MAX_DEPTH = 32
#: Most nodes (scalars, lists, mappings) in one file.
MAX_NODES = 200_000

# Floats as people write them: 1e3, -2.5E-4, .5e2 — the forms YAML 1.1 leaves as text.
_FLOAT_WITHOUT_DOT = re.compile(r"^[-+]?(?:[0-9][0-9_]*|\.[0-9_]+|[0-9][0-9_]*\.[0-9_]*)[eE][-+]?[0-9]+$")


class _Refused(yaml.YAMLError):
    def __init__(self, problem: str, mark: yaml.Mark | None) -> None:
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader without aliases, with depth and node limits and unique keys."""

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

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, yaml.Node] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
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


_BoundedLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_WITHOUT_DOT, list("-+0123456789."))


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
