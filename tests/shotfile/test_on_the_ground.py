"""look_at targets and scene objects standing on the terrain model (shotfile/load.py's
place_on_the_ground): placed when the shot is read, refused without a model (exit 2 with
file:line:key), and the flat preview-only `ground` element left out over a model."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from tests.conftest import ROOT, run_cli
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.shotfile.load import load_shot

TILE = ROOT / "shots" / "terrain" / "S36E149.hgt.zip"
CMAC = {"lat": -35.363261, "lon": 149.165230, "alt": 585.0}


def _write(tmp_path, data: dict, name: str = "shot.yaml") -> str:
    path = tmp_path / name
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")  # JSON is YAML: one key a line
    return str(path)


def _shot(**extra) -> dict:
    return {"version": 2, "origin": CMAC, "terrain": str(TILE), "keyframes": [
        {"position": [0, 0, 30], "look_at": {"position": [-600, 0], "above_ground": 2}},
        {"position": [-100, 0, 40], "heading": 270, "time": 20}], **extra}


def test_a_look_at_target_on_the_ground_is_placed_on_the_model(tmp_path):
    shot = load_shot(_write(tmp_path, _shot()))
    ground = float(shot.terrain.height(-600.0, 0.0))
    assert ground > CMAC["alt"] + 10  # up the hill west of the field
    target = shot.keyframes[0].look_at
    assert target[2] == pytest.approx(ground - CMAC["alt"] + 2.0, abs=1e-6)
    # the camera looks up the hill at the point, not at a point on the take-off plane
    assert math.degrees(shot.keyframes[0].pitch_rad) == pytest.approx(
        math.degrees(math.atan2(target[2] - 30.0, 600.0)), abs=1e-6)


def test_a_box_and_a_cylinder_stand_on_the_slope(tmp_path):
    scene = [{"name": "barn", "box": {"center": [-300, 50], "size": [20, 10, 8], "above_ground": 0}},
             {"name": "mast", "cylinder": {"center": [-200, -60], "radius": 2, "height": 25, "above_ground": 1}}]
    shot = load_shot(_write(tmp_path, _shot(scene=scene)))
    barn, mast = shot.scene
    t = shot.terrain
    corners = np.array([[-310, 45], [-290, 45], [-310, 55], [-290, 55]], float)
    under = t.height(corners[:, 0], corners[:, 1]) - CMAC["alt"]
    bottom, top = barn.center[2] - barn.size[2] / 2, barn.center[2] + barn.size[2] / 2
    assert bottom == pytest.approx(under.min(), abs=0.3) and top == pytest.approx(under.max() + 8, abs=0.3)
    assert mast.center[2] - mast.size[2] / 2 == pytest.approx(
        float(t.height(-200.0, -60.0)) - CMAC["alt"] + 1.0, abs=0.5)
    assert mast.size[2] >= 25.0
    # the resolved scene is a valid shot again (the plan file's shot)
    again = shot.to_dict()["scene"]
    assert len(again[0]["box"]["center"]) == 3 and "above_ground" not in again[0]["box"]


def test_the_flat_ground_element_is_left_out_over_a_model(tmp_path):
    shot = load_shot(_write(tmp_path, _shot(scene=[{"name": "lawn", "ground": {"size": 300}}])))
    assert shot.scene == []
    assert any("scene 'lawn': the flat `ground` element is left out" in w for w in shot.warnings)


def test_above_ground_without_a_model_is_exit_2_naming_line_and_key(tmp_path):
    data = _shot(scene=[{"name": "barn", "box": {"center": [-300, 50], "size": [20, 10, 8], "above_ground": 0}}])
    del data["terrain"]
    path = _write(tmp_path, data)
    with pytest.raises(InputError) as exc:
        load_shot(path)
    text = "\n".join(exc.value.problems)
    assert "keyframes[0] (k1).look_at.above_ground: above_ground needs a terrain model" in text
    assert "scene[0].box.above_ground: above_ground needs a terrain model" in text
    assert re.search(r"shot\.yaml:\d+:\d+: scene\[0\]\.box\.above_ground", text)
    result = run_cli("validate", path)
    assert result.exit_code == 2 and "Traceback" not in result.stderr


def test_a_bad_on_the_ground_form_is_exit_2(tmp_path):
    data = _shot(scene=[{"name": "barn", "box": {"center": [-300, 50, 4], "size": [20, 10, 8], "above_ground": 0}}])
    data["keyframes"][0]["look_at"] = {"position": [-600, 0]}
    with pytest.raises(InputError) as exc:
        load_shot(_write(tmp_path, data))
    text = "\n".join(exc.value.problems)
    assert "scene[0].box.above_ground: expected a center of two numbers [east, north] with above_ground" in text
    assert "look_at" in text and "above_ground" in text


def test_the_schema_takes_the_on_the_ground_forms(tmp_path):
    import jsonschema

    from wyfiwyg_cli.shotfile.schema import shot_schema

    data = _shot(scene=[{"name": "barn", "box": {"center": [-300, 50], "size": [20, 10, 8], "above_ground": 0}},
                        {"name": "mast", "cylinder": {"center": [-200, -60], "radius": 2, "height": 25,
                                                       "above_ground": 1}}])
    jsonschema.validate(data, shot_schema())


def test_a_plan_keeps_clear_of_a_barn_standing_on_the_hillside(tmp_path, cwd):
    data = {"version": 2, "origin": CMAC, "terrain": str(TILE), "limits": {"ground_clearance": 10},
            "keyframes": [{"position": [-150, 0], "above_ground": 25, "heading": 270},
                          {"position": [-450, 0], "above_ground": 25, "heading": 270, "time": 40}],
            "scene": [{"name": "barn", "box": {"center": [-300, 0], "size": [30, 30, 20], "above_ground": 0},
                       "clearance": 3}]}
    result = run_cli("plan", _write(tmp_path, data), "-o", "barn.plan.json", "--json")
    assert result.exit_code == 0, result.stderr
    s = json.loads(result.stdout)  # the plan's summary
    assert s["clearance_object"] == "barn" and s["min_clearance_m"] >= 3.0 - 0.06
    assert s["min_ground_clearance_m"] >= 10.0 - 0.06
    plan = json.loads((cwd / "barn.plan.json").read_text())
    barn = plan["shot"]["scene"][0]["box"]
    assert len(barn["center"]) == 3 and barn["size"][2] >= 20.0
