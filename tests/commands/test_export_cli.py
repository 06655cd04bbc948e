"""`wyfiwyg export` end to end: shot and plan inputs, exit codes, nothing written on failure."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from wyfiwyg_cli.base.fileio import write_json_atomic
from wyfiwyg_cli.cli import app

SHOT = """version: 1
name: little reveal
{origin}
limits: {{max_altitude: 60, fence: [[-30, -40], [40, -40], [40, 30], [-30, 30]]}}
keyframes:
  - {{position: [0, -30, 3], heading: 0, pitch: 0}}
  - {{position: [0, -20, 15], heading: 10, pitch: -15, hold: 1.5}}
  - {{position: [20, 0, 25], heading: -30, pitch: -30, time: 12}}
"""
ORIGIN_LINE = "origin: {lat: 41.9022, lon: 12.4539, alt: 30}"


def run(*args):
    return CliRunner().invoke(app, ["export", *map(str, args)])


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from wyfiwyg_cli.optimiser.planfile import load_shot_or_plan, plan_to_dict

    d = tmp_path_factory.mktemp("export")
    shot = d / "reveal.yaml"
    shot.write_text(SHOT.format(origin=ORIGIN_LINE))
    bare = d / "bare.yaml"
    bare.write_text(SHOT.format(origin=""))
    plan = d / "reveal.plan.json"
    write_json_atomic(plan, plan_to_dict(load_shot_or_plan(shot)))
    return {"shot": shot, "bare": bare, "plan": plan, "dir": d}


def test_shot_and_plan_give_the_same_mission(files):
    a, b = files["dir"] / "a.waypoints", files["dir"] / "b.waypoints"
    ra = run(files["shot"], "--format", "wpl", "-o", a, "--json", "--accept-timing")
    rb = run(files["plan"], "--format", "wpl", "-o", b, "--json", "--accept-timing")
    assert ra.exit_code == 0 and rb.exit_code == 0, ra.stderr + rb.stderr
    sa, sb = json.loads(ra.stdout), json.loads(rb.stdout)
    assert sa["waypoints"] == sb["waypoints"] >= 3
    assert sa["max_deviation_m"] == pytest.approx(sb["max_deviation_m"], abs=1e-6)
    assert [k for k in sa if "deviation" in k] == ["max_deviation_m", "max_deviation_deg"]
    # ArduPilot's waypoints are those of the tolerances, or of a multiple that its engine flies better
    assert sa["tolerance_m"] / 1.0 == sa["tolerance_deg"] / 3.0 >= 1.0
    assert sa["max_deviation_m"] <= sa["tolerance_m"] and sa["max_deviation_deg"] <= sa["tolerance_deg"]
    assert sa["written"]
    assert a.read_text().startswith("QGC WPL 110\n")
    assert f"wrote {a}" in ra.stderr


@pytest.mark.parametrize("fmt,suffix", [("qgc-plan", ".plan"), ("litchi", ".litchi.csv"), ("dji-kmz", ".kmz"),
                                        ("kml", ".kml"), ("geojson", ".geojson"), ("csv", ".csv")])
def test_every_format_writes_its_default_name(files, fmt, suffix, monkeypatch):
    monkeypatch.chdir(files["dir"])
    r = run(files["plan"], "--format", fmt, "--accept-timing")
    assert r.exit_code == 0, r.stderr
    assert (files["dir"] / f"reveal{suffix}").stat().st_size > 200


def test_geographic_format_without_origin_is_exit_2(files):
    out = files["dir"] / "bare.kml"
    r = run(files["bare"], "--format", "kml", "-o", out)
    assert r.exit_code == 2 and "--origin LAT,LON,ALT" in r.stderr and not out.exists()
    r = run(files["bare"], "--format", "csv", "-o", files["dir"] / "bare.csv")
    assert r.exit_code == 0, r.stderr
    r = run(files["bare"], "--format", "kml", "-o", out, "--origin", "41.9,12.45,30")
    assert r.exit_code == 0 and "<coordinates>12.45" in out.read_text()


def test_unreachable_tolerance_is_exit_3_and_keeps_the_old_file(files):
    out = files["dir"] / "capped.csv"
    out.write_text("a good old mission\n")
    r = run(files["plan"], "--format", "litchi", "-o", out, "--max-waypoints", "2", "--json")
    assert r.exit_code == 3
    summary = json.loads(r.stdout)
    assert summary["within_tolerance"] is False and summary["written"] is False
    assert summary["max_deviation_m"] > 1.0 or summary["max_deviation_deg"] > 3.0
    assert "not written" in r.stderr and "--max-waypoints" in r.stderr
    assert out.read_text() == "a good old mission\n"


@pytest.mark.parametrize("args,words", [
    (["--format", "shapefile"], "--format: expected one of"),
    (["--format", "wpl", "--firmware", "inav"], "--firmware"),
    (["--format", "wpl", "--origin", "north"], "--origin"),
    (["--format", "wpl", "--tolerance-m", "0"], "--tolerance-m and --tolerance-deg: expected finite numbers > 0"),
    (["--format", "wpl", "--tolerance-m", "inf"], "--tolerance-m and --tolerance-deg: expected finite numbers > 0"),
])
def test_bad_options_are_exit_2(files, args, words):
    r = run(files["plan"], *args, "-o", files["dir"] / "never")
    assert r.exit_code == 2 and words in r.stderr and "Traceback" not in r.stderr
    assert not (files["dir"] / "never").exists()


def test_output_never_overwrites_the_input(files):
    before = files["plan"].read_text()
    r = run(files["plan"], "--format", "csv", "-o", files["plan"])
    assert r.exit_code == 2 and "overwrite the input" in r.stderr
    assert files["plan"].read_text() == before


def test_px4_mission_has_no_condition_yaw(files):
    out = files["dir"] / "px4.plan"
    r = run(files["plan"], "--format", "qgc-plan", "--firmware", "px4", "--end", "rtl", "-o", out, "--accept-timing")
    assert r.exit_code == 0, r.stderr
    mission = json.loads(out.read_text())["mission"]
    commands = [i["command"] for i in mission["items"]]
    assert mission["firmwareType"] == 12 and 115 not in commands and commands[-1] == 20
    assert json.loads(out.read_text())["geoFence"]["polygons"]


@pytest.mark.slow
def test_ardupilot_export_predicts_the_flight_for_the_given_parameters(tmp_path):
    """ArduCopter's default WPNAV_JERK of 1 m/s^3 cannot keep an orbit's pace; the parameters the
    export suggests can, on the engine model (fly sets them itself)."""
    orbit = tmp_path / "orbit.plan"
    from tests.conftest import SHOTS_DIR

    shot = SHOTS_DIR / "orbit.yaml"
    r = run(shot, "--vehicle", "sitl-copter", "--format", "qgc-plan", "-o", orbit, "--json", "--accept-timing")
    assert r.exit_code == 0, r.stderr
    slow = json.loads(r.stdout)
    missed = slow["predicted"]
    assert (missed["position_rms_m"] > 1.0 or abs(missed["duration_error"]) > 0.05)
    assert slow["suggested_params"]["WPNAV_JERK"] == 10.0
    parm = tmp_path / "fast.parm"
    parm.write_text("# as fly sets them\n" + "\n".join(f"{k},{v}" for k, v in slow["suggested_params"].items()))
    r = run(shot, "--vehicle", "sitl-copter", "--format", "qgc-plan", "-o", orbit, "--json", "--params", parm,
            "--accept-timing")
    fast = json.loads(r.stdout)
    assert abs(fast["predicted"]["duration_error"]) < 0.05 and fast["predicted"]["position_rms_m"] < 1.5
    assert fast["suggested_params"] == {}
    parm.write_text("WPNAV_JERK ten\n")
    r = run(shot, "--format", "qgc-plan", "-o", orbit, "--params", parm)
    assert r.exit_code == 2 and f"{parm}:1:12: WPNAV_JERK: expected a number" in r.stderr
