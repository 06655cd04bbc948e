"""The ground as a hard limit (optimiser/ground.py): a plan over a terrain model never comes closer to
the ground than limits.ground_clearance, measured at ten samples a stage on the model, bilinearly."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import ROOT, run_cli
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.optimiser import ground
from wyfiwyg_cli.optimiser.planfile import load_plan
from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.shotfile.load import load_shot, parse_shot
from wyfiwyg_cli.shotfile.yamlmarks import Marks
from wyfiwyg_cli.terrain.model import Terrain

TILE = ROOT / "shots" / "terrain" / "S36E149.hgt.zip"
CMAC = {"lat": -35.363261, "lon": 149.165230}


def hill(top_m: float, east_m: float = 100.0, width_m: float = 40.0, base_m: float = 500.0) -> Terrain:
    """A round hill on a plane at `base_m` AMSL, on a 5 m grid from -200 to 400 m east, +-200 m north."""
    e = np.arange(-200.0, 400.01, 5.0)
    n = np.arange(-200.0, 200.01, 5.0)
    ee, nn = np.meshgrid(e, n)
    h = base_m + top_m * np.exp(-((ee - east_m) ** 2 + nn ** 2) / (2 * width_m ** 2))
    return Terrain.from_grid(h, 5.0, e[0], n[0])


def shot_over(terrain: Terrain | None, up_m: float = 15.0, clearance_m: float = 10.0, **limits):
    data = {"version": 2, "keyframes": [{"position": [0, 0, up_m], "heading": 90},
                                        {"position": [200, 0, up_m], "heading": 90, "time": 25}]}
    shot = parse_shot(data, Marks(file="<hill>"))
    if terrain is not None:
        from dataclasses import replace

        shot.terrain, shot.ground_alt = terrain, 500.0
        shot.limits = replace(shot.limits, ground_clearance=clearance_m, min_altitude=-1e4, max_altitude=1e4,
                              **limits)
    return shot


def lowest(shot, traj) -> float:
    return float(ground.clearance_along(shot, traj)[2].min())


def test_a_plan_over_a_hill_keeps_the_clearance_where_a_flat_plan_goes_into_it():
    terrain = hill(40.0)
    flat = plan_shot(shot_over(None))
    over = shot_over(terrain)
    assert lowest(over, flat.trajectory) < 0  # the same shot planned flat flies into the hill
    result = plan_shot(over)
    assert lowest(over, result.trajectory) >= 10.0 - ground.TOLERANCE_M
    assert result.summary["min_ground_clearance_m"] == pytest.approx(lowest(over, result.trajectory))
    assert any("ground clearance" in w for w in result.warnings)


def test_max_above_ground_holds_the_plan_down_over_a_valley():
    valley = hill(-60.0)
    shot = shot_over(valley, up_m=30.0, max_above_ground=50.0)
    _, _, above = ground.clearance_along(shot, plan_shot(shot).trajectory)
    assert above.max() <= 50.0 + ground.TOLERANCE_M and above.min() >= 10.0 - ground.TOLERANCE_M


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(top=st.floats(0.0, 45.0), east=st.floats(20.0, 180.0), width=st.floats(15.0, 60.0))
def test_no_hill_brings_a_plan_below_the_clearance(top, east, width):
    shot = shot_over(hill(top, east, width))
    assert lowest(shot, plan_shot(shot).trajectory) >= 10.0 - ground.TOLERANCE_M


def _shot_file(tmp_path, keyframes: list[dict], **top) -> str:
    data = {"version": 2, "origin": {**CMAC, "alt": 584.85}, "terrain": str(TILE), "keyframes": keyframes, **top}
    path = tmp_path / "shot.yaml"
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def test_keyframes_given_above_the_ground_are_placed_on_the_real_tile(tmp_path):
    shot = load_shot(_shot_file(tmp_path, [
        {"position": [0, 0], "above_ground": 20, "heading": 270},
        {"position": [-2000, 0], "above_ground": 20, "heading": 270, "time": 160}]))
    # CMAC's ground is 585 m; 2 km west it is 631 m (the tile's README, nearest sample)
    assert shot.keyframes[0].position[2] == pytest.approx(20.0, abs=1.0)
    assert shot.keyframes[1].position[2] == pytest.approx(631 - 584.85 + 20, abs=4.0)
    assert [k.above_ground for k in shot.keyframes] == pytest.approx([20.0, 20.0])


def test_a_keyframe_below_the_clearance_is_lifted_and_one_below_the_ground_is_exit_2(tmp_path):
    shot = load_shot(_shot_file(tmp_path, [{"position": [0, 0, 4], "heading": 0},
                                           {"position": [0, 100, 30], "heading": 0}]))
    assert shot.keyframes[0].above_ground == pytest.approx(10.0)
    assert any("keyframes[0] (k1) lifted by" in w and "limits.ground_clearance" in w for w in shot.warnings)
    with pytest.raises(InputError, match=r"keyframes\[1\] \(k2\)\.position: keyframe is .* m below the ground"):
        load_shot(_shot_file(tmp_path, [{"position": [0, 0, 20], "heading": 0},
                                        {"position": [-3000, 0, 20], "heading": 0}]))


def test_ground_keys_need_a_model(tmp_path):
    path = tmp_path / "flat.yaml"
    path.write_text("version: 2\nlimits: {ground_clearance: 5}\nkeyframes:\n"
                    "  - {position: [0, 0], above_ground: 20, heading: 0}\n  - {position: [0, 10, 5], heading: 0}\n",
                    encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_shot(str(path))
    text = "\n".join(exc.value.problems)
    assert "flat.yaml:2:" in text and "limits.ground_clearance: ground_clearance needs a terrain model" in text
    assert "keyframes[0] (k1).above_ground: above_ground needs a terrain model" in text


def test_an_origin_far_from_the_models_ground_is_said(tmp_path):
    shot = load_shot(_shot_file(tmp_path, [{"position": [0, 0, 20], "heading": 0},
                                           {"position": [0, 100, 20], "heading": 0}], origin={**CMAC, "alt": 640}))
    assert any("origin.alt 640 m is +55" in w and "roof" in w for w in shot.warnings)
    no_alt = load_shot(_shot_file(tmp_path, [{"position": [0, 0, 20], "heading": 0},
                                             {"position": [0, 100, 20], "heading": 0}], origin=CMAC))
    assert no_alt.ground_alt == pytest.approx(585.0, abs=2.0)


def test_a_plan_records_its_ground_and_is_refused_over_another(tmp_path, cwd):
    tile = tmp_path / "tile" / "S36E149.hgt.zip"
    tile.parent.mkdir()
    tile.write_bytes(TILE.read_bytes())
    shot = _shot_file(tmp_path, [{"position": [0, 0], "above_ground": 20, "heading": 270},
                                 {"position": [-300, 0], "above_ground": 25, "heading": 270, "time": 30}],
                      terrain=str(tile))
    assert run_cli("plan", shot, "-o", "p.plan.json").exit_code == 0
    plan = json.loads((cwd / "p.plan.json").read_text())
    assert plan["terrain"]["sha256"] and plan["summary"]["min_ground_clearance_m"] >= 10 - ground.TOLERANCE_M
    assert load_plan(cwd / "p.plan.json").shot.terrain is not None
    data = bytearray(tile.read_bytes())
    data[-30] ^= 1  # the zip's own check fails, or the heights differ: either way not the plan's ground
    tile.write_bytes(bytes(data))
    with pytest.raises(InputError, match="terrain|S36E149"):
        load_plan(cwd / "p.plan.json")


def test_the_terrain_option_gives_one_model_to_a_shot_without_one(tmp_path, cwd):
    path = tmp_path / "s.yaml"
    path.write_text(f"version: 2\norigin: {{lat: {CMAC['lat']}, lon: {CMAC['lon']}}}\nkeyframes:\n"
                    "  - {position: [0, 0], above_ground: 20, heading: 0}\n"
                    "  - {position: [0, 200], above_ground: 20, heading: 0, time: 25}\n", encoding="utf-8")
    r = run_cli("validate", path, "--terrain", TILE, "--json")
    assert r.exit_code == 0 and json.loads(r.stdout)["keyframe_above_ground_m"] == pytest.approx([20.0, 20.0])
    r = run_cli("validate", path)
    assert r.exit_code == 2 and "above_ground needs a terrain model" in r.stderr
    assert math.isfinite(load_shot(str(path), terrain=str(TILE)).ground_alt)


def test_a_wide_shot_without_a_model_is_told_the_ground_is_flat():
    def shot(east_m):
        return parse_shot({"version": 2, "keyframes": [{"position": [0, 0, 20], "heading": 0},
                                                      {"position": [east_m, 0, 20], "heading": 0}]}, Marks(file="<w>"))

    assert any("no terrain model: the ground is taken as flat" in w for w in shot(1200).warnings)
    assert not any("terrain" in w for w in shot(900).warnings)


def test_fly_refuses_a_plan_made_without_the_model_that_goes_into_the_hill(tmp_path, cwd):
    """The failure this removes: a shot flown west of CMAC at 15 m above the take-off point meets the
    rising ground; planned flat, fly --terrain refuses it at preflight (exit 3), naming where."""
    flat = tmp_path / "west.yaml"
    flat.write_text(f"version: 2\norigin: {{lat: {CMAC['lat']}, lon: {CMAC['lon']}, alt: 585}}\nkeyframes:\n"
                    "  - {position: [0, 0, 15], heading: 270}\n"
                    "  - {position: [-1500, 0, 15], heading: 270, time: 135}\n", encoding="utf-8")
    assert run_cli("plan", flat, "-o", "west.plan.json").exit_code == 0
    r = run_cli("fly", "west.plan.json", "--dry-run", "--mode", "stream", "--terrain", TILE)
    assert r.exit_code == 3
    assert "ground clearance: the flight comes" in r.stderr and "m below the terrain model's ground" in r.stderr
    assert "RTL over the ground" in r.stderr and "RTL_ALT >=" in r.stderr
    assert run_cli("fly", "west.plan.json", "--dry-run", "--mode", "stream").exit_code == 0  # flat, it passes
    r = run_cli("fly", ROOT / "shots" / "hillside.yaml", "--dry-run", "--mode", "stream")
    assert r.exit_code == 0 and "pass     ground clearance" in r.stdout
