"""The stability inputs in the design and its YAML: exact round trip, unknown keys refused, every bad value
named by its field, and the documented schema lists every key the reader accepts."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from studio.errors import DesignError
from studio.io.design_yaml import design_from_dict, dumps, load_design, save_design
from studio.io.presets import load_preset
from studio.vehicle.design import Fin, MunkCoefficients, StabilityInputs

from .conftest import ROOT

STABILITY = {
    "fins": [
        {
            "name": "tail-port",
            "position_m": [-0.3, -0.1, 0.0],
            "plane": "horizontal",
            "span_m": 0.08,
            "chord_m": 0.05,
            "lift_slope_per_rad": 3.0,
        },
        {
            "name": "rudder",
            "position_m": [-0.3, 0.0, -0.05],
            "plane": "vertical",
            "span_m": 0.06,
            "area_m2": 0.003,
        },
    ],
    "lift_centre_of_pressure_m": [-0.08, 0.0, 0.0],
    "lift_both_planes": True,
    "munk": {"M_uwa": 4.86, "N_uva": -4.86, "source": "Prestero 2001, Table 4.20 (REMUS)"},
    "linear_damping_fade_s_m": 3.0,
    "fin_sizing_speed_m_s": 1.5,
}


def test_stability_inputs_round_trip_exactly(tmp_path: Path, edited) -> None:
    design = design_from_dict(edited(lambda d: d.update(stability=STABILITY)))
    st = design.stability
    assert st.fins[0].fin_area_m2 == pytest.approx(0.004) and st.fins[1].fin_area_m2 == 0.003
    assert st.munk is not None
    assert st.fins[1].normal == (0.0, 1.0, 0.0) and st.munk.m_uwa_kg == 4.86
    out = tmp_path / "finned.yaml"
    save_design(design, out)
    again = load_design(out)
    assert again == design and dumps(again) == dumps(design)
    assert yaml.safe_load(out.read_text())["stability"] == STABILITY
    # A design without stability inputs writes no section, so existing files stay as they were.
    assert "stability" not in yaml.safe_load(dumps(load_preset()))


def test_user_drag_coefficient_round_trips(edited) -> None:
    data = edited(
        lambda d: (
            d.update(stability={"surge_drag_coefficient": 0.42}),
            d["hydrodynamics"]["quadratic_damping"].clear(),
        )
    )
    design = design_from_dict(data)
    assert design.stability.surge_drag_coefficient == 0.42
    assert design_from_dict(yaml.safe_load(dumps(design))) == design


@pytest.mark.parametrize(
    ("stability", "path", "words"),
    [
        (
            {"fins": [{"name": "f", "position_m": [0, 0, 0], "plane": "horizontal", "span_m": 0.1}]},
            "stability.fins[0].chord_m",
            "exactly one",
        ),
        (
            {
                "fins": [
                    {
                        "name": "f",
                        "position_m": [0, 0, 0],
                        "plane": "horizontal",
                        "span_m": 0.1,
                        "chord_m": 0.1,
                        "area_m2": 0.01,
                    }
                ]
            },
            "stability.fins[0].chord_m",
            "exactly one",
        ),
        (
            {
                "fins": [
                    {"name": "f", "position_m": [0, 0, 0], "plane": "diagonal", "span_m": 0.1, "chord_m": 0.1}
                ]
            },
            "stability.fins[0].plane",
            "horizontal",
        ),
        (
            {
                "fins": [
                    {
                        "name": "f",
                        "position_m": [0, 0, 0],
                        "plane": "vertical",
                        "span_m": -0.1,
                        "chord_m": 0.1,
                    }
                ]
            },
            "stability.fins[0].span_m",
            "> 0",
        ),
        (
            {
                "fins": [
                    {
                        "name": "f",
                        "position_m": [0, 0, 0],
                        "plane": "vertical",
                        "span_m": 0.1,
                        "chord_m": 0.1,
                        "lift_slope_per_rad": 9.0,
                    }
                ]
            },
            "stability.fins[0].lift_slope_per_rad",
            "2π",
        ),
        (
            {
                "fins": [
                    {
                        "name": "f",
                        "position_m": [0, 0, 0],
                        "plane": "vertical",
                        "span_m": 0.1,
                        "chord_m": 0.1,
                        "sweep": 3,
                    }
                ]
            },
            "stability.fins[0].sweep",
            "unknown key",
        ),
        (
            {
                "fins": [
                    {
                        "name": "f",
                        "position_m": [0, 0, 0],
                        "plane": "vertical",
                        "span_m": 0.1,
                        "chord_m": 0.1,
                    },
                    {
                        "name": "f",
                        "position_m": [0, 0, 0],
                        "plane": "vertical",
                        "span_m": 0.1,
                        "chord_m": 0.1,
                    },
                ]
            },
            "stability.fins[1].name",
            "duplicate",
        ),
        ({"munk": {"M_uwa": 4.0}}, "stability.munk.source", "non-empty"),
        ({"munk": {"source": "x"}}, "stability.munk.M_uwa", "give M_uwa"),
        ({"munk": {"M_uwa": "4 kg", "source": "x"}}, "stability.munk.M_uwa", "plain number"),
        ({"lift_both_planes": "yes"}, "stability.lift_both_planes", "true or false"),
        ({"linear_damping_fade_s_m": -1.0}, "stability.linear_damping_fade_s_m", "≥ 0"),
        ({"surge_drag_coefficient": 42.0}, "stability.surge_drag_coefficient", "frontal area"),
        ({"surge_drag_coefficient": 0.42}, "stability.surge_drag_coefficient", "X_u|u|"),
        ({"fin_sizing_speed_m_s": 0.0}, "stability.fin_sizing_speed_m_s", "> 0"),
        ({"centre_of_pressure": [0, 0, 0]}, "stability.centre_of_pressure", "unknown key"),
    ],
)
def test_bad_stability_input_names_the_field(edited, stability, path, words) -> None:
    with pytest.raises(DesignError) as err:
        design_from_dict(edited(lambda d: d.update(stability=stability)))
    assert err.value.field == path and words in err.value.problem, str(err.value)


def test_lift_centre_needs_a_lift_table(edited) -> None:
    def edit(d):
        del d["hydrodynamics"]["lift_drag"]
        d["stability"] = {"lift_centre_of_pressure_m": [0.0, 0.0, 0.0]}

    with pytest.raises(DesignError, match=r"stability\.lift_centre_of_pressure_m"):
        design_from_dict(edited(edit))


def test_constructed_inputs_are_checked_like_yaml_ones() -> None:
    with pytest.raises(DesignError, match="source"):
        MunkCoefficients(m_uwa_kg=1.0)
    with pytest.raises(DesignError, match="fins"):
        StabilityInputs(fins=("not a fin",))  # pyright: ignore[reportArgumentType]  # the wrong type is the test
    fin = Fin("f", (0.0, 0.0, 0.0), "vertical", 0.1, chord_m=0.05)
    assert fin.aspect_ratio == pytest.approx(2.0) and fin.lift_slope == pytest.approx(2.6026, rel=1e-4)


def test_the_schema_document_lists_every_stability_key() -> None:
    text = (ROOT / "docs" / "design-schema.md").read_text(encoding="utf-8")
    section = text[text.index("## `stability`") :]
    from studio.io.design_yaml import _FIN_KEYS, _STABILITY_KEYS

    for key in (*_STABILITY_KEYS, *_FIN_KEYS, "M_uwa", "N_uva", "source"):
        assert re.search(rf"`{re.escape(key)}`", section), key
