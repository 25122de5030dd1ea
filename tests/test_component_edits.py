"""Component edits (studio.vehicle.component_edits): add, remove, rename, move (kept inside the hull), set
fields, mirror — each a new design or a DesignError naming the field; the battery moves through the same
functions. Known answers: CG shift m·Δx/M by hand; the oval hull's inside from its ellipsoid equation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from studio.errors import DesignError
from studio.io.presets import load_preset
from studio.vehicle import component_edits as ce
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Battery, Design, Electrical

# The default vehicle's oval hull: semi-axes 0.26, 0.125, 0.10 m about the origin.
SEMI_AXES = np.array([0.26, 0.125, 0.10])


@pytest.fixture(scope="module")
def default() -> Design:
    return load_preset()


def _with_battery(design: Design, **kw) -> Design:
    battery = Battery(
        energy_wh=200.0, voltage_v=14.8, mass_kg=1.5, volume_m3=8e-4, position_m=(0.0, 0.0, 0.0), **kw
    )
    mass = dataclasses.replace(design.mass, mass_kg=design.mass.mass_kg + 1.5)
    return dataclasses.replace(design, mass=mass, electrical=Electrical(battery=battery))


def test_components_lists_the_mass_components_and_the_battery(default) -> None:
    infos = ce.components(_with_battery(default, name="pack"))
    assert [i.name for i in infos] == ["battery", "electronics", "pack"]
    assert [i.field for i in infos] == ["mass.components[0]", "mass.components[1]", "electrical.battery"]
    pack = infos[-1]
    assert pack.kind == "battery" and pack.is_battery
    assert pack.size_m == pytest.approx((8e-4 ** (1 / 3),) * 3)  # drawn as the cube of its volume


def test_moving_the_battery_aft_shifts_the_cg_by_m_dx_over_m_and_pitches_the_vehicle(default) -> None:
    before = analyze(default)
    new, moved = ce.move_component(default, "battery", (-0.1, 0.0, 0.05))
    assert moved.names == ("battery",) and not moved.clamped
    assert new.mass.mass_kg == default.mass.mass_kg  # a move changes no mass
    after = analyze(new)
    # Hand calculation: the 3 kg battery moved 0.1 m aft in a 15.09 kg vehicle moves the CG 3·0.1/15.09 aft.
    shift = 3.0 * -0.1 / 15.09
    assert after.mass.centre_of_gravity_m[0] == pytest.approx(
        before.mass.centre_of_gravity_m[0] + shift, abs=1e-12
    )
    assert after.mass.centre_of_gravity_m[2] == pytest.approx(before.mass.centre_of_gravity_m[2], abs=1e-12)
    # The free vehicle hangs where W·r_G − B·r_B points along gravity: θ = −asin(d_x/|d|) (Fossen 2021,
    # Eq. 4.6), with W = m·g and B = ρ·g·V from the design by hand.
    g, rho = default.water.gravity_m_s2, default.water.density_kg_m3
    d = (
        15.09 * g * after.mass.centre_of_gravity_m
        - rho * g * after.displaced_volume_m3 * after.centre_of_buoyancy_m
    )
    assert after.hydrostatics.trim_pitch_rad == pytest.approx(-math.asin(d[0] / np.linalg.norm(d)), abs=1e-9)
    pitch = after.hydrostatics.trim_pitch_rad
    assert pitch is not None and math.degrees(pitch) > 30.0  # aft CG: the nose rises, by a lot
    bg = after.mass.centre_of_gravity_m - after.centre_of_buoyancy_m
    assert after.hydrostatics.metacentric_height_m == pytest.approx(bg[2], abs=1e-12)


def test_the_battery_of_electrical_moves_through_the_same_function(default) -> None:
    design = _with_battery(default, name="pack")
    new, moved = ce.move_component(design, "pack", (-0.05, 0.0, 0.0))
    assert new.electrical.battery is not None
    assert new.electrical.battery.position_m == (-0.05, 0.0, 0.0)
    assert new.mass.components == design.mass.components
    assert moved.names == ("pack",)


def test_an_internal_move_out_of_the_hull_is_refused_naming_the_field(default) -> None:
    with pytest.raises(DesignError) as err:
        ce.move_component(default, "battery", (0.0, 0.0, 0.2))  # 10 cm below an oval 10 cm deep
    assert err.value.field == "mass.components[0].position_m"
    assert "out of the hull" in str(err.value)


def test_a_drag_out_of_the_hull_stops_at_the_hull(default) -> None:
    new, moved = ce.move_component(default, "battery", (0.0, 0.0, 0.3), clamp=True)
    assert moved.clamped
    z = new.mass.components[0].position_m[2]
    # The oval's bottom under the centre is at z = 0.10 m; the placement test uses its exact surface.
    assert 0.1 - 2e-4 < z <= 0.1
    inside = ((np.array(new.mass.components[0].position_m) / SEMI_AXES) ** 2).sum()
    assert inside <= 1.0 + 1e-2


def test_a_box_is_kept_inside_by_its_corners(default) -> None:
    design = ce.set_component(default, "battery", shape="box", size_m=(0.12, 0.06, 0.04))
    assert design.mass.components[0].size_m == (0.12, 0.06, 0.04)
    new, moved = ce.move_component(design, "battery", (0.0, 0.0, 0.3), clamp=True)
    assert moved.clamped
    # Its bottom corners (±0.06, ±0.03, z + 0.02) must be inside the ellipsoid, which a centre at 0.08 m
    # would not allow: ((0.06/0.26)² + (0.03/0.125)² + ((z + 0.02)/0.1)²) ≤ 1 gives z ≤ 0.0742 m.
    z = new.mass.components[0].position_m[2]
    limit = 0.1 * math.sqrt(1 - (0.06 / 0.26) ** 2 - (0.03 / 0.125) ** 2) - 0.02
    assert z == pytest.approx(limit, abs=4e-3)
    assert z <= limit + 1e-3


def test_an_external_component_may_sit_outside(default) -> None:
    design = ce.set_component(default, "battery", mount="external")
    new, moved = ce.move_component(design, "battery", (0.0, 0.0, 0.2))
    assert new.mass.components[0].position_m == (0.0, 0.0, 0.2) and not moved.clamped


def test_add_remove_rename_keep_the_total_mass_honest(default) -> None:
    new, name = ce.add_component(default, kind="foam", mass_kg=0.2, position_m=(0.0, 0.0, -0.05))
    assert name == "foam"
    assert new.mass.mass_kg == pytest.approx(default.mass.mass_kg + 0.2)
    assert new.mass.components[-1].kind == "foam"
    _, second = ce.add_component(new, kind="foam")
    assert second == "foam-2"
    renamed = ce.rename_component(new, "foam", "top foam")
    assert [c.name for c in renamed.mass.components] == ["battery", "electronics", "top foam"]
    removed = ce.remove_component(renamed, "top foam")
    assert removed.mass == default.mass
    with pytest.raises(DesignError) as err:
        ce.rename_component(default, "battery", "electronics")
    assert err.value.field == "name"
    with pytest.raises(DesignError) as err:
        ce.rename_component(default, "battery", "v-top-front")  # a thruster's name
    assert "already called" in str(err.value)


def test_set_fields_changes_the_total_by_the_mass_change_and_names_bad_fields(default) -> None:
    new = ce.set_component(default, "battery", mass_kg=3.5, kind="battery")
    assert new.mass.mass_kg == pytest.approx(default.mass.mass_kg + 0.5)
    assert new.mass.components[0].kind == "battery"
    cases = [
        ({"mass_kg": -1.0}, "mass.components[0].mass_kg"),
        ({"kind": "rocket"}, "mass.components[0].kind"),
        ({"shape": "box"}, "mass.components[0].size_m"),
        ({"shape": "cylinder", "size_m": (0.1, 0.05, 0.06)}, "mass.components[0].size_m"),
        ({"shape": "box", "size_m": (0.1, 0.0, 0.05)}, "mass.components[0].size_m"),
        ({"shape": "box", "size_m": (0.8, 0.05, 0.05)}, "mass.components[0].size_m"),  # longer than the hull
        ({"name": "x"}, "mass.components[0].name"),
    ]
    for fields, field in cases:
        with pytest.raises(DesignError) as err:
            ce.set_component(default, "battery", **fields)
        assert err.value.field == field, fields
    battery = _with_battery(default, name="pack")
    with pytest.raises(DesignError) as err:
        ce.set_component(battery, "pack", kind="foam")
    assert err.value.field == "electrical.battery.kind"


def test_battery_fields_and_mass(default) -> None:
    design = _with_battery(default, name="pack")
    new = ce.set_component(design, "pack", mass_kg=2.0, mount="external")
    assert new.electrical.battery is not None and new.electrical.battery.mass_kg == 2.0
    assert new.electrical.battery.mount == "external"
    assert new.mass.mass_kg == pytest.approx(design.mass.mass_kg + 0.5)
    with pytest.raises(DesignError) as err:
        ce.set_component(design, "pack", shape="box")
    assert err.value.field == "electrical.battery.shape"
    gone = ce.remove_component(design, "pack")
    assert gone.electrical.battery is None
    assert gone.mass.mass_kg == pytest.approx(design.mass.mass_kg - 1.5)


def test_mirror_adds_the_twin_and_mirror_mode_moves_it(default) -> None:
    design, name = ce.add_component(
        default, kind="ballast", mass_kg=0.3, position_m=(0.05, 0.06, 0.03), name="starboard ballast"
    )
    mirrored, twin = ce.mirror_component(design, name)
    assert twin == "port ballast"
    assert mirrored.mass.components[-1].position_m == (0.05, -0.06, 0.03)
    assert mirrored.mass.mass_kg == pytest.approx(design.mass.mass_kg + 0.3)
    assert ce.mirror_twin(mirrored, name) == twin
    moved, what = ce.move_component(mirrored, name, (-0.02, 0.04, 0.02), mirror=True)
    assert what.names == (name, twin)
    assert ce.component(moved, twin).position_m == (-0.02, -0.04, 0.02)
    # Mirrored, the two balance in y: the CG stays on the centre plane.
    assert analyze(moved).mass.centre_of_gravity_m[1] == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(DesignError) as err:
        ce.mirror_component(default, "battery")  # on the centre plane
    assert "centre plane" in str(err.value)
    with pytest.raises(DesignError):
        ce.mirror_component(mirrored, name)  # has its twin already


def test_poking_out_and_overlaps_are_named(default) -> None:
    # The edits refuse an internal component that pokes out; a design written so (YAML) is flagged.
    poking = dataclasses.replace(
        default.mass.components[0], shape="box", size_m=(0.1, 0.06, 0.04), position_m=(0.0, 0.0, 0.09)
    )
    inside = dataclasses.replace(
        default, mass=dataclasses.replace(default.mass, components=(poking, *default.mass.components[1:]))
    )
    out = ce.poking_out(inside)
    assert [n for n, _ in out] == ["battery"] and out[0][1] > 0.01
    two = ce.set_component(default, "battery", shape="box", size_m=(0.1, 0.06, 0.04))
    two = ce.set_component(two, "electronics", shape="cylinder", size_m=(0.1, 0.08, 0.08))
    assert ce.overlapping(two) == (("battery", "electronics"),)  # z 0.03…0.07 and −0.04…0.04
    apart, _ = ce.move_component(two, "electronics", (0.0, 0.0, -0.05))
    assert ce.overlapping(apart) == ()


def test_no_edit_changes_its_input(default) -> None:
    before = dataclasses.replace(default)
    ce.move_component(default, "battery", (-0.1, 0.0, 0.05))
    ce.add_component(default, kind="foam")
    ce.set_component(default, "battery", mass_kg=2.0)
    assert default == before
