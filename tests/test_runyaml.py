"""saq_sweep.io.runyaml: run.yaml written without PyYAML loads back identically with it."""

from __future__ import annotations

import math
import random

import pytest
import yaml

from saq_sweep.io.runyaml import dump_yaml


def _random_value(rng: random.Random, depth: int):
    kinds = ["float", "int", "str", "bool", "none"] + (["dict", "list"] if depth < 3 else [])
    kind = rng.choice(kinds)
    if kind == "float":
        return rng.choice([0.0, -0.0, 1.0, 1e-6, -2.5e-300, 1e16, 123456.789, 2.0 ** 60,
                           rng.uniform(-1, 1) * 10.0 ** rng.randint(-20, 20)])
    if kind == "int":
        return rng.randint(-10**12, 10**12)
    if kind == "str":
        return rng.choice(["", "yes", "no", "null", "1e-06", "3", "a: b", "- x", "#c", "ω₁ rad/s",
                           "quote\"back\\slash", "tab\tnew\nline", "on", "~", "'single'"])
    if kind == "bool":
        return rng.random() < 0.5
    if kind == "none":
        return None
    if kind == "dict":
        return {f"k{i}_{rng.choice(['x', 'on', 'null', '1.5'])}": _random_value(rng, depth + 1)
                for i in range(rng.randint(0, 4))}
    return [_random_value(rng, depth + 1) for _ in range(rng.randint(0, 4))]


def test_round_trip_through_pyyaml_safe_load():
    rng = random.Random(7)
    for _ in range(300):
        doc = {f"key{i}": _random_value(rng, 0) for i in range(rng.randint(1, 6))}
        assert yaml.safe_load(dump_yaml(doc)) == doc


def test_special_floats_and_types():
    doc = {"nan": math.nan, "inf": math.inf, "minf": -math.inf, "small": 1e-06, "big": 1e+20}
    back = yaml.safe_load(dump_yaml(doc))
    assert math.isnan(back["nan"]) and back["inf"] == math.inf and back["minf"] == -math.inf
    assert back["small"] == 1e-06 and isinstance(back["small"], float) and back["big"] == 1e20
    with pytest.raises(TypeError, match=r"run.a\[0\]: cannot write set"):
        dump_yaml({"a": [set()]})
    with pytest.raises(TypeError, match="keys must be strings"):
        dump_yaml({"a": {1: 2}})
