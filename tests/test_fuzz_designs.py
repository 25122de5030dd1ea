"""Fuzz the design loader and the analysis with mutated presets: every input ends in a Design whose analysis
is strict JSON and whose report prints, or in a DesignError — never another exception, never NaN in
JSON, never beyond the time bound (hypothesis' deadline per input). Fixed budget, derandomised, so CI
runs the same inputs every time."""

from __future__ import annotations

import contextlib
import copy
import json
from datetime import timedelta
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from studio.cli import _json_safe
from studio.errors import DesignError
from studio.io.design_yaml import loads
from studio.io.presets import preset_names, preset_path
from studio.vehicle.analysis import analyze
from studio.vehicle.report import text_report

PRESETS = {name: yaml.safe_load(preset_path(name).read_text()) for name in preset_names()}
BASE_DIR = preset_path("paper-oval-hover").parent

HOSTILE = st.one_of(
    st.sampled_from(
        [
            1e308,
            -1e308,
            1e-300,
            -1e-300,
            0.0,
            -1.0,
            1e12,
            -1e12,
            10**400,
            float("nan"),
            float("inf"),
            -float("inf"),
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from(
        ["", "1e3", "x" * 5000, "../../etc/passwd", "/dev/zero", "a\x00b", "two\nlines", "T200-12V"]
    ),
    st.none(),
    st.booleans(),
    st.lists(st.floats(allow_nan=False, width=32), max_size=5),
    st.builds(dict),
    st.builds(lambda: [[[[[[1.0]]]]]]),
)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _mutate(data: dict, draw) -> dict:
    data = copy.deepcopy(data)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        value = parent[path[-1]]
        numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
        action = draw(st.sampled_from(["scale"] * 6 + ["replace"] * 3 + ["delete", "unknown-key"]))
        if action == "scale" and numeric:
            # A plausible edit (a slider moved, a unit slip): many of these are valid designs, so the
            # analysis itself is fuzzed, not only the loader.
            factor = draw(st.sampled_from([-1.0, 0.0, 0.5, 0.9, 1.1, 2.0, 10.0, 1e3, 1e-3]))
            # An earlier mutation may have left an integer beyond float range: keep it then.
            with contextlib.suppress(OverflowError):
                parent[path[-1]] = value * factor
        elif action == "delete" and isinstance(parent, dict):
            parent.pop(path[-1], None)
        elif action == "unknown-key" and isinstance(parent, dict):
            parent["surprise_" + str(draw(st.integers(0, 9)))] = 1.0
        else:
            parent[path[-1]] = draw(HOSTILE)
    return data


def _text(data: Any) -> str:
    class NoAliases(yaml.SafeDumper):
        def ignore_aliases(self, _data) -> bool:
            return True

    return yaml.dump(data, Dumper=NoAliases, sort_keys=False, allow_unicode=True)


@settings(
    max_examples=300,
    deadline=timedelta(seconds=20),
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.sampled_from(sorted(PRESETS)), st.data())
def test_mutated_presets_end_in_a_design_or_a_design_error(name: str, data) -> None:
    mutated = _mutate(PRESETS[name], data.draw)
    try:
        text = _text(mutated)
    except (yaml.YAMLError, ValueError, OverflowError):
        return  # not representable as YAML: nothing a user could write
    try:
        design = loads(text, base_dir=BASE_DIR)
    except DesignError as err:
        refused = str(err)
    else:
        refused = None
    if refused is not None:
        assert refused  # a message, naming the field
        assert len(refused) < 2000
        return
    a = analyze(design)
    json.dumps(_json_safe(a.to_dict()), allow_nan=False)
    assert text_report(a)
