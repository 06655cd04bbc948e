"""`preview --terrain` for a shot, a plan's own recorded model, and a changed model refused (exit 2)."""

from __future__ import annotations

import json
import shutil

from tests.conftest import SHOTS_DIR, run_cli
from tests.watch.test_watch_ground import FLAT, TILE


def test_preview_terrain_draws_a_shot_over_the_model(tmp_path):
    shot = tmp_path / "flat.yaml"
    shot.write_text(FLAT)
    r = run_cli("preview", shot, "--terrain", TILE, "--out-dir", tmp_path / "out", "--dpi", "20", "--json")
    assert r.exit_code == 0, r.stderr
    assert {f["kind"] for f in json.loads(r.stdout)["files"]} == {"sheet", "contact", "kml"}


def test_a_plans_own_model_is_used_and_a_changed_one_refused(tmp_path):
    shot = tmp_path / "hillside.yaml"
    shutil.copy(SHOTS_DIR / "hillside.yaml", shot)
    (tmp_path / "terrain").mkdir()
    tile = tmp_path / "terrain" / TILE.name
    shutil.copy(TILE, tile)
    plan = tmp_path / "hillside.plan.json"
    assert run_cli("plan", shot, "-o", plan).exit_code == 0
    r = run_cli("preview", plan, "--out-dir", tmp_path / "out", "--dpi", "20")
    assert r.exit_code == 0, r.stderr
    with tile.open("ab") as fh:  # the model changes after the plan was made
        fh.write(b"\0")
    r = run_cli("preview", plan, "--out-dir", tmp_path / "out2", "--dpi", "20")
    assert r.exit_code == 2 and "terrain" in r.stderr and "not the one the plan was made on" in r.stderr
    assert not (tmp_path / "out2" / "hillside.sheet.png").exists()
