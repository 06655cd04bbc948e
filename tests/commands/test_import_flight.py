"""`wyfiwyg import-flight`: files of every format become valid shots whose keyframes are the
recording's poses at their times; planning them keeps the positions close."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tests import recording_files as rf
from tests.recordings.test_recordings import SUFFIX, WRITERS, wrapped_deg
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.recordings.to_shot import turns
from wyfiwyg_cli.shotfile.load import load_shot, unwrap_headings
from wyfiwyg_cli.shotfile.pace import CRUISE_ACCEL_FRACTION


def run(*args):
    return CliRunner().invoke(app, ["import-flight", *map(str, args)])


def truth_at(truth: rf.Poses, times: np.ndarray):
    pos = np.column_stack([np.interp(times, truth.t, truth.position[:, i]) for i in range(3)])
    return pos, np.interp(times, truth.t, truth.heading_rad), np.interp(times, truth.t, truth.pitch_rad)


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_import_every_format(tmp_path, fmt):
    truth = rf.orbit_flight(duration=40.0)
    log = WRITERS[fmt](tmp_path / f"flight{SUFFIX[fmt]}", truth)
    out = tmp_path / "shot.yaml"
    r = run(log, "-o", out, "--origin", f"{rf.ORIGIN.lat},{rf.ORIGIN.lon},{rf.ORIGIN.alt}", "--json")
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["format"] == fmt and summary["output"] == str(out)
    assert f"wrote {out}" in r.stderr
    shot = load_shot(out)
    assert shot.origin.lat == pytest.approx(rf.ORIGIN.lat) and shot.origin.alt == pytest.approx(rf.ORIGIN.alt)
    times = shot.times
    np.testing.assert_allclose(times[:-1], np.arange(len(times) - 1) * 1.0)  # every 1 s, then the end
    pos, heading, pitch = truth_at(truth, times + summary["log_start_s"])
    np.testing.assert_allclose(np.array([k.position for k in shot.keyframes]), pos, atol=0.02)
    kh = np.array([k.heading_rad for k in shot.keyframes])
    assert wrapped_deg(kh - heading).max() < 0.1
    # unwrapped the same way: the shot turns as the camera did, not just to the same compass points
    assert np.degrees(np.abs(np.diff(kh) - np.diff(heading))).max() < 0.1
    np.testing.assert_allclose(np.degrees([k.pitch_rad for k in shot.keyframes]), np.degrees(pitch), atol=0.1)
    text = out.read_text()
    assert text.startswith("# Imported by wyfiwyg") and str(log) in text.splitlines()[0]


def test_adaptive_puts_keyframes_where_the_motion_bends(tmp_path):
    t = np.arange(0.0, 30.0, 0.1)
    # straight east at 5 m/s for 15 s, then a sharp turn north
    east = np.where(t < 15, 5 * t, 75.0)
    north = np.where(t < 15, 0.0, 5 * (t - 15))
    poses = rf.Poses(
        t,
        np.column_stack([east, north, np.full_like(t, 20.0)]),
        np.zeros_like(t),
        np.zeros_like(t),
        np.zeros_like(t),
    )
    log = rf.write_csv(tmp_path / "bend.csv", poses)
    r = run(log, "-o", tmp_path / "a.yaml", "--adaptive", "--json")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "a.yaml")
    np.testing.assert_allclose(shot.times, [0.0, 15.0, 29.9], atol=1e-9)
    np.testing.assert_allclose(shot.keyframes[1].position, [75.0, 0.0, 20.0], atol=1e-3)
    assert json.loads(r.stdout)["sampling"] == "adaptive"


def test_fast_spin_writes_turns_and_splits_full_circles(tmp_path):
    t = np.arange(0.0, 6.0, 0.05)
    heading = np.radians(-250.0) * t  # counter-clockwise, 250 deg/s: 250 deg per 1 s keyframe
    heading[t > 4] = heading[t > 4][0] + np.radians(400.0) * (t[t > 4] - t[t > 4][0])  # then clockwise
    poses = rf.Poses(
        t, np.column_stack([t, np.zeros_like(t), np.full_like(t, 10.0)]), heading, np.zeros_like(t), heading
    )
    log = rf.write_csv(tmp_path / "spin.csv", poses)
    r = run(log, "-o", tmp_path / "s.yaml", "--interval", "2")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "s.yaml")
    kh = np.array([k.heading_rad for k in shot.keyframes])
    want = np.interp(shot.times, t, heading)
    assert np.degrees(np.abs((kh - kh[0]) - (want - want[0]))).max() < 0.1
    assert "turn: ccw" in (tmp_path / "s.yaml").read_text()
    assert np.degrees(np.abs(np.diff(kh))).max() < 360.0


@pytest.mark.parametrize("delta", [-359.0, -200.0, -180.0, -90.0, 0.0, 90.0, 180.0, 200.0, 359.0])
def test_turns_make_the_shot_rule_reproduce_the_change(delta):
    written = np.array([350.0, (350.0 + delta) % 360.0])
    turn = turns(written, np.array([delta]))
    got = unwrap_headings(np.radians(written), turn)
    assert math.degrees(got[1] - got[0]) == pytest.approx(delta, abs=1e-6)
    assert (turn[1] is not None) == (abs(delta) > 180.0 or delta == -180.0)


def test_limits_contain_the_recording_and_warn_above_120_m(tmp_path):
    truth = rf.orbit_flight(duration=40.0, altitude=140.0, climb=30.0)
    log = rf.write_csv(tmp_path / "high.csv", truth)
    r = run(log, "-o", tmp_path / "h.yaml")
    assert r.exit_code == 0, r.stderr
    assert "warning:" in r.stderr and "above 120 m" in r.stderr and "140.0 m" in r.stderr
    shot = load_shot(tmp_path / "h.yaml")
    assert shot.limits.max_altitude >= 140.0 and shot.limits.min_altitude <= 0.0
    assert shot.limits.max_distance * math.cos(math.pi / 16) >= np.hypot(*truth.position[:, :2].T).max()
    assert "# Warning: the recording went above 120 m" in (tmp_path / "h.yaml").read_text()


def test_tight_raises_the_position_weight(tmp_path):
    log = rf.write_csv(tmp_path / "f.csv", rf.orbit_flight(duration=15.0))
    assert run(log, "-o", tmp_path / "t.yaml", "--tight").exit_code == 0
    assert run(log, "-o", tmp_path / "n.yaml").exit_code == 0
    assert (
        load_shot(tmp_path / "t.yaml").weights.position
        == 10 * load_shot(tmp_path / "n.yaml").weights.position
    )


def test_cleaning_is_reported(tmp_path):
    truth = rf.orbit_flight(duration=30.0)
    truth.position[200:203, 0] += 40.0
    log = rf.write_tlog(tmp_path / "g.tlog", truth)
    r = run(log, "-o", tmp_path / "g.yaml", "--json")
    assert r.exit_code == 0, r.stderr
    assert re.search(r"g.tlog: note: dropped 3 samples that jump 4\d m in 0.1 s", r.stderr)
    assert "before take-off" in r.stderr
    notes = json.loads(r.stdout)["notes"]
    assert any("jump" in n for n in notes)
    assert "# Cleaned: dropped 3 samples that jump" in (tmp_path / "g.yaml").read_text()


def test_start_end_and_default_output(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rf.write_csv(tmp_path / "walk.csv", rf.orbit_flight(duration=30.0))
    r = run("walk.csv", "--start", "10", "--end", "20", "--interval", "2.5")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "walk.yaml")
    np.testing.assert_allclose(shot.times, [0, 2.5, 5, 7.5, 10], atol=1e-9)
    # the default name never replaces a shot that is there; an -o the user gives does
    before = (tmp_path / "walk.yaml").read_bytes()
    r = run("walk.csv", "--interval", "5")
    assert r.exit_code == 2 and "walk.yaml: exists; give -o walk.yaml" in r.stderr
    assert (tmp_path / "walk.yaml").read_bytes() == before
    assert run("walk.csv", "--interval", "5", "-o", "walk.yaml").exit_code == 0


def test_litchi_mission_times_filled_in(tmp_path):
    enu = np.array([[0.0, 0.0, 10.0], [40.0, 0.0, 20.0], [40.0, 40.0, 20.0]])
    log = rf.write_litchi(tmp_path / "m.csv", enu, [0, 90, 180], [-10, -30, -45], stay_ms=[0, 3000, 0])
    r = run(log, "-o", tmp_path / "m.yaml")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "m.yaml")
    assert not any(k.time_given for k in shot.keyframes[1:])
    assert shot.keyframes[1].hold == pytest.approx(3.0)
    # filled in at cruise pace, from rest to the hold: with the time to speed up and to stop
    veh = shot.vehicle
    ramps = veh.cruise_speed / (CRUISE_ACCEL_FRACTION * veh.max_horizontal_force / veh.mass)
    assert shot.times[1] == pytest.approx(math.dist(enu[0], enu[1]) / veh.cruise_speed + ramps, rel=0.01)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--interval", "0.1"], "--interval: expected at least 0.2 s"),
        (["--start", "5", "--end", "2"], "--end: expected a time after --start"),
        (["--format", "kml"], "--format: expected one of"),
        (["--origin", "91,0,0"], "--origin: expected LAT,LON"),
        (["--vehicle", "zeppelin"], "--vehicle: expected a profile name"),
    ],
)
def test_bad_options_exit_2(tmp_path, args, message):
    log = rf.write_csv(tmp_path / "f.csv", rf.orbit_flight(duration=5.0))
    r = run(log, "-o", tmp_path / "x.yaml", *args)
    assert r.exit_code == 2 and message in r.stderr, r.stderr
    assert not (tmp_path / "x.yaml").exists()


def test_broken_logs_exit_2_without_traceback(tmp_path):
    truth = rf.orbit_flight(duration=10.0)
    data = rf.write_tlog(tmp_path / "t.tlog", truth).read_bytes()
    (tmp_path / "cut.tlog").write_bytes(data[:25])
    (tmp_path / "none.txt").write_text("just some notes\n")
    (tmp_path / "short.csv").write_text("t,east,north,up,heading\n0,0,0,0,0\n0.1,0,0,0,0\n")
    os_a = rf.write_tlog(
        tmp_path / "a.tlog",
        rf.Poses(truth.t[:1], truth.position[:1], truth.heading_rad[:1], truth.pitch_rad[:1],
                 truth.body_heading_rad[:1]),
    )
    for name, message in [
        ("cut.tlog", "no position messages"),
        ("none.txt", "unrecognised flight log format"),
        ("short.csv", "fewer than two usable samples"),
        (os_a.name, "fewer than two usable"),
        ("missing.tlog", "no such file"),
    ]:
        r = run(tmp_path / name, "-o", tmp_path / "o.yaml")
        assert r.exit_code == 2, (name, r.stderr)
        assert message in r.stderr and "Traceback" not in r.stderr, (name, r.stderr)
    assert not (tmp_path / "o.yaml").exists()


def test_planning_the_imported_shot_keeps_the_positions(tmp_path):
    from wyfiwyg_cli.optimiser.planner import plan_shot

    truth = rf.orbit_flight(duration=40.0)
    log = rf.write_ulog(tmp_path / "f.ulg", truth)
    r = run(log, "-o", tmp_path / "p.yaml", "--json")
    assert r.exit_code == 0, r.stderr
    start = json.loads(r.stdout)["log_start_s"]
    result = plan_shot(load_shot(tmp_path / "p.yaml"))
    assert result.summary["max_position_error_m"] < 0.5
    assert result.summary["max_heading_error_deg"] < 3.0
    pose = result.trajectory.sample(10.0)
    want = truth_at(truth, pose.t + start)[0]
    assert np.linalg.norm(pose.position - want, axis=1).max() < 1.0  # between keyframes too


def test_commands_are_listed_in_help():
    r = CliRunner().invoke(app, ["--help"])
    assert r.exit_code == 0 and "import-flight" in r.stdout and "compare" in r.stdout
    r = CliRunner().invoke(app, ["import-flight", "--help"])
    assert "--adaptive" in r.stdout and "--tight" in r.stdout


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-340.0, 340.0), min_size=1, max_size=12), st.floats(0.0, 359.9))
# An exact half turn counterclockwise whose written headings differ by 180 plus a rounding bit.
@example(deltas=[1.125, 1.78125, -1.96875, -180.0], start=255.34375)
def test_written_headings_and_turns_reproduce_any_camera_turns(deltas, start):
    """Whatever the camera did between keyframes (short of a full circle), the shot file says it."""
    from wyfiwyg_cli.recordings.to_shot import ImportOptions, recording_to_shot
    from wyfiwyg_cli.recordings.track import Recording

    n = len(deltas) + 1
    heading = np.radians(start + np.concatenate([[0.0], np.cumsum(deltas)]))
    rec = Recording(
        file="walk.csv",
        format="csv",
        t=np.arange(n, dtype=float),
        position=np.column_stack([np.arange(n) * 2.0, np.zeros(n), np.full(n, 10.0)]),
        heading_rad=heading,
        pitch_rad=np.zeros(n),
        origin=None,
        angle_source="test",
    )
    shot = load_shot("walk.yaml", text=recording_to_shot(rec, ImportOptions()).text)
    got = np.array([k.heading_rad for k in shot.keyframes])
    want = np.interp(shot.times, rec.t, heading)  # keyframes added inside turns of 300 deg or more
    np.testing.assert_allclose(np.degrees(got - got[0]), np.degrees(want - want[0]), atol=0.02)


def test_a_recording_too_short_for_two_keyframes_exits_2(tmp_path):
    log = tmp_path / "blip.csv"
    log.write_text("t,east,north,up,heading\n0,0,0,5,0\n0.1,0.2,0,5,0\n")
    r = run(log, "-o", tmp_path / "b.yaml")
    assert r.exit_code == 2 and "fewer than two usable samples" in r.stderr and "0.10 s" in r.stderr
