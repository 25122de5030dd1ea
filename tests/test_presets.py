"""The shipped presets: each loads, round-trips exactly, floats neutrally with the CG below the CB, says
where its numbers come from, and its layout controls the DoF its header claims.

The analysis warnings each preset may print are listed here, preset by preset, and each one is explained
in that preset's header comment; a new warning fails the test until it is documented in both places.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from studio.io.design_yaml import dumps, load_design, loads, save_design
from studio.io.presets import PRESETS_DIR, load_preset, preset_names, preset_path
from studio.vehicle.analysis import NEUTRAL_TOLERANCE, Analysis, analyze
from studio.vehicle.catalog import CATALOG
from studio.vehicle.checks import depth_inside_hull_m
from studio.vehicle.design import Design, Hydrodynamics
from studio.vehicle.verdict import verdict

ROOT = Path(__file__).resolve().parent.parent
PAPER_PRESET = "paper-oval-hover"
PAPER_TWINS = ("paper-sphere-hover", "paper-cylinder-hover", "paper-saucer-hover")

#: Every warning each preset's analysis may print, each explained in the preset's header comment.
EXPECTED_WARNINGS: dict[str, frozenset[str]] = {
    "paper-oval-hover": frozenset(),
    "paper-sphere-hover": frozenset(),
    "paper-cylinder-hover": frozenset(),
    "paper-saucer-hover": frozenset(),
    "vectored-6-rov": frozenset(
        {
            "pitch cannot be controlled",
            "losing thruster 'v-starboard' loses heave, roll",
            "losing thruster 'v-port' loses heave, roll",
        }
    ),
    "vectored-8-heavy-rov": frozenset(),
    "simple-3-rov": frozenset(
        {
            "sway cannot be controlled",
            "roll cannot be controlled",
            "pitch cannot be controlled",
            "losing thruster 'h-starboard' loses surge, yaw",
            "losing thruster 'h-port' loses surge, yaw",
            "losing thruster 'v-centre' loses heave",
        }
    ),
    "torpedo-auv": frozenset(
        {
            "roll cannot be controlled",
            "losing thruster 'stern' loses surge",
            "losing thruster 'tunnel-lateral-front' loses sway, yaw",
            "losing thruster 'tunnel-lateral-aft' loses sway, yaw",
            "losing thruster 'tunnel-vertical-front' loses heave, pitch",
            "losing thruster 'tunnel-vertical-aft' loses heave, pitch",
        }
    ),
}

ALL_DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")

#: The jets of each preset that meet the hull or another thruster (``studio.vehicle.jets``), as (thruster,
#: the thrust whose jet it is, what it meets). The paper's presets keep the paper's layout, whose
#: verticals above and below the hull blow one way into it and whose ±45° horizontals blow one way across
#: it, and the torpedo's stern propeller washes its tail cone in reverse: their headers say so
#: (``HEADER_EXPLAINS``). The other presets mount their thrusters so that no jet meets anything: the simple
#: ROV's vertical runs in a tunnel through the body, as the OpenROV 2.8's does; the two vectored ROVs carry
#: their horizontals on stand-offs at the frame's corners, whose jets pass the buoyancy block's end corners,
#: and the heavy ROV's verticals sit in its side modules, outboard of and above the horizontals.
EXPECTED_JET_HITS: dict[str, frozenset[tuple[str, str, str]]] = {
    **{
        name: frozenset(
            {
                ("h-front-starboard", "reverse", "hull"),
                ("h-front-port", "reverse", "hull"),
                ("h-aft-starboard", "forward", "hull"),
                ("h-aft-port", "forward", "hull"),
                ("v-top-front", "reverse", "hull"),
                ("v-top-aft", "reverse", "hull"),
                ("v-bottom-starboard", "forward", "hull"),
                ("v-bottom-port", "forward", "hull"),
            }
        )
        for name in ("paper-oval-hover", "paper-cylinder-hover")
    },
    **{
        name: frozenset(
            {
                ("v-top-front", "reverse", "hull"),
                ("v-top-aft", "reverse", "hull"),
                ("v-bottom-starboard", "forward", "hull"),
                ("v-bottom-port", "forward", "hull"),
            }
        )
        for name in ("paper-sphere-hover", "paper-saucer-hover")
    },
    "simple-3-rov": frozenset(),
    "torpedo-auv": frozenset({("stern", "reverse", "hull")}),
    "vectored-6-rov": frozenset(),
    "vectored-8-heavy-rov": frozenset(),
}
JET_CODES = ("jet-hits-hull", "jet-hits-thruster")
#: Presets whose header explains every jet of theirs that meets the hull (a "- Jets:" paragraph).
HEADER_EXPLAINS = frozenset(
    {"paper-oval-hover", "paper-cylinder-hover", "paper-sphere-hover", "paper-saucer-hover", "torpedo-auv"}
)


@functools.cache
def _design(name: str) -> Design:
    return load_preset(name)


@functools.cache
def _analysis(name: str) -> Analysis:
    return analyze(_design(name))


def _header(name: str) -> list[str]:
    """Return the comment lines at the top of the preset file, '#' and one space stripped."""
    lines = []
    for line in preset_path(name).read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line[1:].removeprefix(" "))
    return lines


def test_the_expected_presets_are_shipped() -> None:
    assert set(preset_names()) == set(EXPECTED_WARNINGS)


@pytest.mark.parametrize("name", preset_names())
def test_preset_loads_under_its_file_name(name: str) -> None:
    design = _design(name)
    assert design.name == name
    assert design == load_design(PRESETS_DIR / f"{name}.yaml")


@pytest.mark.parametrize("name", preset_names())
def test_preset_round_trips_exactly(name: str, tmp_path: Path) -> None:
    design = _design(name)
    path = tmp_path / f"{name}.yaml"
    save_design(design, path)
    again = load_design(path)
    assert again == design
    text = path.read_text(encoding="utf-8")
    assert dumps(again, base_dir=tmp_path) == text
    assert loads(text, base_dir=tmp_path) == design


@pytest.mark.parametrize("name", preset_names())
def test_preset_is_neutrally_buoyant(name: str) -> None:
    hs = _analysis(name).hydrostatics
    assert abs(hs.net_buoyancy_n) < NEUTRAL_TOLERANCE * hs.weight_n
    # Each preset's mass was set to ρ·V of its hull and thrusters, so it is far inside the 1 % band.
    assert hs.buoyancy_n == pytest.approx(hs.weight_n, rel=1e-3)


@pytest.mark.parametrize("name", preset_names())
def test_preset_has_cg_below_cb(name: str) -> None:
    a = _analysis(name)
    cg_z = a.mass.centre_of_gravity_m[2]
    cb_z = a.centre_of_buoyancy_m[2]
    assert cg_z > cb_z  # z is down: below means larger z
    assert a.hydrostatics.statically_stable
    assert a.hydrostatics.metacentric_height_m > 0.005
    # Trimmed level within a degree: the CG sits under the CB.
    roll, pitch = a.hydrostatics.trim_roll_rad, a.hydrostatics.trim_pitch_rad
    assert roll is not None and pitch is not None  # statically stable: it trims
    assert abs(np.degrees(roll)) < 1.0
    assert abs(np.degrees(pitch)) < 1.0


@pytest.mark.parametrize("name", preset_names())
def test_preset_warnings_are_the_documented_ones(name: str) -> None:
    warnings = {w.text for w in _analysis(name).warnings if w.severity != "info" and w.code not in JET_CODES}
    assert warnings <= EXPECTED_WARNINGS[name], (
        f"undocumented warnings: {sorted(warnings - EXPECTED_WARNINGS[name])}"
    )
    header = " ".join(" ".join(_header(name)).split())
    if EXPECTED_WARNINGS[name]:
        assert "Analysis warnings" in header
    for w in EXPECTED_WARNINGS[name]:
        lost = re.fullmatch(r"losing thruster '(.+)' loses (.+)", w)
        if lost:
            assert f"'{lost[1]}'" in header and f"loses {lost[2]}" in header, (
                f"{name}'s header does not explain {w!r}"
            )
        else:
            assert f'"{w}"' in header, f"{name}'s header does not explain {w!r}"


@pytest.mark.parametrize("name", preset_names())
def test_preset_jets_are_the_known_ones(name: str) -> None:
    a = _analysis(name)
    hits = {(h.thruster, h.side, h.target) for h in a.jets.hits}
    assert hits == EXPECTED_JET_HITS[name]
    # Each hit is one warning naming its thruster, and the deducted limits are what the envelope used.
    jets = [w for w in a.warnings if w.code in JET_CODES]
    assert sorted(str(w.subject) for w in jets) == sorted(h.thruster for h in a.jets.hits)
    np.testing.assert_array_equal(a.thrust_max_n, a.bollard_thrust_max_n * a.jets.forward_ratio)
    np.testing.assert_array_equal(a.thrust_min_n, a.bollard_thrust_min_n * a.jets.reverse_ratio)


@pytest.mark.parametrize("name", preset_names())
def test_preset_shows_no_red_finding_and_no_jet_hit_its_header_does_not_explain(name: str) -> None:
    # What the studio shows in red for a shipped preset is only what its source's layout is: a DoF no
    # thruster acts on (the BlueROV2's pitch, the torpedo's roll), quoted in its header, with the infinite
    # condition number that follows from it. A jet meets the hull or a thruster only on a preset that
    # keeps its source's layout and says so in a "- Jets:" paragraph (HEADER_EXPLAINS); every other
    # preset is mounted so that its verdict's jets line is clear.
    a = _analysis(name)
    header = " ".join(" ".join(_header(name)).split())
    for w in a.warnings:
        if w.severity == "error":
            assert w.text in EXPECTED_WARNINGS[name], f"{name}: undocumented red finding {w.text!r}"
            assert f'"{w.text}"' in header, f"{name}'s header does not explain {w.text!r}"
    for line in verdict(a):
        if line.level != "error":
            continue
        assert line.key in ("control", "conditioning"), f"{name}: red verdict line {line.label}: {line.text}"
        assert a.allocation.rank < 6
        for lost in a.allocation.describe():
            assert f'"{lost}"' in header, f"{name}'s header does not explain {lost!r}"
    jets = next(v for v in verdict(a) if v.key == "jets")
    if name in HEADER_EXPLAINS:
        assert a.jets.hits and jets.level == "warning"
        assert any(line.startswith("- Jets:") for line in _header(name))
    else:
        assert a.jets.hits == (), f"{name}: jets meet {[(h.thruster, h.side, h.target) for h in a.jets.hits]}"
        assert not any(w.code in JET_CODES for w in a.warnings)
        assert jets.level == "ok" and jets.text == "no jet meets the hull or another thruster"
        # Nothing is deducted: the envelope uses the thrusters' own limits.
        np.testing.assert_array_equal(a.thrust_max_n, a.bollard_thrust_max_n)
        np.testing.assert_array_equal(a.thrust_min_n, a.bollard_thrust_min_n)


@pytest.mark.parametrize("name", preset_names())
def test_preset_description_is_one_line(name: str) -> None:
    description = _design(name).description
    assert description.strip()
    assert "\n" not in description
    assert description == description.strip()


@pytest.mark.parametrize("name", preset_names())
def test_preset_header_names_its_sources(name: str) -> None:
    header = _header(name)
    assert header, f"{name} has no comment header"
    assert header[0].startswith(f"{name} — "), "the header opens with the name and a one-line description"
    assert any(re.search(r"\bSources?\b", line) for line in header)


@pytest.mark.parametrize("name", preset_names())
def test_preset_thrusters_come_from_the_catalog(name: str) -> None:
    for t in _design(name).thrusters:
        assert t.model in CATALOG
        entry = CATALOG[t.model]
        assert (t.max_forward_n, t.max_reverse_n, t.mass_kg, t.volume_m3) == (
            entry.max_forward_n,
            entry.max_reverse_n,
            entry.mass_kg,
            entry.volume_m3,
        )


@pytest.mark.parametrize("name", preset_names())
def test_external_thrusters_sit_outside_the_hull(name: str) -> None:
    a = _analysis(name)
    design = _design(name)
    depth = depth_inside_hull_m(a.hull.mesh, np.array([t.position_m for t in design.thrusters]))
    for t, d in zip(design.thrusters, depth):
        if t.mount == "external":
            assert d <= 0.0, f"{t.name} is {d * 1e3:.1f} mm inside the hull"
            assert d > -0.2, f"{t.name} is {-d:.2f} m from the hull: not mounted on it"


def test_vectored_6_cannot_control_pitch() -> None:
    alloc = _analysis("vectored-6-rov").allocation
    assert alloc.rank == 5
    assert alloc.uncontrollable_dofs == ("pitch",)
    assert alloc.controllable_dofs == ("surge", "sway", "heave", "roll", "yaw")
    assert "pitch cannot be controlled" in {w.text for w in _analysis("vectored-6-rov").warnings}


def test_vectored_8_heavy_controls_all_six() -> None:
    a = _analysis("vectored-8-heavy-rov")
    assert a.allocation.rank == 6
    assert a.allocation.controllable_dofs == ALL_DOFS
    assert all(loss.rank == 6 for loss in a.n_minus_one)


def test_simple_3_controls_exactly_surge_heave_yaw() -> None:
    alloc = _analysis("simple-3-rov").allocation
    assert alloc.rank == 3
    assert alloc.controllable_dofs == ("surge", "heave", "yaw")
    assert alloc.uncontrollable_dofs == ("sway", "roll", "pitch")


def test_torpedo_uses_tunnels_and_cannot_control_roll() -> None:
    a = _analysis("torpedo-auv")
    assert a.allocation.rank == 5
    assert a.allocation.uncontrollable_dofs == ("roll",)
    design = _design("torpedo-auv")
    tunnels = [t for t in design.thrusters if t.mount == "tunnel"]
    assert len(tunnels) == 4
    # The tunnels run through the hull: their thrust points lie inside it, which only mount: tunnel allows.
    depth = depth_inside_hull_m(a.hull.mesh, np.array([t.position_m for t in tunnels]))
    assert (depth > 0.05).all()


@pytest.mark.parametrize("name", PAPER_TWINS)
def test_paper_twins_match_the_oval(name: str) -> None:
    oval, twin = _analysis(PAPER_PRESET), _analysis(name)
    assert twin.design.mass.mass_kg == oval.design.mass.mass_kg
    assert twin.design.mass.components == oval.design.mass.components
    assert twin.hull.volume_m3 == pytest.approx(oval.hull.volume_m3, rel=0.005)
    assert twin.displaced_volume_m3 == pytest.approx(oval.displaced_volume_m3, rel=0.005)
    assert [t.model for t in twin.design.thrusters] == [t.model for t in oval.design.thrusters]
    assert [t.direction for t in twin.design.thrusters] == [t.direction for t in oval.design.thrusters]
    assert twin.allocation.rank == 6
    assert twin.allocation.controllable_dofs == ALL_DOFS
    # The oval's calibrated damping and lift table are not copied: the hull-based estimates apply.
    assert twin.design.hydrodynamics == Hydrodynamics()
    assert not twin.lift_drag_given
    # Every thrust line passes through the centre of drag, as on the oval.
    for al in twin.alignment:
        assert al.attainable
        assert al.offset_distance_m == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name", PAPER_TWINS)
def test_paper_twin_hulls_are_the_table_1_shapes(name: str) -> None:
    table = yaml.safe_load((ROOT / "meshes" / "meshes.yaml").read_text(encoding="utf-8"))
    hull = _design(name).hull
    entries = [
        m for m in table["meshes"] if m["shape"] == hull.shape and m["parameters"].get("ends") == hull.ends
    ]
    assert len(entries) == 1
    for key, value in entries[0]["parameters"].items():
        assert getattr(hull, key) == value
    assert _analysis(name).hull.volume_m3 == pytest.approx(entries[0]["volume_m3"], rel=1e-6)


@pytest.mark.parametrize("name", sorted(HEADER_EXPLAINS))
def test_a_preset_whose_jets_meet_the_hull_says_so_in_its_header_and_verdict(name: str) -> None:
    text = (PRESETS_DIR / f"{name}.yaml").read_text(encoding="utf-8")
    header = [line for line in text.splitlines() if line.startswith("#")]
    jets = next(i for i, line in enumerate(header) if line.startswith("# - Jets:"))
    paragraph = " ".join([header[jets], *(h for h in header[jets + 1 :] if h.startswith("#   "))])
    a = analyze(_design(name))
    onto_hull = [h for h in a.jets.hits if h.target == "hull"]
    assert onto_hull
    for h in onto_hull:
        # Each hit's kind of thruster and the direction of its jet are named.
        kind = (
            "stern"
            if h.thruster == "stern"
            else ("vertical" if h.thruster.startswith("v-") else "horizontal")
        )
        assert kind in paragraph, (name, h.thruster)
    line = next(v for v in verdict(a) if v.key == "jets")
    assert line.level == "warning"
    for h in onto_hull:
        assert f"{h.thruster} {h.side} keeps" in line.text
