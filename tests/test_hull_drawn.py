"""What the scene draws of the hull: an ellipsoidal hull (oval, sphere, saucer) with a quarter of the
analysed ellipsoid's triangles, in the same place and box; any other hull as analysed (issue 24 item 2: the
page draws the hull every frame, and on a software renderer its triangles were the frame's largest cost)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import viser
from viser import _messages as messages
from viser.infra._async_message_buffer import AsyncMessageBuffer

from studio.io.presets import load_preset
from studio.ui.scene import SceneView
from studio.vehicle.analysis import analyze


@pytest.fixture
def drawn(monkeypatch):
    """Draw a preset into a real viser scene and return the message that added ``/vehicle/hull``."""
    push = AsyncMessageBuffer.push
    sent: list = []

    def recording(self, message) -> None:
        sent.append(message)
        push(self, message)

    monkeypatch.setattr(AsyncMessageBuffer, "push", recording)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)

    def draw(preset: str, *, opaque: bool = False):
        a = analyze(load_preset(preset))
        sent.clear()
        SceneView(server.scene).draw(a, envelopes=False, opaque_hull=opaque)
        hull = [m for m in sent if isinstance(m, messages.MeshMessage) and m.name == "/vehicle/hull"]
        assert len(hull) == 1, [type(m).__name__ for m in sent if getattr(m, "name", None) == "/vehicle/hull"]
        props = hull[0].props
        # the one mesh the page draws, in its own (body) frame
        mesh = trimesh.Trimesh(np.asarray(props.vertices), np.asarray(props.faces), process=False)
        return a, mesh, props

    yield draw
    server.stop()


@pytest.mark.parametrize("preset", ["paper-oval-hover", "paper-sphere-hover", "paper-saucer-hover"])
def test_an_ellipsoidal_hull_is_drawn_with_a_quarter_of_its_triangles_in_its_place(drawn, preset) -> None:
    a, mesh, props = drawn(preset)
    assert len(mesh.faces) == 1280 and len(a.hull.mesh.faces) == 5120  # the old code drew all 5 120
    assert mesh.is_watertight
    np.testing.assert_allclose(mesh.bounds, a.hull.mesh.bounds, atol=1e-6)  # the camera frames the same box
    # Every point of the analysed surface lies within 0.35 % of the largest semi-axis of the drawn one.
    gap = np.abs(trimesh.proximity.signed_distance(mesh, a.hull.mesh.vertices))
    assert gap.max() <= 0.0035 * max(a.design.hull.semi_axes_m), gap.max()
    # The same colour as before, and see-through (the old GLB's alpha of 150 was ignored by the page's
    # glTF material: it drew the hull solid); smooth: its vertices are shared, the page shades them.
    assert len(mesh.vertices) == 642 and not props.flat_shading
    assert tuple(props.color) == (80, 130, 210) and props.opacity == pytest.approx(150 / 255)


def test_an_opaque_ellipsoidal_hull_is_drawn_opaque(drawn) -> None:
    _, mesh, props = drawn("paper-oval-hover", opaque=True)
    assert len(mesh.faces) == 1280
    assert props.opacity is None and tuple(props.color) == (80, 130, 210)


@pytest.mark.parametrize("preset", ["torpedo-auv", "vectored-8-heavy-rov"])
def test_another_hull_is_drawn_as_analysed(drawn, preset) -> None:
    from studio.ui.scene import hull_drawn_mesh

    a, mesh, props = drawn(preset)
    assert hull_drawn_mesh(a) is None
    assert props.flat_shading and props.opacity == pytest.approx(150 / 255)  # its flat facets, see-through
    assert len(mesh.faces) == len(a.hull.mesh.faces)
    np.testing.assert_allclose(mesh.bounds, a.hull.mesh.bounds, atol=1e-6)
