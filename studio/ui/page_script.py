"""A small script for the studio's page: its title, keyboard shortcuts, and no false "uploaded" toast.

viser 1.1.1 offers no page title, no key events and no way to drop the green "File uploaded
successfully." toast its upload button shows as soon as the bytes arrive — also beside a file the
studio then refuses. Its HTML element renders raw HTML (``dangerouslySetInnerHTML``), in which an
``<img>``'s ``onerror`` runs, so the studio installs this script through one (once per page):

- the page title becomes "AUV Studio";
- Ctrl+Z undo, Ctrl+Shift+Z and Ctrl+Y redo, Delete deletes the selected thruster, F fits the view, Esc
  deselects — each by pressing the studio's own button of that name (so a key does exactly what the
  button does), and never while the designer types in a field;
- viser's transport-level "uploaded successfully" toast is hidden; the studio's own notification says
  whether the file was used (green) or refused and why (red);
- a click or an Enter right after typing waits until the last keystroke has reached the studio
  (``SETTLE_MS``): viser's page keeps only the latest of the GUI messages it throttles, so a quick Apply
  could otherwise apply the number as it stood one keystroke earlier;
- a few style rules (``STYLE``): the panel's tabs are padded less and wrap, so all nine titles show whole in the
  440 px panel; a modal that holds a ``.auv-wide`` element (Compare's wide view) takes most of the window
  instead of viser's fixed ~440 px.

If a viser release stops rendering raw HTML this way, the studio still works; only these extras are gone
(a browser test checks the title and the keys).

That script arrives over the websocket, after the page has made its WebGL context. What must be decided
before — the context's attributes — goes in ``BOOT_SCRIPT``, which the studio's server puts at the top of
the page's HTML (``with_boot_script``, called on each response by ``origin_guard``): on a software renderer
(SwiftShader, llvmpipe: viser's own test for its "Software WebGL rendering detected" notice) the canvas is
made without multisampling. viser 1.1.1 has no setting for it (its ``<Canvas>`` passes only
``preserveDrawingBuffer`` and ``reversedDepthBuffer``, so three.js asks for ``antialias: true``: 4 samples).
On SwiftShader, at 1280x800, the studio's frame cost 100 ms of browser CPU with them and 73 without (least
of three alternating rounds at load ~13; medians 113 and 76), and an empty viser scene 33 and 23; edges of
meshes show steps of a pixel, lines and labels (drawn antialiased by their own shaders) do not change. With
a GPU nothing changes.
"""

from __future__ import annotations

import gzip
import html

__all__ = [
    "BOOT_SCRIPT",
    "PAGE_TITLE",
    "SETTLE_MS",
    "SHORTCUTS",
    "STYLE",
    "WIDE_CLASS",
    "page_script_html",
    "with_boot_script",
]

PAGE_TITLE = "AUV Studio"
#: Key → the label of the button it presses.
SHORTCUTS = {
    "ctrl+z": "Undo",
    "ctrl+shift+z": "Redo",
    "ctrl+y": "Redo",
    "delete": "Delete thruster",
    "f": "Fit view",
    "escape": "Deselect",
}

#: How long after the last keystroke a click or an Enter waits (ms): viser's page sends GUI messages through
#: one sender throttled to 50 ms that keeps only the latest, so the last keystroke goes out within 50 ms.
SETTLE_MS = 130

#: The class that widens the modal it is in.
WIDE_CLASS = "auv-wide"
STYLE = (
    "[role=tablist] { flex-wrap: wrap !important; }"
    " [role=tablist] > [role=tab] { padding-left: 7px !important; padding-right: 7px !important;"
    " flex: 0 0 auto !important; }"
    f" .mantine-Modal-content:has(.{WIDE_CLASS}) {{ flex: 0 0 min(94vw, 1500px) !important;"
    " max-width: 94vw !important; }"
    f" .mantine-Modal-content:has(.{WIDE_CLASS}) table {{ display: block; overflow-x: auto; }}"
)

_SCRIPT = """
(function () {
  if (window.__auvStudio) return;
  window.__auvStudio = true;
  const title = %(title)s;
  const style = document.createElement('style');
  style.textContent = %(style)s;
  document.head.appendChild(style);
  const keep = () => { if (document.title !== title) document.title = title; };
  keep();
  new MutationObserver(keep).observe(document.querySelector('title') || document.head, {childList: true, subtree: true, characterData: true});
  const press = (label) => {
    const button = [...document.querySelectorAll('button')].find(b => b.textContent.trim() === label && !b.disabled);
    if (button) { button.click(); return true; }
    return false;
  };
  const keys = %(keys)s;
  document.addEventListener('keydown', (e) => {
    const t = e.target;
    if (t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.isContentEditable)) return;
    const name = (e.ctrlKey || e.metaKey ? 'ctrl+' : '') + (e.shiftKey && (e.ctrlKey || e.metaKey) ? 'shift+' : '') + e.key.toLowerCase();
    const label = keys[name];
    if (label && press(label)) { e.preventDefault(); e.stopPropagation(); }
  }, true);
  // viser 1.1.1 sends every GUI message (a box's text, a click, a form's submit) through one throttled
  // sender that keeps only the latest message in each 50 ms: typing "-0.11" and pressing Enter or Apply
  // at once could send the submit in place of the last keystroke, and the server then read "-0" as 0
  // (or "1e" for "1e-3"). A click or an Enter this soon after typing waits until the last keystroke has
  // gone out (SETTLE_MS), then happens as it would have.
  const SETTLE_MS = %(settle_ms)d;
  let lastInput = -1e9;
  let replaying = false;
  document.addEventListener('input', () => { lastInput = performance.now(); }, true);
  const afterTyping = (e, replay) => {
    const wait = SETTLE_MS - (performance.now() - lastInput);
    if (replaying || wait <= 0) return;
    e.preventDefault();
    e.stopImmediatePropagation();
    setTimeout(() => { replaying = true; try { replay(); } finally { replaying = false; } }, wait);
  };
  document.addEventListener('click', (e) => {
    const b = e.target && e.target.closest ? e.target.closest('button') : null;
    if (b) afterTyping(e, () => b.click());
  }, true);
  document.addEventListener('keydown', (e) => {
    const t = e.target;
    if (e.key !== 'Enter' || !t || t.tagName !== 'INPUT') return;
    const form = t.form || t.closest('form');
    if (form) afterTyping(e, () => form.requestSubmit());
  }, true);
  const hideFalseToasts = () => {
    for (const el of document.querySelectorAll('.mantine-Notification-root, [class*="Notification-root"]')) {
      if (el.textContent.includes('File uploaded successfully.')) el.style.display = 'none';
    }
  };
  new MutationObserver(hideFalseToasts).observe(document.body, {childList: true, subtree: true, characterData: true});
})();
"""


def page_script_html() -> str:
    """Return the HTML element that installs the page script (see module doc)."""
    import json

    code = _SCRIPT % {
        "title": json.dumps(PAGE_TITLE),
        "keys": json.dumps(SHORTCUTS),
        "style": json.dumps(STYLE),
        "settle_ms": SETTLE_MS,
    }
    # An image that cannot load runs its onerror handler: the one place raw HTML here may run script.
    return f'<img alt="" style="display:none" src="data:image/gif;base64,AA==" onerror="{html.escape(code, quote=True)}">'


#: Runs before the page's own scripts (see module doc): a WebGL context made on a software renderer gets no
#: multisampling. The renderer is read once, from a throwaway context.
BOOT_SCRIPT = """(() => {
  const make = HTMLCanvasElement.prototype.getContext;
  let software = null;
  const isSoftware = () => {
    if (software !== null) return software;
    software = false;
    try {
      const gl = make.call(document.createElement('canvas'), 'webgl2') || make.call(document.createElement('canvas'), 'webgl');
      const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
      const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)).toLowerCase() : '';
      software = name.includes('swiftshader') || name.includes('llvmpipe') || name.includes('software');
      const lose = gl && gl.getExtension('WEBGL_lose_context');
      if (lose) lose.loseContext();
    } catch (e) { software = false; }
    return software;
  };
  HTMLCanvasElement.prototype.getContext = function (type, attributes) {
    if ((type === 'webgl2' || type === 'webgl') && isSoftware())
      attributes = Object.assign({}, attributes || {}, {antialias: false});
    return make.call(this, type, attributes);
  };
  window.__auvSoftwareGl = isSoftware;
})();"""

_HEAD = b"<head>"
#: viser serves the same bytes for every page (its own cache): each is rewritten once (``with_boot_script``).
_REWRITTEN: dict[tuple[bytes, bool], bytes] = {}


def with_boot_script(response: object) -> object:
    """Put ``BOOT_SCRIPT`` first in the head of an HTML page viser's server answers with (a websockets
    ``Response``); any other response is returned as it is."""
    headers = getattr(response, "headers", None)
    body = getattr(response, "body", None)
    if headers is None or not isinstance(body, bytes) or getattr(response, "status_code", None) != 200:
        return response
    if not str(headers.get("Content-Type", "")).startswith("text/html"):
        return response
    gzipped = headers.get("Content-Encoding", "identity") == "gzip"
    key = (body, gzipped)
    if key not in _REWRITTEN:
        _REWRITTEN[key] = _with_boot_script(body, gzipped=gzipped)
    new = _REWRITTEN[key]
    if "Content-Length" in headers:  # viser 1.1.1 always sets it; websockets raises on a missing one
        del headers["Content-Length"]
    headers["Content-Length"] = str(len(new))
    response.body = new  # type: ignore[attr-defined]
    return response


def _with_boot_script(body: bytes, *, gzipped: bool) -> bytes:
    """The page's HTML ``body`` (gzip-compressed when ``gzipped``) with ``BOOT_SCRIPT`` first in its head; a
    body without a head, or with the script already, unchanged."""
    text = gzip.decompress(body) if gzipped else body
    tag = b"<script>" + BOOT_SCRIPT.encode() + b"</script>"
    at = text.find(_HEAD)
    if at < 0 or tag in text:
        return body
    text = text[: at + len(_HEAD)] + tag + text[at + len(_HEAD) :]
    return gzip.compress(text) if gzipped else text
