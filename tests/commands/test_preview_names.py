"""Issue 23 item 5: one naming rule for every output of a plan (a stem's dots are kept)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from tests.commands.test_preview_cli import write_shot
from wyfiwyg_cli.base.fileio import output_path
from wyfiwyg_cli.cli import app


def test_output_path_appends_its_ending_to_a_dotted_stem(tmp_path):
    assert output_path(tmp_path, "a.retimed", ".mp4") == tmp_path / "a.retimed.mp4"
    assert output_path(tmp_path, "a", ".sheet.png") == tmp_path / "a.sheet.png"


def test_a_plan_and_its_retimed_plan_each_get_their_own_video(tmp_path):
    shot = write_shot(tmp_path / "a.yaml")
    plans = [tmp_path / "a.plan.json", tmp_path / "a.retimed.plan.json"]
    for plan in plans:
        r = CliRunner().invoke(app, ["plan", str(shot), "-o", str(plan)])
        assert r.exit_code == 0, r.stderr
    r = CliRunner().invoke(app, ["preview", *map(str, plans), "--out-dir", str(tmp_path / "out"), "--dpi", "20",
                                 "--video", "--fps", "2", "--width", "64", "--json"])
    assert r.exit_code == 0, r.stderr
    files = json.loads(r.stdout)["files"]
    out = tmp_path / "out"
    by_kind = {}
    for f in files:
        by_kind.setdefault(f["kind"], []).append(f["path"])
    assert by_kind["video"] == [str(out / "a.mp4"), str(out / "a.retimed.mp4")]
    assert by_kind["contact"] == [str(out / "a.contact.png"), str(out / "a.retimed.contact.png")]
    assert by_kind["kml"] == [str(out / "a.tour.kml"), str(out / "a.retimed.tour.kml")]
    assert by_kind["sheet"] == [str(out / "a+a.retimed.sheet.png")]
    assert all((out / p).exists() for p in ("a.mp4", "a.retimed.mp4"))
