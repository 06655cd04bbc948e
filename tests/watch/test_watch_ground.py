"""The watch page's side view over the ground (issue 22 item 5) and `watch --terrain`."""

from __future__ import annotations

import shutil

import pytest

from tests.conftest import SHOTS_DIR
from wyfiwyg_cli.commands.plan import format_table
from wyfiwyg_cli.watch.replan import Hub, PlanOptions, Replanner

TILE = SHOTS_DIR / "terrain" / "S36E149.hgt.zip"
# hillside's keyframes given in `up`, with no model of its own: --terrain gives it one.
FLAT = """\
version: 2
name: hillside without its model
origin: {lat: -35.363261, lon: 149.165230, alt: 584}
keyframes:
  - {name: field, position: [0, 0, 40], heading: 270, pitch: -5}
  - {name: up the hill, position: [-600, 90, 70], heading: 265, pitch: -12, time: 65}
"""


def _published(path, terrain=None) -> dict:
    hub = Hub([str(path)])
    replanner = Replanner(hub, PlanOptions(terrain=terrain), lambda s: format_table([s]))
    replanner.saved(0)
    assert replanner.step()
    state = hub.sections[0].state()
    assert state["status"] == "ok", state["errors"]
    return state["plan"]


def test_the_page_gets_the_profile_over_the_shots_own_model(tmp_path):
    shot = tmp_path / "hillside.yaml"
    shutil.copy(SHOTS_DIR / "hillside.yaml", shot)
    (tmp_path / "terrain").mkdir()
    shutil.copy(TILE, tmp_path / "terrain" / TILE.name)
    prof = _published(shot)["profile"]
    assert prof["amsl"] and prof["model"] == TILE.name and prof["clearance"] == 12
    assert len(prof["distance"]) == len(prof["height"]) == len(prof["ground"])
    assert min(h - g for h, g in zip(prof["height"], prof["ground"], strict=True)) >= 12 - 0.1
    assert prof["keyframe_above_ground"] == pytest.approx([15, 30, 40, 35], abs=0.1)


def test_watch_terrain_gives_a_shot_a_model_and_without_it_the_ground_is_flat(tmp_path):
    shot = tmp_path / "flat.yaml"
    shot.write_text(FLAT)
    flat = _published(shot)["profile"]
    assert not flat["amsl"] and set(flat["ground"]) == {0.0} and flat["passed"] == []
    over = _published(shot, terrain=str(TILE))["profile"]
    assert over["amsl"] and over["model"] == TILE.name
    assert max(over["ground"]) - min(over["ground"]) > 5  # the hill west of the field
