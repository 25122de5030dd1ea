"""The one mapping reader behind designs, sweep specs and optimisation problems: its error texts name the
field path and the problem, show a user's value bounded, and all three file kinds read alike."""

from __future__ import annotations

import pytest

from studio.errors import SHOWN_CHARS, DesignError
from studio.io.design_yaml import design_from_dict
from studio.io.mapping import MISSING, MappingReader, as_number, as_vector, as_whole
from studio.io.presets import preset_path
from studio.io.yaml_text import read_yaml_file
from studio.optimize.problem import problem_from_dict
from studio.sweep.spec import sweep_spec_from_dict


def _error(call, *args, **kwargs) -> DesignError:
    with pytest.raises(DesignError) as info:
        call(*args, **kwargs)
    return info.value


def test_errors_name_the_path_and_the_problem() -> None:
    thruster = MappingReader({"position_m": "abc", "mass_kg": "1.5 kg", "n": 4.0, "ok": True}, "thrusters[2]")
    assert str(_error(thruster.vector, "position_m", 3, "m")) == (
        "thrusters[2].position_m: must be a list of 3 numbers in m, got 'abc'"
    )
    err = _error(thruster.number, "mass_kg", "kg")
    assert err.field == "thrusters[2].mass_kg" and "without a unit" in err.problem
    assert str(_error(thruster.whole, "n", low=1)) == "thrusters[2].n: must be a whole number ≥ 1, got 4.0"
    assert str(_error(thruster.text, "ok")) == "thrusters[2].ok: must be text, got true"
    assert str(_error(thruster.raw, "name")) == "thrusters[2].name: is missing (required)"
    assert str(_error(as_vector, [0.0, "x", 1.0], "d", 3)) == "d[1]: must be a finite number, got text 'x'"
    assert str(_error(as_number, -1, "spacing", "m", low=0.0)) == "spacing: must be ≥ 0 m, got -1"
    assert str(_error(as_number, 0.0, "r", low=0.0, low_open=True)) == "r: must be > 0, got 0.0"
    assert (
        str(_error(as_whole, 9, "count", low=1, high=8))
        == "count: must be a whole number within 1 … 8, got 9"
    )


def test_optional_keys_take_their_default_when_absent_or_null() -> None:
    r = MappingReader({"a": None, "b": 2})
    assert r.number("a", "m", 1.5) == 1.5
    assert r.number("b", "m", 1.5) == 2.0
    assert r.number("c", "m", None) is None
    assert r.section("c", None) is None
    assert r.sections("c") == []
    assert str(_error(r.raw, "a")) == "a: is missing (required; null was given)"
    assert MISSING is not None


def test_unknown_keys_are_refused_with_what_is_allowed() -> None:
    r = MappingReader({"lenght_m": 1, "width_m": 2, "colour": 3, "size": 4}, "hull")
    r.number("width_m", "m")
    err = _error(r.finish, ("length_m", "width_m"))
    assert err.field == "hull.lenght_m"
    assert err.problem == "unknown key (2 more unknown: ['colour', 'size']); allowed here: length_m, width_m"
    owned = _error(MappingReader({"x": 1}).finish, ("a",), owner="Thing")
    assert owned.problem.startswith("unknown key (not a field of Thing)")


def test_huge_values_are_shown_bounded() -> None:
    r = MappingReader({"name": ["x" * 10_000] * 10_000, "mass_kg": "y" * 10_000})
    for err in (_error(r.text, "name"), _error(r.number, "mass_kg", "kg")):
        assert len(str(err)) < 3 * SHOWN_CHARS + 100


def test_a_non_mapping_is_refused_by_every_file_kind() -> None:
    messages = [
        str(_error(design_from_dict, ["a list"])),
        str(_error(sweep_spec_from_dict, ["a list"])),
        str(_error(problem_from_dict, ["a list"])),
    ]
    assert messages == [
        "must be a mapping of keys to values, got a list",
        "must be a mapping of keys to values, got a list",
        "problem: must be a mapping of keys to values, got a list",
    ]


def test_the_three_file_kinds_word_unknown_keys_alike() -> None:
    folder = preset_path("paper-oval-hover").parent
    design = read_yaml_file(preset_path("paper-oval-hover"))
    problems = [
        _error(design_from_dict, {**design, "colour": "red"}, base_dir=folder).problem,
        _error(sweep_spec_from_dict, {"base": "paper-oval-hover", "colour": "red"}).problem,
        _error(problem_from_dict, {"groups": [{"count": 2}], "colour": "red"}).problem,
    ]
    assert all(p.startswith("unknown key") and "allowed here: " in p for p in problems), problems
