"""import-flight and compare on logs a real ArduCopter wrote (SITL, V4.7.0-dev, a servo gimbal:
MNT1_TYPE 1): trimmed copies in tests/data/sitl, re-created by tests/data/sitl/trim.py from
shared/data/ardupilot-sitl, whose README says how they were flown."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT, TESTS
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.recordings import load_recording, read_track
from wyfiwyg_cli.recordings.deviation import deviation, summary
from wyfiwyg_cli.shotfile.load import load_shot

DATA = TESTS / "data" / "sitl"
ORBIT_LOG = DATA / "orbit-stream-gcs.trimmed.tlog"
BIN_LOGS = [DATA / "stream-guided.trimmed.BIN", DATA / "mission-auto.trimmed.BIN"]
ORBIT_SHOT = ROOT / "shots" / "orbit.yaml"
ORBIT_RADIUS = 40.0  # m, of shots/orbit.yaml around the lighthouse at (0, 0)


def test_the_trimmed_logs_stay_small():
    assert sum(p.stat().st_size for p in [ORBIT_LOG, *BIN_LOGS]) < 2e6


@pytest.mark.parametrize("log", [ORBIT_LOG, *BIN_LOGS], ids=lambda p: p.name)
def test_import_flight_of_a_real_log(tmp_path, log):
    out = tmp_path / "flown.yaml"
    r = CliRunner().invoke(app, ["import-flight", str(log), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.stderr
    assert "servo mount (MNT1_TYPE 1)" in r.stderr  # named by the log, or inferred from the tlog
    s = json.loads(r.stdout)
    shot = load_shot(out)
    assert len(shot.keyframes) == s["keyframes"] >= 20
    where = np.array([k.position for k in shot.keyframes])
    assert where[0, 2] < 1.0 and 10.0 < where[:, 2].max() < 40.0  # from the ground up to the shot
    assert np.abs(where[:, :2]).max() < 50.0  # metres from the take-off point, not a frame mix-up


@pytest.fixture(scope="module")
def orbit():
    """The orbit's plan as it was flown: its times filled in at distance / cruise_speed (49.0 s), the
    rule before filled-in times counted the speeding up from rest and the stop (now 50.8 s)."""
    shot = load_shot(ORBIT_SHOT)
    steps = np.linalg.norm(np.diff([k.position for k in shot.keyframes], axis=0), axis=1)
    traj = plan_shot(shot.with_times(np.r_[0.0, np.cumsum(steps / shot.vehicle.cruise_speed)])).trajectory
    rec = load_recording(str(ORBIT_LOG), origin=shot.origin)
    return traj, rec, summary(deviation(traj, rec), traj, rec)


def test_the_orbit_flies_round_the_lighthouse(orbit):
    traj, rec, s = orbit
    during = (rec.t >= s["offset_s"] - rec.log_start) & (rec.t <= s["offset_s"] - rec.log_start + traj.duration)
    east, north = rec.position[during, 0], rec.position[during, 1]
    # The circle that fits best (least squares of e^2 + n^2 = 2 a e + 2 b n + c) is round the tower.
    (a, b, c), *_ = np.linalg.lstsq(np.column_stack([2 * east, 2 * north, np.ones_like(east)]), east**2 + north**2)
    assert math.hypot(a, b) < 1.0 and math.sqrt(c + a * a + b * b) == pytest.approx(ORBIT_RADIUS, abs=1.0)
    assert np.abs(np.hypot(east, north) - ORBIT_RADIUS).max() < 5.0  # as the plan: 37.8 to 43.5 m
    turned = np.unwrap(np.arctan2(east, north))
    assert math.degrees(abs(turned[-1] - turned[0])) > 350.0


def test_compare_the_orbit_with_its_plan(orbit):
    """Measured: position 0.35 m, path 0.27 m, heading 2.9 deg, pitch 0.56 deg rms. Read as the
    earth-frame angles they are not, the servo's angles gave pitch 5.1 deg rms. The heading is the
    optical axis's: a servo mount has no roll axis here, so the vehicle's roll in the orbit's
    sideways flight swings the tilted camera by up to 6 deg (adding the yaw angles gave 1.2)."""
    _, _, s = orbit
    assert "servo mount" in s["angle_source"]
    assert s["coverage"] == pytest.approx(1.0)
    assert s["position_error_m"]["rms"] < 0.6
    assert s["path_distance_m"]["rms"] < 0.5
    assert s["heading_error_deg"]["rms"] < 3.5
    assert s["pitch_error_deg"]["rms"] < 1.5
    assert s["duration_s"]["ratio"] == pytest.approx(1.0, abs=0.05)


def _mount_log(path: Path) -> np.ndarray:
    """MNT of the first mount: TimeUS (s), DPitch (the commanded earth-frame pitch), Pitch (deg)."""
    from pymavlink import DFReader

    log = DFReader.DFReader_binary(str(path))
    rows = []
    while (m := log.recv_match(type=["MNT"])) is not None:
        if m.I == 0:
            rows.append([m.TimeUS * 1e-6, m.DPitch, m.Pitch])
    return np.array(rows)


@pytest.mark.parametrize("log", BIN_LOGS, ids=lambda p: p.name)
def test_the_camera_pitch_is_the_commanded_earth_frame_pitch(log):
    """The servo mount logs body-frame angles (MNT.Pitch = MNT.DPitch - ATT.Pitch); composed with the
    vehicle's attitude they are the pitch ArduPilot was told to hold, to the 0.3 deg rms (1.3 deg at
    13 deg of roll) that its lean compensation, by adding angles, and the missing roll servo leave.
    Measured: 0.29 and 0.04 deg rms."""
    track = read_track(str(log))
    mnt = _mount_log(log)
    commanded = np.interp(track.t, mnt[:, 0], mnt[:, 1])
    body_frame = np.interp(track.t, mnt[:, 0], mnt[:, 2])
    err = np.degrees(track.pitch_rad) - commanded
    assert np.sqrt(np.mean(err**2)) < 0.4 and np.abs(err).max() < 1.5
    assert np.sqrt(np.mean((body_frame - commanded) ** 2)) > 2.0  # what reading MNT.Pitch as the camera's gave


def test_the_mission_flew_the_streamed_path_at_half_the_pace(tmp_path):
    """The two .BIN logs flew one shot, streamed in GUIDED and as a mission in AUTO; its plan is not
    here, but the streamed flight, imported and planned, stands in for it. Against it the mission
    starts where it did (take-off, 3.9 s into both logs) and keeps to the path, but takes twice as
    long. Measured: start 3.86 s, path 0.31 m rms, 49.6 s for 24.9 s."""
    stream, mission = BIN_LOGS
    cli = CliRunner()
    assert cli.invoke(app, ["import-flight", str(stream), "-o", str(tmp_path / "s.yaml")]).exit_code == 0
    assert cli.invoke(app, ["plan", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "s.plan.json")]).exit_code == 0
    r = cli.invoke(app, ["compare", str(tmp_path / "s.plan.json"), str(mission), "--json"])
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["offset_s"] == pytest.approx(3.9, abs=0.3)
    assert s["path_distance_m"]["rms"] < 0.5
    assert s["duration_s"]["ratio"] == pytest.approx(2.0, abs=0.1)
