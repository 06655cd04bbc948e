"""The JSON Schema of shot files: a valid draft 2020-12 schema, with the validator's key sets, that
accepts every bundled shot (and their parsed, fully explicit form) and rejects what the validator rejects."""

from __future__ import annotations

import jsonschema
import pytest
import yaml

from tests.conftest import BUNDLED
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.shotfile import checks, types
from wyfiwyg_cli.shotfile import vehicle as vehicle_mod
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.shotfile.schema import shot_schema


@pytest.fixture(scope="module")
def validator():
    schema = shot_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def test_key_sets_equal_the_validators():
    schema = shot_schema()
    props = schema["properties"]
    assert set(props) == set(checks.TOP_KEYS)
    assert set(schema["required"]) == {"version", "keyframes"}
    keyframe = props["keyframes"]["items"]
    assert set(keyframe["properties"]) == set(checks.KEYFRAME_KEYS)
    assert keyframe["required"] == ["position"]
    mapping = next(s for s in props["vehicle"]["oneOf"] if s.get("type") == "object")
    assert set(mapping["properties"]) == set(vehicle_mod.FILE_KEYS) | {"base"}
    assert set(mapping["properties"]["base"]["enum"]) == set(vehicle_mod.PROFILES)
    profiles = next(s for s in props["vehicle"]["oneOf"] if "enum" in s)
    assert set(profiles["enum"]) == set(vehicle_mod.PROFILES)
    assert set(props["weights"]["properties"]) == set(types.DEFAULT_WEIGHTS)
    for key, value in types.DEFAULT_WEIGHTS.items():
        assert props["weights"]["properties"][key]["default"] == value
    assert set(props["timing"]["properties"]) == set(types.DEFAULT_TIMING)
    assert set(props["limits"]["properties"]) == {"min_altitude", "max_altitude", "fence", "max_distance",
                                                  "clearance", "ground_clearance", "max_above_ground"}
    scene_item = props["scene"]["items"]
    assert set(scene_item["properties"]) == {"name", "clearance", "keep_out", *types.SCENE_KINDS}


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_every_bundled_shot_validates(validator, path):
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    errors = [e.message for e in validator.iter_errors(data)]
    assert errors == []


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_the_parsed_form_of_every_shot_validates(validator, path):
    assert [e.message for e in validator.iter_errors(load_shot(path).to_dict())] == []


MINIMAL = {"version": 1, "keyframes": [{"position": [0, 0, 10], "heading": 0},
                                       {"position": [0, 5, 10], "heading": 0}]}


def _with(**changes):
    import copy

    data = copy.deepcopy(MINIMAL)
    for path, value in changes.items():
        target = data
        *head, last = path.split("__")
        for p in head:
            target = target[int(p)] if p.isdigit() else target[p]
        if last.isdigit():
            last = int(last)
        target[last] = value
    return data


TOWER = {"name": "tower", "cylinder": {"center": [0, 20, 10], "radius": 3, "height": 20}}


@pytest.mark.parametrize("data", [
    _with(version=3),
    _with(scene=[TOWER]),  # version 1 has no cylinders
    _with(limits={"clearance": 3}),  # nor clearances
    _with(scene=[{"box": {"center": [0, 20, 5], "size": [2, 2, 10]}, "keep_out": False}]),
    _with(scene=[{"box": {"center": [0, 20, 5], "size": [2, 2, 10], "heading": 30}}]),
    _with(version=2, scene=[{"point": [0, 20, 5], "clearance": 1}]),
    _with(version=2, scene=[{"box": {"center": [0, 20, 5], "size": [2, 0, 10]}}]),
    _with(version=2, scene=[{**TOWER, "keep_out": "no"}]),
    _with(version=2, scene=[{"name": "both", "box": {"center": [0, 20, 5], "size": [2, 2, 2]}, "point": [0, 0, 0]}]),
    _with(limit={"max_altitude": 50}),
    _with(keyframes__1__pitchh=3),
    _with(keyframes__1__position=[0, 10]),
    _with(keyframes__1__heading="east"),
    _with(keyframes__1__look_at=[0, 0, 0]),  # with heading too
    _with(keyframes__1__turn="left"),
    _with(keyframes__1__hold=-1),
    _with(vehicle="mavic"),
    _with(vehicle={"mass": 1, "masss": 2}),
    _with(timing={"dt": 0}),
    _with(weights={"time": 0}),
    {"version": 1, "keyframes": [{"position": [0, 0, 10], "heading": 0}]},
    {"version": 1},
])
def test_schema_rejects_what_the_validator_rejects(validator, data, tmp_path):
    assert not validator.is_valid(data)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError):
        load_shot(path)


@pytest.mark.parametrize("data", [
    _with(version=2, scene=[TOWER, {"box": {"center": [0, -20, 5], "size": [2, 2, 10], "heading": 30},
                                    "clearance": 1, "keep_out": False}], limits={"clearance": 3}),
    _with(scene=[{"box": {"center": [0, 20, 5], "size": [2, 2, 10]}}, {"point": [0, 0, 0]}]),
])
def test_schema_accepts_what_the_validator_accepts(validator, data, tmp_path):
    assert [e.message for e in validator.iter_errors(data)] == []
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    load_shot(path)


def test_minimal_shot_is_valid_for_both(validator, tmp_path):
    assert validator.is_valid(MINIMAL)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(MINIMAL))
    assert len(load_shot(path).keyframes) == 2
