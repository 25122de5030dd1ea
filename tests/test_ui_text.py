"""The one escaping helper of the UI (studio.ui.text), checked against an independent CommonMark parser
(markdown-it-py, which viser's rich dependency brings) and by hand; the real browser's view of it is in
tests/browser/test_names_escaped.py."""

from __future__ import annotations

import html
import re
from html.parser import HTMLParser

from hypothesis import given
from hypothesis import strategies as st
from markdown_it import MarkdownIt

from studio.ui.text import LINE_BREAK_MARK, html_text, md_cell, md_code, md_text, one_line

#: CommonMark with raw HTML allowed (as rehype-raw allows it) and GFM's tables and strike-through.
_MD = MarkdownIt("commonmark", {"html": True}).enable(["table", "strikethrough"])

HOSTILE = [
    'x<img src="http://example.com/i.png" onerror="alert(1)">',
    "a|b *bold* _u_ `code` [link](http://example.com/l)\nsecond line",
    "www.example.com http://example.com mailto:a@b.com a@b.com",
    "    four spaces *x*",
    "# head",
    "> quote",
    "1. list",
    "2) list",
    "- item",
    "+ item",
    "===",
    "&lt; &amp; \\ \\* trailing\\",
    "~~strike~~ <http://example.com>",
    "![i](http://example.com/i.png)",
    "<!-- c --> x",
    "``` fence",
    "line\r\nbreaks\rboth",
]


class _Reader(HTMLParser):
    """The tags and the text of rendered HTML, as a browser would read them."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs) -> None:
        self.tags.append(tag)

    def handle_data(self, data) -> None:
        self.text.append(data)


def _read(markdown: str) -> tuple[list[str], str]:
    reader = _Reader()
    reader.feed(_MD.render(markdown))
    return reader.tags, "".join(reader.text).strip()


def test_hostile_names_read_as_typed_in_a_paragraph() -> None:
    for name in HOSTILE:
        tags, text = _read(md_text(name))
        assert tags == ["p"], (name, tags)
        assert text == one_line(name).strip(), name


def test_hostile_names_stay_in_their_table_cells() -> None:
    header = "| " + " | ".join(md_cell(n) for n in HOSTILE) + " |"
    table = "\n".join([header, "|" + "---|" * len(HOSTILE), "| " + " | ".join(["x"] * len(HOSTILE)) + " |"])
    html_out = _MD.render(table)
    cells = re.findall(r"<th>(.*?)</th>", html_out, flags=re.S)
    assert len(cells) == len(HOSTILE)  # no '|' split a cell, no newline ended the row
    for name, cell in zip(HOSTILE, cells):
        assert "<" not in cell.replace("<!-- -->", ""), cell  # no element inside the cell
        assert html.unescape(cell.replace("<!-- -->", "")).strip() == one_line(name).strip()


@given(
    st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")) | st.sampled_from("\n\r"))
)
def test_any_text_is_one_paragraph_of_itself(name: str) -> None:
    shown = one_line(name).strip()
    tags, text = _read(md_text(name))
    # Leading spaces are character references, so even a text of spaces is a paragraph (of a space).
    assert tags == (["p"] if name else []), (name, tags)
    # HTML collapses runs of spaces, and CommonMark turns NUL into U+FFFD.
    assert re.sub(r"\s+", " ", text).strip() == re.sub(r"\s+", " ", shown).strip()


def test_link_literals_are_split_where_gfm_would_find_them() -> None:
    # GFM finds links in the text after parsing (escapes do not stop it): an empty comment splits the text
    # node before '@', '://' and www's dot, and nowhere else.
    assert md_text("www.a.com") == "www<!-- -->.a.com"
    assert md_text("see http://a.b") == "see http<!-- -->://a.b"
    assert md_text("a@b.com") == "a<!-- -->@b.com"
    assert md_text("@start") == "@start"  # a comment first would open an HTML block
    assert (
        md_text("Not applied: thruster 'h-aft-port' (2.5 m)") == "Not applied: thruster 'h-aft-port' (2.5 m)"
    )


def test_line_breaks_are_a_visible_mark() -> None:
    assert one_line("a\nb\r\nc\rd") == f"a{LINE_BREAK_MARK}b{LINE_BREAK_MARK}c{LINE_BREAK_MARK}d"
    assert "\n" not in md_text("a\nb") and "\n" not in html_text("a\nb")
    assert html_text("a\nb", keep_line_breaks=True) == "a\nb"


def test_html_text_escapes_markup_and_quotes() -> None:
    assert html_text("""<img src="x" onerror='y'> & co""") == (
        "&lt;img src=&quot;x&quot; onerror=&#x27;y&#x27;&gt; &amp; co"
    )


def test_code_spans_hold_any_text() -> None:
    for name in [*HOSTILE, "a``b`", "`x", "x`"]:
        tags, text = _read(md_code(name))
        assert tags == ["p", "code"], (name, tags)
        assert text == one_line(name).strip()
