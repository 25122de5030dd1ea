"""Text from a design or a file, escaped for the GUI element it goes into.

Every string a person or a file chose — design, thruster, component and preset names, descriptions, file
names, error texts quoting them — passes through one of these before it reaches the page:

- ``md_text`` / ``md_cell`` / ``md_code`` for Markdown elements (``gui.add_markdown``),
- ``html_text`` for HTML elements (``gui.add_html``),
- nothing for plain-text elements: viser 1.1.1 draws GUI labels, hints, dropdown options, button texts,
  notification titles and bodies, and scene labels as React text nodes, so markup in them is shown as
  typed (checked in chromium); escaping them would show the backslashes.

viser 1.1.1's Markdown element is react-markdown with remark-gfm and rehype-raw: raw HTML in the Markdown
becomes real elements (an ``<img src=…>`` in a name was fetched from its host), and GFM turns any
``www.``, ``http://`` or ``a@b.c`` in the *text* into a link — after parsing, so neither backslash escapes
nor character references stop it (both seen in chromium). Hence ``md_text``:

- ``& < >`` become character references (shown as typed, never a tag or an entity),
- ``\\ ` * _ ~ [ ] |`` are backslash-escaped: no emphasis, code, strike-through, link or cell break,
- the first character, where a line may start, is escaped when it could open a block (``# - + = >``,
  ``1.``, leading spaces), since the caller may put the text at the start of a line,
- an empty HTML comment goes before each ``@``, ``://`` and the ``.`` of ``www.``: it splits the text
  node, so the GFM link finder never sees a whole address, and draws no element (it is never first, so it
  cannot open an HTML block),
- a line break becomes the visible mark ``↵`` (a newline would end a table row or the paragraph).

Other ASCII punctuation (``- . : ' " ( ) !`` …) is left as it is mid-line: it means nothing there, and
the Markdown source stays readable (``h-aft-port`` stays ``h-aft-port``).
"""

from __future__ import annotations

import html
import re

__all__ = ["LINE_BREAK_MARK", "html_text", "md_cell", "md_code", "md_text", "one_line"]

#: What a line break inside a name is shown as, wherever the name sits on one line.
LINE_BREAK_MARK = "↵"

_LINE_BREAK = re.compile(r"\r\n|\r|\n")
_REFERENCE = {"&": "&amp;", "<": "&lt;", ">": "&gt;"}
_ESCAPED = frozenset("\\`*_~[]|")
_BLOCK_OPENERS = frozenset("#-+=")
_ORDERED_LIST = re.compile(r"\d+[.)]")
_SPLIT = "<!-- -->"


def one_line(value: object) -> str:
    """Return ``value`` as text on one line: each line break (``\n``, ``\r\n``, ``\r``) is ``↵``."""
    return _LINE_BREAK.sub(LINE_BREAK_MARK, str(value))


def _splits_before(text: str, i: int) -> bool:
    """Whether ``text[i]`` starts what completes a GFM link literal (an ``@``, ``://``, ``www``'s dot)."""
    ch = text[i]
    return i > 0 and (
        ch == "@"
        or (ch == ":" and text.startswith("//", i + 1))
        or (ch == "." and text[i - 3 : i].lower() == "www")
    )


def md_text(value: object) -> str:
    """Return ``value`` as Markdown that viser shows exactly as typed, on one line (module doc)."""
    text = one_line(value)
    lead = len(text) - len(text.lstrip(" \t"))
    listed = _ORDERED_LIST.match(text)
    out: list[str] = []
    for i, ch in enumerate(text):
        if _splits_before(text, i):
            out.append(_SPLIT)
        if i < lead:
            out.append(f"&#{ord(ch)};")
        elif ch in _REFERENCE:
            out.append(_REFERENCE[ch])
        elif ch in _ESCAPED or (i == 0 and ch in _BLOCK_OPENERS) or (listed and i == listed.end() - 1):
            out.append("\\" + ch)
        else:
            out.append(ch)
    return "".join(out)


def md_cell(value: object) -> str:
    """Return ``value`` as the text of a GFM table cell: ``md_text`` (its ``\\|`` keeps the cell, ``↵`` the
    row)."""
    return md_text(value)


def md_code(value: object) -> str:
    """Return ``value`` as a Markdown code span outside tables (in a table a ``|`` would still split the
    cell): the fence is one backtick longer than the longest run inside, padded when the text begins or
    ends with a backtick; inside a code span nothing is Markdown or HTML, and no link is found."""
    text = one_line(value)
    longest = max((len(run) for run in re.findall(r"`+", text)), default=0)
    fence = "`" * (longest + 1)
    pad = " " if text.startswith(("`", " ")) or text.endswith(("`", " ")) else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def html_text(value: object, *, keep_line_breaks: bool = False) -> str:
    """Return ``value`` HTML-escaped (``& < > " '``) for an HTML element; its line breaks become ``↵``
    unless ``keep_line_breaks`` (text inside a ``<pre>``)."""
    text = str(value) if keep_line_breaks else one_line(value)
    return html.escape(text, quote=True)
