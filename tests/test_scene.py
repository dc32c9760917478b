"""Scene validation: defaults, and one SceneError naming the field and what is allowed."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from simulator import scene as scene_mod
from simulator.scene import DEFAULTS, SceneError, load_scene, validate


# ---------------------------------------------------------------------------------------
# Defaults
# ---------------------------------------------------------------------------------------
def test_empty_scene_is_the_defaults():
    before = copy.deepcopy(DEFAULTS)
    assert validate({}).data == DEFAULTS
    assert validate(None).data == DEFAULTS
    assert DEFAULTS == before


def test_defaults_fill_a_partial_scene():
    before = copy.deepcopy(DEFAULTS)
    part = {"name": "short", "growth": {"eta": 2.5}, "lattice": {"rings": 4}, "primordium": {"axial": [1, -1]}}
    sc = validate(part)
    assert sc.name == "short"
    assert sc["growth"]["eta"] == 2.5
    # the siblings of a changed key keep their defaults
    for k, v in DEFAULTS["growth"].items():
        if k != "eta":
            assert sc["growth"][k] == v
    assert sc["lattice"] == {**DEFAULTS["lattice"], "rings": 4}
    for section in ("mechanics", "relax", "stop", "division", "output"):
        assert sc[section] == DEFAULTS[section]
    assert set(sc.data) == set(DEFAULTS)
    # neither the defaults nor the input are modified
    assert DEFAULTS == before
    assert part == {"name": "short", "growth": {"eta": 2.5}, "lattice": {"rings": 4}, "primordium": {"axial": [1, -1]}}
    sc.data["growth"]["eta"] = 99.0
    assert DEFAULTS["growth"]["eta"] == before["growth"]["eta"]


def test_load_partial_yaml_and_round_trip(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("name: tiny\nlattice:\n  rings: 3\nprimordium:\n  axial: [0, 1]\ngrowth:\n  dt: 0.5\n")
    sc = load_scene(p)
    assert sc["growth"]["dt"] == 0.5 and sc["growth"]["eta"] == DEFAULTS["growth"]["eta"]
    assert sc["lattice"]["rings"] == 3 and sc["primordium"]["axial"] == [0, 1]
    q = tmp_path / "t.yaml"
    q.write_text(sc.to_yaml())
    assert load_scene(q).data == sc.data
    assert load_scene(q).to_json() == sc.to_json()


def test_empty_yaml_file_is_the_defaults(tmp_path):
    p = tmp_path / "empty.yaml"
    p.write_text("")
    assert load_scene(p).data == DEFAULTS


# ---------------------------------------------------------------------------------------
# Errors: (scene, dotted field, other fragments the message must contain)
# ---------------------------------------------------------------------------------------
ERRORS = {
    "unknown top-level key": ({"bogus": 1}, "bogus", ["top level", "allowed keys", "growth", "mechanics"]),
    "unknown nested key": ({"growth": {"dtt": 1.0}}, "growth", ["dtt", "allowed keys", "'dt'", "'eta'"]),
    "unknown deeper-section key": ({"relax": {"gtoll": 1e-3}}, "relax", ["gtoll", "allowed keys", "'gtol'"]),
    "wrong type (string for number)": ({"growth": {"dt": "fast"}}, "growth.dt", ["number", "'fast'"]),
    "wrong type (bool for integer)": ({"lattice": {"rings": True}}, "lattice.rings", ["integer"]),
    "wrong type (section not a mapping)": ({"growth": 5}, "growth", ["object"]),
    "wrong type (list length)": ({"primordium": {"axial": [1]}}, "primordium.axial", []),
    "negative mu": ({"mechanics": {"mu": -1.0}}, "mechanics.mu", ["> 0", "-1.0"]),
    "zero mu": ({"mechanics": {"mu": 0}}, "mechanics.mu", ["> 0"]),
    "negative mu_b": ({"mechanics": {"mu_b": -0.1}}, "mechanics.mu_b", [">= 0"]),
    "dt = 0": ({"growth": {"dt": 0.0}}, "growth.dt", ["> 0", "<= 100"]),
    "dt < 0": ({"growth": {"dt": -1.0}}, "growth.dt", ["> 0", "<= 100"]),
    "eta < 0": ({"growth": {"eta": -0.5}}, "growth.eta", [">= 0", "<= 1000"]),
    "noise > 1": ({"growth": {"noise": 1.5}}, "growth.noise", [">= 0", "<= 1"]),
    "NaN": ({"growth": {"dt": float("nan")}}, "growth.dt", ["finite"]),
    "inf": ({"mechanics": {"pressure": float("inf")}}, "mechanics.pressure", ["finite"]),
    "-inf": ({"growth": {"eta": -math.inf}}, "growth.eta", ["finite"]),
    "NaN in a list": ({"primordium": {"axial": [float("nan"), 0]}}, "primordium.axial", ["finite"]),
    "primordium outside the lattice": ({"lattice": {"rings": 3}, "primordium": {"axial": [3, 0]}},
                                       "primordium.axial", ["3 rings", "<= 2"]),
    "primordium outside (default axial, small lattice)": ({"lattice": {"rings": 4}}, "primordium.axial", ["<= 3"]),
    "rings too large": ({"lattice": {"rings": 201}}, "lattice.rings", ["<= 200", "201"]),
    "rings too small": ({"lattice": {"rings": 1}}, "lattice.rings", [">= 2"]),
    "bad enum": ({"mechanics": {"mixed_area": "voronoi"}}, "mechanics.mixed_area", ["meyer", "barycentric"]),
    "bad method": ({"relax": {"method": "bfgs"}}, "relax.method", ["lbfgs", "sbplx"]),
    "nothing grows": ({"growth": {"kappa_s": 0.0, "kappa_f": 0.0}}, "growth.kappa_f", ["growth.kappa_s"]),
}


@pytest.mark.parametrize("case", list(ERRORS))
def test_invalid_scene_names_the_field(case):
    data, field, fragments = ERRORS[case]
    with pytest.raises(SceneError) as exc:
        validate(data)
    msg = str(exc.value)
    assert field in msg, msg
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"
    assert isinstance(exc.value, ValueError)


def test_first_error_is_the_shallowest():
    """Several problems: one message, for the shallowest field (deterministic)."""
    with pytest.raises(SceneError) as exc:
        validate({"seed": -1, "growth": {"dt": -1.0}})
    assert "'seed'" in str(exc.value) and "growth.dt" not in str(exc.value)


# ---------------------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------------------
def test_missing_file(tmp_path):
    p = tmp_path / "nope.yaml"
    with pytest.raises(SceneError) as exc:
        load_scene(p)
    assert str(p) in str(exc.value) and "does not exist" in str(exc.value)
    with pytest.raises(SceneError):
        load_scene(tmp_path)  # a directory is not a scene file


@pytest.mark.parametrize("text,kind", [("- 1\n- 2\n", "list"), ("just a string\n", "str"), ("42\n", "int")])
def test_non_mapping_yaml(tmp_path, text, kind):
    p = tmp_path / "list.yaml"
    p.write_text(text)
    with pytest.raises(SceneError) as exc:
        load_scene(p)
    msg = str(exc.value)
    assert str(p) in msg and "mapping" in msg and kind in msg


@pytest.mark.parametrize("text", ["growth: {dt: 1\n", "a: b: c\n", "growth:\n  dt: [1, 2\n", "\tname: x\n"])
def test_invalid_yaml(tmp_path, text):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(SceneError) as exc:
        load_scene(p)
    assert str(p) in str(exc.value) and "not valid YAML" in str(exc.value)


@pytest.mark.parametrize("text,field,frag", [
    ("growth:\n  dt: -1\n", "growth.dt", "> 0"),
    ("growth:\n  dt: .nan\n", "growth.dt", "finite"),
    ("mechanics:\n  mu: .inf\n", "mechanics.mu", "finite"),
    ("growth:\n  eta: -2\n", "growth.eta", ">= 0"),
    ("lattice:\n  rings: 3\nprimordium:\n  axial: [5, 0]\n", "primordium.axial", "<= 2"),
    ("growth:\n  foo: 1\n", "growth", "allowed keys"),
])
def test_file_errors_name_file_and_field(tmp_path, text, field, frag):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    with pytest.raises(SceneError) as exc:
        load_scene(p)
    msg = str(exc.value)
    assert str(p) in msg and field in msg and frag in msg, msg


# ---------------------------------------------------------------------------------------
# Regression tests for bugs found in review (mixed-type keys, range text, integer fields)
# ---------------------------------------------------------------------------------------
def test_unknown_keys_of_mixed_types(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("1: 2\nx: 3\n")   # YAML int key next to a str key, both unknown
    with pytest.raises(SceneError) as exc:
        load_scene(p)
    assert "allowed keys" in str(exc.value)


def test_area_ratio_message_names_its_range():
    with pytest.raises(SceneError) as exc:
        validate({"stop": {"area_ratio": 0.5}})
    msg = str(exc.value)
    assert "stop.area_ratio" in msg
    assert "> 1" in msg and "1000" in msg, msg


@pytest.mark.parametrize("section,key,value", [
    (None, "seed", 1.0), ("relax", "restarts", 3.0), ("relax", "vector_storage", 10.0), ("lattice", "rings", 5.0),
])
def test_integer_fields_reject_or_coerce_floats(section, key, value):
    data = {key: value} if section is None else {section: {key: value}}
    try:
        sc = validate(data)
    except SceneError as e:
        assert key in str(e)
        return
    got = sc[key] if section is None else sc[section][key]
    assert isinstance(got, int) and not isinstance(got, bool), f"{key} = {got!r} ({type(got).__name__})"
    if key == "seed":
        np.random.default_rng(got)


def test_schema_and_defaults_agree():
    """Every default is itself valid and every schema section has a default (no dead keys)."""
    schema_sections = set(scene_mod.SCHEMA["properties"])
    assert schema_sections == set(DEFAULTS)
    for sec, props in scene_mod.SCHEMA["properties"].items():
        if props.get("type") == "object":
            assert set(props["properties"]) == set(DEFAULTS[sec]), sec
    yaml.safe_dump(DEFAULTS)  # serialisable
