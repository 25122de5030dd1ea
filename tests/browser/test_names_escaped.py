"""Names from a design or a file, shown in a real browser: a design whose every name is Markdown and HTML
(an ``<img>`` from another host, ``|``, ``*bold*``, `` `code` ``, a ``[link](…)``, a bare ``www.`` address)
and a preset whose file name also holds a newline are opened, every tab is visited (Compare and its wide
window, Files and its preset list), and the page draws no image or link from a name, sends nothing to
another host, and reads each name as typed (a newline as ``↵``)."""

from __future__ import annotations

import dataclasses
import re
import shutil
from urllib.parse import urlsplit

import pytest

from studio.io.design_yaml import dumps
from studio.io.exports import export_file_name
from studio.io.presets import PRESETS_DIR, load_preset
from studio.ui.text import one_line

from .conftest import open_studio

#: A documentation address (TEST-NET-3, RFC 5737): never routed, and no part of the studio.
HOST = "203.0.113.9"
MARKERS = (HOST, "example.org")


def _hostile(tag: str) -> str:
    """A design name: every Markdown and HTML trick at once (at most 113 characters: Compare adds 7)."""
    return f'{tag}<img src="http://{HOST}/{tag}.png"> | *bold* `code` [link](http://{HOST}/{tag}) www.example.org'


def _hostile_part(tag: str) -> str:
    """A thruster or component name: at most 64 characters and no '/' (they name scene nodes)."""
    return f"{tag}<img src={HOST}>|*b* `c` [l](x:{HOST}) www.x.org"


DESIGN_NAME = _hostile("D")
PRESET_DESIGN_NAME = _hostile("P")
# A file name may hold what a design name may not: a newline.
PRESET_STEM = f"p<img src={HOST}>|*b*`c`[l](x:{HOST})\nnext"
PRESET_LABEL = f"user/{PRESET_STEM}"
#: A file name comes from the browser: no '/' (a path), but every other trick.
UPLOAD_NAME = f"u<img src={HOST}>|*b* `c` [l](x:{HOST}) www.x.org.yaml"


def _design(name: str):
    base = load_preset()
    thrusters = tuple(
        dataclasses.replace(t, name=_hostile_part(f"T{i}")) for i, t in enumerate(base.thrusters)
    )
    components = tuple(
        dataclasses.replace(c, name=_hostile_part(f"C{i}")) for i, c in enumerate(base.mass.components)
    )
    return dataclasses.replace(
        base, name=name, thrusters=thrusters, mass=dataclasses.replace(base.mass, components=components)
    )


@pytest.fixture(scope="module")
def hostile_studio(tmp_path_factory, simulator_compiled):
    """A studio whose open design and one saved preset carry hostile names."""
    from studio.ui.origin_guard import guarded_server
    from studio.ui.session import DesignSession
    from studio.ui.studio import Studio

    root = tmp_path_factory.mktemp("hostile")
    presets = root / "presets"
    (presets / "user").mkdir(parents=True)
    for p in PRESETS_DIR.glob("*.yaml"):
        shutil.copy(p, presets / p.name)
    (presets / "user" / f"{PRESET_STEM}.yaml").write_text(
        dumps(_design(PRESET_DESIGN_NAME), base_dir=presets / "user"), encoding="utf-8"
    )
    server = guarded_server("127.0.0.1", 0)
    session = DesignSession(_design(DESIGN_NAME), working_file=root / "work.yaml")
    st = Studio(server, session, presets_dir=presets, user_presets_dir=presets / "user")
    yield st
    st.close()
    server.stop()


_FOREIGN = """(markers) => {
  // Anything on the page that loads or links: drawn from a name if it names a marker or reads like one.
  const found = [];
  for (const e of document.querySelectorAll('img, a, iframe, video, audio, source, object, embed, link, image')) {
    const attrs = [...e.attributes].map(a => a.value).join(' ');
    const text = e.textContent || '';
    const local = (e.getAttribute('src') || e.getAttribute('href') || '').trim();
    const fromName = markers.some(m => attrs.includes(m) || text.includes(m))
      || /link|www\\.|code|bold/.test(text)
      || (e.tagName === 'IMG' && !(local.startsWith('data:') || local.startsWith(location.origin)));
    if (fromName) found.push(e.outerHTML.slice(0, 300));
  }
  return found;
}"""


def _no_foreign_elements(page, where: str) -> None:
    found = page.evaluate(_FOREIGN, list(MARKERS))
    assert found == [], f"{where}: elements drawn from a name: {found}"


def _table_headers(page, scope: str = "document") -> list[list[str]]:
    return page.evaluate(
        f"""() => [...{scope}.querySelectorAll('table')]
            .filter(t => t.textContent.includes('(open)'))
            .map(t => [...t.querySelectorAll('th')].map(th => th.textContent))"""
    )


def _options(page, combobox: str) -> list[str]:
    """The texts of a dropdown's options, from its own list (Mantine keeps other lists in the page)."""
    box = page.get_by_role("combobox", name=combobox)
    box.click()
    listbox = page.locator(f"[id='{box.get_attribute('aria-controls')}']")
    listbox.get_by_role("option").first.wait_for(timeout=30_000)
    texts = listbox.evaluate("(l) => [...l.querySelectorAll('[role=option]')].map(o => o.textContent)")
    page.keyboard.press("Escape")
    return texts


def test_names_read_as_typed_and_draw_nothing(page, hostile_studio) -> None:
    studio = hostile_studio
    own = urlsplit(studio.url).netloc
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    open_studio(page, studio)
    design = studio.session.design
    thruster_names = list(design.thruster_names)

    # The verdict strip (HTML): the design's name as its title.
    page.wait_for_selector(".auv-verdict", timeout=60_000)
    title = page.evaluate(
        "() => document.querySelector('.auv-verdict').parentElement.firstElementChild.textContent"
    )
    assert title == one_line(DESIGN_NAME)
    _no_foreign_elements(page, "verdict")

    page.get_by_role("tab", name="Thrusters").click()
    assert _options(page, "thruster") == thruster_names  # the pick list (plain text)
    _no_foreign_elements(page, "Thrusters")

    page.get_by_role("tab", name="Hull").click()
    _no_foreign_elements(page, "Hull")

    page.get_by_role("tab", name="Analysis").click()
    report = page.evaluate("() => [...document.querySelectorAll('pre')].map(p => p.textContent).join('\\n')")
    assert DESIGN_NAME in report
    for name in thruster_names:  # (component names are not shown, only carried: no element may come of them)
        assert name in report, name
    _no_foreign_elements(page, "Analysis")

    page.get_by_role("tab", name="Simulate").click()
    _no_foreign_elements(page, "Simulate")

    page.get_by_role("tab", name="Optimise").click()
    _no_foreign_elements(page, "Optimise")

    # Compare: the table's header cells are the names, one cell each; then the same in the wide window.
    page.get_by_role("tab", name="Compare").click()
    page.get_by_role("checkbox", name="include simulated rows").uncheck()
    page.get_by_role("checkbox", name=re.compile(r"^user.p<img")).check()
    page.get_by_role("button", name="Compare", exact=True).click()
    page.wait_for_function(
        "() => [...document.querySelectorAll('table')].some(t => t.textContent.includes('(open)'))",
        timeout=60_000,
    )
    expected = ["", f"{one_line(DESIGN_NAME)} (open)", one_line(PRESET_DESIGN_NAME)]
    assert _table_headers(page) == [expected]
    rows = page.evaluate(
        """() => [...document.querySelectorAll('table')].filter(t => t.textContent.includes('(open)'))
            .map(t => [...t.querySelectorAll('tbody tr')].map(r => r.querySelectorAll('td').length))[0]"""
    )
    assert rows and set(rows) == {3}  # every row has its label and one cell per design: no cell split
    _no_foreign_elements(page, "Compare")
    page.get_by_role("button", name="Open the table in a wide window").click()
    page.get_by_role("dialog").wait_for(timeout=30_000)
    page.wait_for_function(
        "() => [...document.querySelectorAll('[role=dialog] table')].some(t => t.textContent.includes('(open)'))",
        timeout=30_000,
    )
    assert _table_headers(page, "document.querySelector('[role=dialog]')") == [expected]
    _no_foreign_elements(page, "Compare, wide window")
    page.get_by_role("dialog").get_by_role("button", name="Close").click()

    # Files: the preset list holds the file's name as it is; opening it says so on one line.
    page.get_by_role("tab", name="Files").click()
    assert PRESET_LABEL in _options(page, "preset")
    assert f"→ {export_file_name(DESIGN_NAME, 'yaml')}" in page.inner_text("body")
    page.get_by_role("combobox", name="preset").click()
    page.get_by_role("option", name=re.compile(r"^user.p<img")).click()
    page.get_by_role("button", name="Open preset").click()
    said = f"opened preset {one_line(PRESET_LABEL)}"
    page.wait_for_function("(said) => document.body.innerText.includes(said)", arg=said, timeout=60_000)
    page.wait_for_function(
        "(name) => document.querySelector('.auv-verdict').parentElement.firstElementChild.textContent === name",
        arg=one_line(PRESET_DESIGN_NAME),
        timeout=60_000,
    )
    _no_foreign_elements(page, "Files")

    # An uploaded design's file name, in the status lines (Markdown) and the notification (plain text).
    with page.expect_file_chooser(timeout=30_000) as chooser:
        page.get_by_role("button", name="Upload design YAML").click()
    text = dumps(_design(DESIGN_NAME), base_dir=studio.presets_dir).encode()
    chooser.value.set_files({"name": UPLOAD_NAME, "mimeType": "application/x-yaml", "buffer": text})
    said = f"opened {UPLOAD_NAME}"
    page.wait_for_function(
        "(said) => document.body.innerText.split(said).length > 3", arg=said, timeout=60_000
    )  # the Files status, the verdict's status line and the notification
    _no_foreign_elements(page, "Files, upload")

    foreign = [
        url
        for url in requests
        if urlsplit(url).scheme not in ("data", "blob") and urlsplit(url).netloc != own
    ]
    assert foreign == [], f"requests to other hosts: {foreign}"
