"""The verdict window collapses to one line on demand and expands again (issue 20, item 3), in a real browser.

Before, the floating window could only move to another corner: it always took its ~250 px of lines.
"""

from __future__ import annotations

from .conftest import open_studio

#: The floating verdict window's rectangle (CSS px): the window (a Mantine paper) that holds its tab.
VERDICT_RECT = """() => {
  const tab = [...document.querySelectorAll('[role=tab]')].find(t => t.textContent.trim() === 'Verdict');
  const r = tab.closest('.mantine-Paper-root').getBoundingClientRect();
  return [r.left, r.top, r.right, r.bottom];
}"""
#: How many full verdict lines and one-line summaries are shown (laid out, not hidden).
SHOWN = """() => ({
  lines: [...document.querySelectorAll('.auv-verdict')].filter(e => e.getClientRects().length > 0).length,
  summary: [...document.querySelectorAll('.auv-verdict-line')].filter(e => e.getClientRects().length > 0)
    .map(e => [e.innerText, e.getBoundingClientRect().height]),
})"""


def _height(page) -> float:
    rect = page.evaluate(VERDICT_RECT)
    return rect[3] - rect[1]


def test_the_verdict_collapses_to_one_line_and_expands_again(page, fresh) -> None:
    open_studio(page, fresh)
    page.wait_for_function(f"() => ({SHOWN})().lines >= 5", timeout=30_000)
    full = _height(page)
    assert page.evaluate(SHOWN)["summary"] == []

    page.get_by_role("button", name="Collapse verdict to one line").click()
    page.wait_for_function(
        f"() => ({SHOWN})().lines === 0 && ({SHOWN})().summary.length === 1", timeout=30_000
    )
    page.wait_for_function(
        f"(full) => {{ const r = ({VERDICT_RECT})(); return r[3] - r[1] < full - 100; }}",
        arg=full,
        timeout=30_000,
    )
    ((text, height),) = page.evaluate(SHOWN)["summary"]
    assert text.startswith("! paper-oval-hover: 5 fine, 2 to watch, 0 wrong") and "\n" not in text
    assert height < 30  # one line of text
    assert not page.get_by_role("button", name="Undo").is_visible()

    page.get_by_role("button", name="Expand verdict").click()
    page.wait_for_function(
        f"() => ({SHOWN})().lines >= 5 && ({SHOWN})().summary.length === 0", timeout=30_000
    )
    page.wait_for_function(
        f"(full) => {{ const r = ({VERDICT_RECT})(); return r[3] - r[1] > full - 5; }}",
        arg=full,
        timeout=30_000,
    )
    assert page.get_by_role("button", name="Undo").is_visible()
