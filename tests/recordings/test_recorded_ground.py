"""Recorded flights meet the ground (recordings/ground.py): import-flight and compare over a terrain
model report heights above the ground, and a flight below the clearance is a warning with the time;
a vehicle's climb off the ground and descent onto it are not judged."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import ROOT, run_cli
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.ground import over_ground
from wyfiwyg_cli.recordings.track import Recording

TILE = ROOT / "shots" / "terrain" / "S36E149.hgt.zip"
CMAC = Origin(-35.363261, 149.165230, 585.0)  # ArduPilot SITL's home; the ground rises to the west


def _flight(tmp_path, up: float, west_m: float, seconds: float = 100.0, name: str = "flown.csv") -> str:
    """Due west from the take-off point at a steady `up` above it (heading 270)."""
    t = np.linspace(0.0, seconds, 201)
    lines = [f"# origin: {CMAC.lat}, {CMAC.lon}, {CMAC.alt}", "t,east,north,up,heading,pitch"]
    lines += [f"{a:.3f},{-west_m * a / seconds:.3f},0,{up:.3f},270,-10" for a in t]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(path)


def test_import_flight_over_the_model_warns_with_the_time_where_the_flight_meets_the_hill(tmp_path, cwd):
    log = _flight(tmp_path, up=20.0, west_m=2500.0)
    result = run_cli("import-flight", log, "-o", "shot.yaml", "--terrain", TILE, "--json")
    assert result.exit_code == 0, result.stderr
    ground = json.loads(result.stdout)["ground"]
    assert ground["ground_clearance_m"] == 10.0 and ground["min_above_ground_m"] < 0  # into the hill
    assert ground["below_clearance_first_t_s"] > 10.0
    assert "comes below limits.ground_clearance 10 m over the terrain model from t = " in result.stderr
    assert "below the ground at t = " in result.stderr


def test_import_flight_high_enough_says_its_heights_and_no_warning(tmp_path, cwd):
    log = _flight(tmp_path, up=80.0, west_m=300.0)
    result = run_cli("import-flight", log, "-o", "shot.yaml", "--terrain", TILE, "--json")
    assert result.exit_code == 0, result.stderr
    ground = json.loads(result.stdout)["ground"]
    assert 60.0 < ground["min_above_ground_m"] <= ground["max_above_ground_m"] < 90.0
    assert ground["below_clearance_first_t_s"] is None
    assert "heights: " in result.stderr and "ground_clearance" not in result.stderr
    assert "ground" not in json.loads(run_cli("import-flight", log, "-o", "b.yaml", "--json").stdout)


def test_a_model_that_misses_the_flight_is_exit_2(tmp_path, cwd):
    log = _flight(tmp_path, up=50.0, west_m=200_000.0, seconds=4000.0)  # far off the one-degree tile
    result = run_cli("import-flight", log, "-o", "shot.yaml", "--terrain", TILE)
    assert result.exit_code == 2 and "--terrain:" in result.stderr


def test_the_climb_off_the_ground_and_the_descent_onto_it_are_not_judged(monkeypatch):
    from wyfiwyg_cli.terrain import load as terrain_load
    from wyfiwyg_cli.terrain.model import Terrain

    t = np.arange(0.0, 30.0, 0.5)
    up = np.clip(np.minimum(t, 30.0 - t) * 3.0, 0.0, 30.0)  # up at 3 m/s, along, down
    pos = np.column_stack([np.zeros_like(t), t * 2.0, up])
    rec = Recording("log", "tlog", t, pos, np.zeros_like(t), np.zeros_like(t), CMAC, "test", on_ground=(True, True))
    flat = Terrain.from_grid(np.full((30, 30), CMAC.alt), 10.0, -150.0, -150.0)
    monkeypatch.setattr(terrain_load, "load_terrain", lambda *a, **k: flat)
    judged = over_ground(rec, "flat", CMAC, CMAC.alt, 10.0)
    floating = over_ground(Recording(**{**vars(rec), "on_ground": (False, False)}), "flat", CMAC, CMAC.alt, 10.0)
    assert judged.warning() is None and judged.summary()["min_above_ground_m"] == pytest.approx(10.5)
    assert floating.warning() is not None and "t = 0.00 s" in floating.warning()  # a camera path: all of it


def _shot(tmp_path, terrain: bool) -> str:
    data = {"version": 2, "origin": {"lat": CMAC.lat, "lon": CMAC.lon, "alt": CMAC.alt},
            "keyframes": [{"position": [0, 0, 30], "heading": 270, "pitch": -10},
                          {"position": [-300, 0, 40], "heading": 270, "pitch": -10, "time": 30}]}
    if terrain:
        data["terrain"] = str(TILE)
    path = tmp_path / ("over.yaml" if terrain else "flat.yaml")
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def test_compare_over_the_plans_model_and_over_terrain(tmp_path, cwd):
    assert run_cli("plan", _shot(tmp_path, True), "-o", "over.plan.json").exit_code == 0
    low = _flight(tmp_path, up=5.0, west_m=300.0, seconds=30.0, name="low.csv")
    result = run_cli("compare", "over.plan.json", low, "--json")
    assert result.exit_code == 0, result.stderr
    ground = json.loads(result.stdout)["ground"]
    assert ground["min_above_ground_m"] < 10.0 and ground["below_clearance_first_t_s"] == pytest.approx(0.0)
    assert "comes below limits.ground_clearance 10 m" in result.stderr
    # A plan made without a model, compared over one: --terrain
    assert run_cli("plan", _shot(tmp_path, False), "-o", "flat.plan.json").exit_code == 0
    high = _flight(tmp_path, up=35.0, west_m=300.0, seconds=30.0, name="high.csv")
    result = run_cli("compare", "flat.plan.json", high, "--terrain", TILE, "--json")
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["ground"]["min_above_ground_m"] > 10.0
    assert "ground_clearance" not in result.stderr
    assert "ground" not in json.loads(run_cli("compare", "flat.plan.json", high, "--json").stdout)
