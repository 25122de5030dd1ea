"""What the browser tests, the UI benchmark and the screenshot tool ask of the studio's page, in one place.

JavaScript snippets for ``page.evaluate`` / ``page.wait_for_function`` (viser's client exposes its three.js
objects as ``window.__viserMutable``) and the few steps every one of them takes: close the software-GL
toast, pick a thruster, wait until its gizmo has been drawn.
"""

from __future__ import annotations

__all__ = ["FRAMES", "HAS_NODE", "PROJECT", "SHOWS", "close_toast", "pick_thruster", "press_and_move"]

# Screen position (CSS px) of a point given in the frame of scene node `name`.
PROJECT = """([name, local]) => {
  const obj = window.__viserMutable.nodeRefFromName[name];
  const cam = window.__viserMutable.camera;
  const v = obj.localToWorld(new obj.position.constructor(local[0], local[1], local[2]));
  v.project(cam);
  const canvas = [...document.querySelectorAll('canvas')].reduce((a, c) => (c.clientWidth * c.clientHeight > a.clientWidth * a.clientHeight ? c : a));
  const r = canvas.getBoundingClientRect();
  return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
}"""
HAS_NODE = "(name) => !!(window.__viserMutable && window.__viserMutable.nodeRefFromName[name])"
SHOWS = "(text) => document.body.innerText.includes(text)"
# Resolves after n animation frames: the scene has been drawn (and its pointer targets laid out) since.
FRAMES = "(n) => new Promise((done) => { const step = (k) => (k ? requestAnimationFrame(() => step(k - 1)) : done(true)); step(n); })"


def close_toast(page) -> None:
    """Close viser's "Software WebGL rendering detected" toast if it is shown."""
    toast = page.locator("#webgl-software-rendering button")
    if toast.count():
        toast.first.click()


def pick_thruster(page, name: str, *, wait_for_gizmo: bool = False) -> str:
    """Pick thruster ``name`` in the Thrusters tab, as a designer does; return its gizmo's node name.

    With ``wait_for_gizmo``, return only once the gizmo exists in the page and has been drawn."""
    page.get_by_role("tab", name="Thrusters").click()
    page.get_by_role("combobox", name="thruster").click()
    page.get_by_role("option", name=name, exact=True).click()
    gizmo = f"/vehicle/drag/{name}"
    if wait_for_gizmo:
        page.wait_for_function(HAS_NODE, arg=gizmo, timeout=60_000)
        page.evaluate(FRAMES, 3)
    return gizmo


def press_and_move(page, gizmo: str, grab_m, to_m) -> None:
    """Press the mouse on scene node ``gizmo`` at ``grab_m`` (its frame) and move the pointer to ``to_m`` in
    ten steps, the button held: a designer's drag, not yet let go."""
    page.wait_for_function(HAS_NODE, arg=gizmo, timeout=60_000)
    page.evaluate(FRAMES, 3)  # drawn where it is now, so the pointer can find its arrow
    start = page.evaluate(PROJECT, [gizmo, grab_m])
    end = page.evaluate(PROJECT, [gizmo, to_m])
    page.mouse.move(*start)
    page.evaluate(FRAMES, 2)  # the hover picked the arrow
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(start[0] + (end[0] - start[0]) * k / 10, start[1] + (end[1] - start[1]) * k / 10)
    page.evaluate(FRAMES, 2)
