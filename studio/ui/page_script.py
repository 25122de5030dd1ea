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
- for the same reason a keystroke in one box that comes right after a keystroke in another box (or a
  click) is held until viser's page has sent that one (``HOLD_MS``), then reaches the page as typed: filled
  box after box at machine speed, a box's number was otherwise replaced in flight by the next box's and
  never reached the studio (the nose exponent's "2" stayed the box's initial 0.2);
- a few style rules (``STYLE``): the panel's tabs are padded less and wrap, so all nine titles show whole in the
  440 px panel; a modal that holds a ``.auv-wide`` element (Compare's wide view) takes most of the window
  instead of viser's fixed ~440 px.

If a viser release stops rendering raw HTML this way, the studio still works; only these extras are gone
(a browser test checks the title and the keys).
"""

from __future__ import annotations

import html

__all__ = [
    "HOLD_MS",
    "PAGE_TITLE",
    "SETTLE_MS",
    "SHORTCUTS",
    "STYLE",
    "THROTTLE_MS",
    "WIDE_CLASS",
    "page_script_html",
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

#: viser 1.1.1's page sends a panel's GUI messages through one sender throttled to this (ms) that keeps only
#: the latest message of each window (``makeThrottledMessageSender`` in its client's WebsocketUtils.ts).
THROTTLE_MS = 50
#: How long after the last keystroke a click or an Enter waits (ms): the last keystroke goes out within
#: one throttle window.
SETTLE_MS = 130
#: How long after the last GUI message a keystroke in another box is held (ms): the message before it may
#: wait one window and go out at its end, which starts a second window (and a box's first keystroke in a
#: form sends a second message, the form's "dirty" mark, that would replace a number held back in that
#: window); after two windows the sender is idle and the keystroke goes out at once. Chrome runs timers in
#: the order they fall due, so the hold's timer, due after the throttle's, runs after it.
HOLD_MS = 2 * THROTTLE_MS + 10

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
  //
  // The same sender carries every box's text: a keystroke in box B right after one in box A (or right
  // after a click) replaced A's in flight, and A's number never reached the studio although the page
  // showed it. Such a keystroke is held here, before the page's own handlers see it (its text stays in
  // the box), until the sender has surely sent what came before (HOLD_MS after it); then it is handed
  // on as an 'input' event with the box's text as typed. Keystrokes in a held box coalesce into one
  // (its latest text), held boxes go out one after another in the order they were typed in, and a
  // click or an Enter waits until every held box has gone out.
  const SETTLE_MS = %(settle_ms)d;
  const HOLD_MS = %(hold_ms)d;
  let lastInput = -1e9;
  let replaying = false;
  let lastSource = null;  // the box of the last keystroke handed on, or null after a click or a submit
  let lastSentAt = -1e9;  // when the last GUI message (keystroke, click, submit) was handed on
  const held = new Map();  // held box -> its text as typed, in the order the boxes were typed in
  let holdTimer = null;
  let releasing = false;
  const typedBox = (t) => !!t && !t.readOnly && !t.hasAttribute('aria-haspopup') && (t.tagName === 'TEXTAREA'
    || (t.tagName === 'INPUT' && !['checkbox', 'radio', 'button', 'submit', 'reset', 'file', 'range', 'color', 'hidden'].includes(t.type)));
  const sent = (source) => { lastSource = source; lastSentAt = performance.now(); };
  const release = () => {
    holdTimer = null;
    const wait = HOLD_MS - (performance.now() - lastSentAt);
    if (wait > 0) { holdTimer = setTimeout(release, wait + 1); return; }
    const [box, text] = held.entries().next().value;
    held.delete(box);
    if (box.isConnected) {
      // The page may have redrawn the box with its old text meanwhile: put the typed text back with the
      // element's own setter, which React's change tracking does not see, so React takes it as typed.
      if (box.value !== text) Object.getOwnPropertyDescriptor(Object.getPrototypeOf(box), 'value').set.call(box, text);
      releasing = true;
      try { box.dispatchEvent(new Event('input', {bubbles: true})); } finally { releasing = false; }
    }
    if (held.size && holdTimer === null) holdTimer = setTimeout(release, HOLD_MS + 1);
  };
  document.addEventListener('input', (e) => {
    const t = e.target;
    if (!typedBox(t)) { lastInput = performance.now(); sent(null); return; }
    if (!releasing && (held.has(t) || held.size || (t !== lastSource && performance.now() - lastSentAt < HOLD_MS))) {
      e.stopImmediatePropagation();
      held.set(t, t.value);  // a box held already keeps its place in the queue
      if (holdTimer === null) holdTimer = setTimeout(release, HOLD_MS - (performance.now() - lastSentAt) + 1);
      return;
    }
    lastInput = performance.now();
    sent(t);
  }, true);
  // Leaving a held box fires 'change', which React would take as the keystroke: the held one goes out instead.
  document.addEventListener('change', (e) => { if (held.has(e.target)) e.stopImmediatePropagation(); }, true);
  const afterTyping = (e, replay) => {
    if (replaying) return false;
    const wait = SETTLE_MS - (performance.now() - lastInput);
    if (wait <= 0 && !held.size) return false;
    e.preventDefault();
    e.stopImmediatePropagation();
    const attempt = () => {
      const left = SETTLE_MS - (performance.now() - lastInput);
      if (left > 0 || held.size) { setTimeout(attempt, Math.max(left, 10)); return; }
      replaying = true;
      try { replay(); } finally { replaying = false; }
    };
    setTimeout(attempt, Math.max(wait, 10));
    return true;
  };
  document.addEventListener('click', (e) => {
    const b = e.target && e.target.closest ? e.target.closest('button') : null;
    if (b && afterTyping(e, () => b.click())) return;
    sent(null);  // a click may send a GUI message (a button, a dropdown's option, a checkbox)
  }, true);
  document.addEventListener('keydown', (e) => {
    const t = e.target;
    if (e.key !== 'Enter' || !t || t.tagName !== 'INPUT') return;
    const form = t.form || t.closest('form');
    if (form) afterTyping(e, () => form.requestSubmit());
  }, true);
  document.addEventListener('submit', () => sent(null), true);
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
        "hold_ms": HOLD_MS,
    }
    # An image that cannot load runs its onerror handler: the one place raw HTML here may run script.
    return f'<img alt="" style="display:none" src="data:image/gif;base64,AA==" onerror="{html.escape(code, quote=True)}">'
