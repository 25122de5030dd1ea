"""The studio's view in a real browser (issue 22, items 3, 4, 5 and 10): the camera keeps the running vehicle
at its framed size in every drive mode, after Reset and after a step; a new hull, the envelopes and Fit are
framed; a thruster a slimmer hull leaves hanging is offered the re-seat; and the small things — Compare's
width, the Files list, the tab bar, the scene's labels — look right at the sizes designers use.

"Framed" is measured from the page: the hull's bounding box, projected through the page's own camera
(``window.__viserMutable.camera``), lies inside the canvas and spans a band of its size. Screenshots go to
the folder the test prints (pytest's ``tmp_path``).
"""

from __future__ import annotations

import numpy as np
import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

from studio.ui.tab_camera import camera_report

from .conftest import open_studio
from .page_js import FRAMES, HAS_NODE, PROJECT, SHOWS, close_toast

#: The projected box of the named nodes' meshes (CSS px), the scene canvas, and whether any corner is
#: behind the camera.
BOX = """(names) => {
  const m = window.__viserMutable;
  const canvas = [...document.querySelectorAll('canvas')].reduce((a, c) => (c.clientWidth * c.clientHeight > a.clientWidth * a.clientHeight ? c : a));
  const r = canvas.getBoundingClientRect();
  const cam = m.camera;
  cam.updateMatrixWorld();
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity, behind = false, any = false;
  for (const name of names) {
    const root = m.nodeRefFromName[name];
    if (!root) continue;
    root.updateWorldMatrix(true, true);
    const V = root.position.constructor;
    root.traverse((o) => {
      if (!o.geometry || !o.visible) return;
      o.geometry.computeBoundingBox();
      const b = o.geometry.boundingBox;
      for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y]) for (const z of [b.min.z, b.max.z]) {
        const p = new V(x, y, z).applyMatrix4(o.matrixWorld);
        const toward = p.clone().sub(cam.position);
        const ahead = toward.dot(cam.getWorldDirection(new V())) > 0;
        if (!ahead) behind = true;
        p.project(cam);
        const sx = r.left + (p.x + 1) / 2 * r.width, sy = r.top + (1 - p.y) / 2 * r.height;
        x0 = Math.min(x0, sx); x1 = Math.max(x1, sx); y0 = Math.min(y0, sy); y1 = Math.max(y1, sy); any = true;
      }
    });
  }
  return {any, behind, x0, y0, x1, y1, left: r.left, top: r.top, width: r.width, height: r.height};
}"""

#: A framed vehicle: its projected box inside the canvas and its larger side at least this share of the
#: canvas's smaller side (the framing fills about 60-90 %).
FRAMED_AT_LEAST = 0.3


def framing(page, names=("/vehicle/hull",)) -> dict:
    """The projected box of ``names`` and how it sits in the canvas."""
    return _placed(page.evaluate(BOX, list(names)), names)


def _placed(box: dict, names) -> dict:
    """How the projected ``box`` of ``names`` sits in the canvas."""
    assert box["any"], f"none of {names} is in the page"
    inside = (
        not box["behind"]
        and box["x0"] >= box["left"] - 1
        and box["y0"] >= box["top"] - 1
        and box["x1"] <= box["left"] + box["width"] + 1
        and box["y1"] <= box["top"] + box["height"] + 1
    )
    share = max(box["x1"] - box["x0"], box["y1"] - box["y0"]) / min(box["width"], box["height"])
    return {"inside": inside, "share": share, **box}


def is_framed(f: dict) -> bool:
    return bool(f["inside"]) and FRAMED_AT_LEAST <= f["share"] <= 1.0


def described(f: dict) -> str:
    """The framing in words, for a failure message."""
    return (
        f"box x {f['x0']:.0f}-{f['x1']:.0f}, y {f['y0']:.0f}-{f['y1']:.0f} px in a canvas {f['width']:.0f}x"
        f"{f['height']:.0f} at ({f['left']:.0f}, {f['top']:.0f}); {f['share']:.0%} of its smaller side"
        + ("; partly behind the camera" if f["behind"] else "")
    )


def wait_framed(page, names=("/vehicle/hull",), *, frames: int = 300) -> dict:
    """Wait (in drawn frames) until ``names`` are framed; return the last framing seen."""
    f = framing(page, names)
    for _ in range(frames):
        if is_framed(f):
            break
        page.evaluate(FRAMES, 1)
        f = framing(page, names)
    return f


def _ready(page, studio, size=(1024, 700)) -> None:
    page.set_viewport_size({"width": size[0], "height": size[1]})
    open_studio(page, studio)
    page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
    page.evaluate(FRAMES, 3)
    close_toast(page)


VEHICLE_AT = "() => { const o = window.__viserMutable.nodeRefFromName['/vehicle']; return [o.position.x, o.position.y, o.position.z]; }"

#: The page's camera in the studio's world (NED, m): where it is and the point it looks at (viser's root
#: node carries the up-direction rotation from the world to three.js's).
PAGE_CAMERA = """() => {
  const m = window.__viserMutable;
  const root = m.nodeRefFromName[''];
  root.updateWorldMatrix(true, false);
  const toWorld = root.matrixWorld.clone().invert();
  const V = root.position.constructor;
  const p = m.camera.position.clone().applyMatrix4(toWorld);
  const t = m.cameraControl.getTarget(new V()).applyMatrix4(toWorld);
  return [[p.x, p.y, p.z], [t.x, t.y, t.z]];
}"""
#: Where the page's camera looks, less where the vehicle is (NED, m).
LOOK_FROM_VEHICLE = f"""() => {{
  const [, t] = ({PAGE_CAMERA})();
  const o = window.__viserMutable.nodeRefFromName['/vehicle'].position;
  return [t[0] - o.x, t[1] - o.y, t[2] - o.z];
}}"""
#: The projected box (``BOX``) once the page's camera has caught up with the vehicle's pose (null before).
CAUGHT_UP_BOX = f"""([names, looked, tol]) => {{
  const d = ({LOOK_FROM_VEHICLE})();
  if (Math.hypot(d[0] - looked[0], d[1] - looked[1], d[2] - looked[2]) > tol) return null;
  return ({BOX})(names);
}}"""
#: The camera has caught up with the vehicle when it looks within this much (m) of where it looked at rest:
#: the follow does not send a move under 1 cm.
CAUGHT_UP_M = 0.015


def _run_until(page, done, *, looked: list, samples: list, limit: int = 2000) -> None:
    """Sample the framing while the vehicle runs, until ``done(position)``; ``looked`` is where the camera
    looked from the vehicle at rest (``LOOK_FROM_VEHICLE``).

    Each sample is taken once the page has the camera for the vehicle's pose: the page gets the pose (shared
    by every tab) and each tab's camera as two messages, a millisecond or so apart, and in between it holds
    the vehicle one frame's motion (5 cm at the 15 N surge's 1.4 m/s) ahead of its camera. viser 1.1.1
    sends what all tabs share and what one tab gets on separate streams, so no message carries both."""
    names = ["/vehicle/hull"]
    for _ in range(limit):
        page.evaluate(FRAMES, 5)
        try:
            box = page.wait_for_function(CAUGHT_UP_BOX, arg=[names, looked, CAUGHT_UP_M], timeout=30_000)
        except PlaywrightTimeoutError:
            raise AssertionError(
                f"the camera never caught up with the vehicle: it looks {page.evaluate(LOOK_FROM_VEHICLE)}"
                f" from it, {looked} at rest"
            ) from None
        samples.append(_placed(box.json_value(), names))
        if done(np.array(page.evaluate(VEHICLE_AT))):
            return
    raise AssertionError("the vehicle never got there")


def test_the_camera_keeps_the_vehicle_framed_after_a_step_a_reset_and_in_every_drive_mode(
    page, fresh
) -> None:
    from studio.ui.panels.simulate import DRIVES

    _ready(page, fresh)
    start = wait_framed(page)
    looked = page.evaluate(LOOK_FROM_VEHICLE)
    page.get_by_role("tab", name="Simulate").click()
    # Heave step, then Pause and Reset (issue 22 item 3's recipe).
    page.get_by_role("combobox", name="step manoeuvre").click()
    page.get_by_role("option", name="heave", exact=True).click()
    page.get_by_role("button", name="Step (1 m / 20° / 45° from here)").click()
    samples: list[dict] = []
    _run_until(page, lambda p: p[2] > 0.3, looked=looked, samples=samples)
    page.get_by_role("button", name="Pause").click()
    page.get_by_role("button", name="Reset").click()
    page.wait_for_function(
        "() => window.__viserMutable.nodeRefFromName['/vehicle'].position.length() < 1e-6", timeout=30_000
    )
    page.wait_for_function(SHOWS, arg="reset to the design pose", timeout=30_000)
    page.evaluate(FRAMES, 6)
    after_reset = framing(page)
    # A pose target of (1, 0, 0.5), then Play.
    fresh.sim_set(drive="pose target", target_pos=[1.0, 0.0, 0.5])
    page.get_by_role("button", name="Play").click()
    _run_until(page, lambda p: np.linalg.norm(p - [1.0, 0.0, 0.5]) < 0.4, looked=looked, samples=samples)
    page.get_by_role("button", name="Pause").click()
    # A 15 N surge run, attitude held.
    fresh.sim_set(drive=DRIVES[0], wrench=[15.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    page.get_by_role("button", name="Play").click()
    _run_until(page, lambda p: p[0] > 2.0, looked=looked, samples=samples)
    page.get_by_role("button", name="Pause").click()
    lost = [s for s in samples if not is_framed(s)]
    assert is_framed(after_reset), described(after_reset)
    assert is_framed(start), described(start)
    assert not lost, (
        f"{len(lost)} of {len(samples)} frames lost the vehicle, e.g. {described(lost[len(lost) // 2])}"
        f" (frames {[samples.index(s) for s in lost]})"
    )


def _page_view_settled(page, tab, *, rounds: int = 200) -> np.ndarray:
    """The page's camera offset from its look-at point (m, NED) once it holds still over three looks five
    frames apart and the studio has had the page's report of it (so has framed it if it was going to)."""
    seen: list[np.ndarray] = []
    for _ in range(rounds):
        page.evaluate(FRAMES, 5)
        position, look = (np.array(v) for v in page.evaluate(PAGE_CAMERA))
        report = camera_report(tab.client.camera)
        reported = (
            report is not None
            and np.linalg.norm(report.position - position) < 1e-4
            and np.linalg.norm(report.look_at - look) < 1e-4
        )
        seen.append(position - look)
        if reported and len(seen) >= 3 and np.allclose(seen[-1], seen[-3], atol=1e-6):
            return seen[-1]
    raise AssertionError(f"the page's camera never held still: last offsets {seen[-3:]}")


def test_a_long_fast_run_keeps_the_distance_the_camera_framed_the_vehicle_at(page, fresh) -> None:
    """The follow keeps the tab's view offset: 5 m at 15 N (some 200 camera moves while the page reports its
    camera back) ends with the camera as far from the vehicle as it started. The page's own reports pair the
    controls' new look-at point with the camera's position as last drawn; a follow that took its offset from
    such a report shortened that distance a little at a time (0.63 to 0.50 m), until the vehicle filled the
    canvas and ran off its edge (CI)."""
    from studio.ui.panels.simulate import DRIVES

    _ready(page, fresh)
    wait_framed(page)
    tab = next(iter(fresh.tabs.values()))
    page.get_by_role("tab", name="Simulate").click()
    start = float(np.linalg.norm(_page_view_settled(page, tab)))
    looked = page.evaluate(LOOK_FROM_VEHICLE)
    fresh.sim_set(drive=DRIVES[0], wrench=[15.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    page.get_by_role("button", name="Play").click()
    samples: list[dict] = []
    _run_until(page, lambda p: p[0] > 5.0, looked=looked, samples=samples)
    page.get_by_role("button", name="Pause").click()
    end = float(np.linalg.norm(_page_view_settled(page, tab)))
    assert abs(end - start) < 1e-3, f"the camera started {start:.4f} m from the vehicle and ended {end:.4f} m"
    lost = [s for s in samples if not is_framed(s)]
    assert not lost, f"{len(lost)} of {len(samples)} frames lost the vehicle, e.g. {described(lost[0])}"


#: Fresh tabs the first view is checked on: the page's first camera report raced the studio's initial view,
#: and about one tab in five lost.
FRESH_TABS = 8


def test_every_fresh_tab_frames_the_vehicle_from_above_and_alike(browser, studio) -> None:
    """A new tab opens on the studio's iso view framed for its canvas: from above and in front (NED: the
    camera higher than the point it looks at), the same in every tab of one size. One in five opened from
    below: the view framed for the canvas kept the direction of the page's first camera report, which could
    still be viser's default camera, (3, 3, 3) looking at the origin, under the vehicle; and a tab built
    after its page's first report kept the initial view framed for another canvas."""
    from .conftest import newest_tab

    tabs = []
    for n in range(FRESH_TABS):
        context = browser.new_context(viewport={"width": 1024, "height": 700})
        try:
            page = context.new_page()
            known = tuple(studio.tabs.values())
            open_studio(page, studio)
            page.wait_for_function(HAS_NODE, arg="/vehicle/hull", timeout=60_000)
            tabs.append((n, _page_view_settled(page, newest_tab(studio, known))))
        finally:
            context.close()
    below = [(n, np.round(d, 3)) for n, d in tabs if d[2] >= 0.0]
    assert not below, (
        f"{len(below)} of {len(tabs)} fresh tabs looked from below (tab, camera - look-at): {below}"
    )
    unlike = [(n, np.round(d, 4)) for n, d in tabs if np.linalg.norm(d - tabs[0][1]) > 1e-3]
    assert not unlike, f"fresh tabs framed unlike the first's {np.round(tabs[0][1], 4)}: {unlike}"


def _torpedo(tmp_path, length_m: float = 0.8, radius_m: float = 0.08):
    """A torpedo hull, 0.8 m long and 160 mm across: slimmer than the default oval (250 × 200 mm)."""
    import trimesh

    body = trimesh.creation.capsule(height=length_m - 2 * radius_m, radius=radius_m)
    body.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)))
    path = tmp_path / "torpedo.stl"
    path.write_bytes(body.export(file_type="stl"))
    return path


ENVELOPES = ("/vehicle/hull", "/envelopes/force/hull", "/envelopes/torque/hull")


def test_a_slimmer_hull_offers_the_re_seat_and_new_things_are_framed(page, fresh, tmp_path) -> None:
    _ready(page, fresh)
    page.get_by_role("tab", name="Files").click()
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Upload hull mesh (STL/OBJ/GLB/PLY in metres, or STEP)").click()
    chooser.value.set_files(str(_torpedo(tmp_path)))
    # The horizontal thrusters would hang 70 mm off the torpedo (their ducts reach 38 mm, a bracket 19 mm
    # more): the studio offers the re-seat instead of taking the hull silently.
    page.wait_for_function(SHOWS, arg="would swallow or strand thrusters", timeout=60_000)
    assert "h-front-starboard 70 mm off it" in page.inner_text("body")
    assert fresh.session.design.hull.shape != "mesh"
    page.get_by_role("button", name="Re-seat them and use this hull").click()
    page.wait_for_function(SHOWS, arg="re-seated", timeout=60_000)
    assert fresh.session.design.hull.shape == "mesh"
    page.wait_for_function(
        "() => { const o = window.__viserMutable.nodeRefFromName['/vehicle/hull']; if (!o) return false;"
        " let n = 0; o.traverse((c) => { if (c.geometry) { c.geometry.computeBoundingBox();"
        " n = Math.max(n, c.geometry.boundingBox.max.x - c.geometry.boundingBox.min.x); } }); return n > 0.75; }",
        timeout=60_000,
    )
    hull = wait_framed(page)
    assert is_framed(hull), "the torpedo: " + described(hull)
    # The envelopes, beside the vehicle, are framed with it.
    page.get_by_role("tab", name="Hull").click()
    page.get_by_role("checkbox", name="draw force and torque envelopes").check()
    page.wait_for_function(HAS_NODE, arg="/envelopes/torque/hull", timeout=60_000)
    both = wait_framed(page, ENVELOPES)
    assert is_framed(both), "the envelopes: " + described(both)
    # Zoomed far out and off to one side, Fit frames them again.
    tab = next(iter(fresh.tabs.values()))
    with tab.client.atomic():
        tab.client.camera.position = (20.0, 30.0, -5.0)
        tab.client.camera.look_at = (5.0, 5.0, 0.0)
    page.wait_for_function("() => window.__viserMutable.camera.position.length() > 20", timeout=30_000)
    assert not is_framed(framing(page, ENVELOPES))
    page.get_by_role("button", name="Fit view").click()
    fitted = wait_framed(page, ENVELOPES)
    assert is_framed(fitted), "after Fit: " + described(fitted)


CANVAS_PX = "() => [window.__viserMutable.canvas.width, window.__viserMutable.canvas.height]"
CAMERA_FAR = "() => window.__viserMutable.camera.position.length() > 20"


def _set_pixel_ratio(page, label: str) -> None:
    """Draw the canvas at device pixel ratio ``label`` through viser's own Configuration → Dev Settings (its
    adaptive DPR, lowering the ratio while frames are slow, sets the same renderer's ratio)."""
    page.locator("svg.tabler-icon-adjustments").first.click()
    page.get_by_role("checkbox", name="Dev Settings").check()
    option = page.get_by_role("option", name=label, exact=True)
    for _ in range(
        3
    ):  # a click on the list while the page re-renders it can close it again: open it till it shows
        page.get_by_label("Device Pixel Ratio").first.click()
        try:
            option.wait_for(state="visible", timeout=10_000)
            break
        except PlaywrightTimeoutError:
            continue
    option.click()
    page.locator("svg.tabler-icon-arrow-back").first.click()  # back to the studio's panel


def test_a_new_pixel_ratio_keeps_the_designers_view_and_a_new_shape_is_framed(page, fresh) -> None:
    """The canvas's pixel size changes without its shape when viser draws it at another pixel ratio: lower
    while frames are slow (its adaptive DPR, on a loaded CI machine), higher on a HiDPI screen. The page
    says so with its next camera report, and the studio took every new pixel size for a canvas of a new
    shape and framed the vehicle again: the designer's zoomed-out view jumped back (CI failed the test above
    so: the DPR had dropped, and its zoom-out was framed at once). A canvas of a new shape is framed.

    It failed before the fix: the zoomed-out view was framed again."""
    from tests.viser_client import wait_for

    _ready(page, fresh)
    assert is_framed(wait_framed(page))
    tab = next(iter(fresh.tabs.values()))
    gizmo = f"/vehicle/drag/{tab.selected}"
    page.wait_for_function(HAS_NODE, arg=gizmo, timeout=60_000)
    width, height = page.evaluate(CANVAS_PX)
    _set_pixel_ratio(page, "1.5")
    page.wait_for_function(f"() => ({CANVAS_PX})()[0] > {1.4 * width}", timeout=30_000)
    sharper = page.evaluate(CANVAS_PX)
    assert abs(sharper[0] / sharper[1] - width / height) < 0.01, (sharper, width, height)
    # The designer's view, far out and off to one side (as the test above sets it): the page reports it at
    # the canvas's new pixel size.
    with tab.client.atomic():
        tab.client.camera.position = (20.0, 30.0, -5.0)
        tab.client.camera.look_at = (5.0, 5.0, 0.0)
    page.wait_for_function(CAMERA_FAR, timeout=30_000)
    assert wait_for(lambda: tab.client.camera.image_width == sharper[0], timeout_s=30.0), "no camera report"
    # A click made after that report is answered after the studio's answer to it (viser starts callbacks
    # in the order their messages came): once Deselect's effect is on the page, so is any re-framing.
    page.get_by_role("button", name="Deselect").click()
    page.wait_for_function(f"() => !({HAS_NODE})({gizmo!r})", timeout=30_000)
    page.evaluate(FRAMES, 3)
    kept = framing(page)
    assert page.evaluate(CAMERA_FAR) and not is_framed(kept), "the view was framed again: " + described(kept)
    # A canvas of another shape (a wider window) is framed for it.
    page.set_viewport_size({"width": 1400, "height": 700})
    reframed = wait_framed(page)
    assert is_framed(reframed), "the wider canvas: " + described(reframed)


#: The rectangle (CSS px) of the floating verdict window: the nearest ancestor of its tab as wide as it.
VERDICT_RECT = """() => {
  const tab = [...document.querySelectorAll('[role=tab]')].find(t => t.textContent.trim() === 'Verdict');
  let e = tab;
  while (e && e.getBoundingClientRect().width < 390) e = e.parentElement;
  const r = e.getBoundingClientRect();
  return [r.left, r.top, r.right, r.bottom];
}"""
#: Each scene label's text, screen scale and anchor, as the page holds them.
LABEL_PROPS = """(names) => {
  const st = window.__viserSceneTree.getState();
  return names.map((n) => { const p = st[n].message.props; return [p.text, p.font_screen_scale, p.anchor]; });
}"""
#: viser draws a screen-size label's text at 12 CSS px per unit of scale, on a padded box about this much
#: wider per character and taller than the em.
LABEL_EM_PX = 12.0
CHAR_EM, PAD_EM, HEIGHT_EM = 0.62, 0.6, 1.5


def _label_box(at, text: str, scale: float, anchor: str) -> tuple[float, float, float, float]:
    """The screen box (CSS px) a label of ``text`` anchored at ``at`` takes."""
    em = LABEL_EM_PX * scale
    w, h = (len(text) * CHAR_EM + PAD_EM) * em, HEIGHT_EM * em
    vertical, horizontal = anchor.split("-")
    x0 = at[0] - {"left": 0.0, "center": 0.5 * w, "right": w}[horizontal]
    y0 = at[1] - {"top": 0.0, "center": 0.5 * h, "bottom": h}[vertical]
    return (x0, y0, x0 + w, y0 + h)


def _overlap(a, b) -> bool:
    """Whether boxes ``a`` and ``b`` share more than an edge (1 px)."""
    return a[0] + 1 < b[2] and b[0] + 1 < a[2] and a[1] + 1 < b[3] and b[1] + 1 < a[3]


def test_the_small_things_at_1280_by_800(page, fresh) -> None:
    _ready(page, fresh, (1280, 800))
    # The nine tabs of the panel on two rows at most, each title whole (not cut to "Thrus…").
    rows = page.evaluate(
        "() => [...document.querySelectorAll('[role=tab]')].filter(t => t.textContent.trim() !== 'Verdict')"
        ".map(t => Math.round(t.getBoundingClientRect().top))"
    )
    assert len(rows) == 9 and len(set(rows)) <= 2, rows
    cut = page.evaluate(
        "() => [...document.querySelectorAll('[role=tab]')].filter(t => t.textContent.trim() !== 'Verdict')"
        ".flatMap(t => [t, ...t.querySelectorAll('*')]).filter(e => e.scrollWidth > e.clientWidth + 1)"
        ".map(e => e.textContent.trim())"
    )
    assert cut == [], f"tab titles cut short: {cut}"
    # Files names the open design's preset.
    page.get_by_role("tab", name="Files").click()
    assert page.get_by_role("combobox", name="preset").input_value() == "paper-oval-hover"
    # The CG, CB, CT and CD labels are text a person reads (≥ 10 px high) and none covers another.
    a = fresh.session.analysis
    names = [
        "/vehicle/cg/label",
        "/vehicle/cb/label",
        "/vehicle/centre-of-thrust/label",
        "/vehicle/centre-of-drag/label",
    ]
    ct = a.alignment[0].centre_of_thrust_m
    points = [a.mass.centre_of_gravity_m, a.centre_of_buoyancy_m, ct, a.alignment[0].centre_of_drag_m]
    boxes = {}
    for (text, scale, anchor), point in zip(page.evaluate(LABEL_PROPS, names), points):
        at = page.evaluate(PROJECT, ["/vehicle", [float(v) for v in point]])
        boxes[text] = _label_box(at, text, float(scale), anchor)
        assert LABEL_EM_PX * float(scale) >= 10, f"{text} is {LABEL_EM_PX * float(scale):.0f} px"
    pairs = [(p, q) for p in boxes for q in boxes if p < q and _overlap(boxes[p], boxes[q])]
    assert not pairs, f"labels overlap: {pairs} ({boxes})"
    # Compare's wide view is wide.
    page.get_by_role("tab", name="Compare").click()
    page.get_by_role("checkbox", name="include simulated rows").uncheck()
    page.get_by_role("checkbox", name="simple-3-rov").check()
    page.get_by_role("button", name="Compare", exact=True).click()
    page.wait_for_function(SHOWS, arg="paper-oval-hover (open)", timeout=120_000)
    page.get_by_role("button", name="Open the table in a wide window").click()
    page.locator(".auv-wide").wait_for(state="attached", timeout=30_000)
    width = page.evaluate(
        "() => document.querySelector('.auv-wide').closest('.mantine-Modal-content').getBoundingClientRect().width"
    )
    assert width >= 0.8 * 1280, f"the wide view is {width:.0f} px wide"
    assert "hover power (W) | < 0.01" in page.inner_text("body").replace("\t", " | ") or "< 0.01" in (
        page.inner_text(".mantine-Modal-content")
    )


@pytest.mark.parametrize("size", [(1024, 700), (1280, 800), (1920, 1080)])
def test_screenshots_frame_the_vehicle_and_nothing_covers_the_selected_thruster(
    page, fresh, size, tmp_path
) -> None:
    from .page_js import pick_thruster

    _ready(page, fresh, size)
    framed = wait_framed(page)
    assert is_framed(framed), described(framed)
    # One thruster low on each side and one on top: at 1024 × 700 the first lies under the window's
    # first corner (bottom left), which has to move.
    for name in ("h-front-starboard", "h-aft-port", "v-top-front"):
        gizmo = pick_thruster(page, name, wait_for_gizmo=True)
        at = page.evaluate(PROJECT, [gizmo, [0.0, 0.0, 0.0]])
        for _ in range(100):  # the window moves after the camera reports: wait on the page, in frames
            rect = page.evaluate(VERDICT_RECT)
            if not (rect[0] - 20 <= at[0] <= rect[2] + 20 and rect[1] - 20 <= at[1] <= rect[3] + 20):
                break
            page.evaluate(FRAMES, 1)
        assert not (rect[0] <= at[0] <= rect[2] and rect[1] <= at[1] <= rect[3]), (
            f"the verdict window {rect} covers {name} at {at}"
        )
        shot = tmp_path / f"studio-{size[0]}x{size[1]}-{name}.png"
        page.screenshot(path=str(shot))
    print(f"screenshots in {tmp_path}")
