"""compare and import-flight on logs PX4's own firmware wrote (PX4 SITL with SIH, PX4 main 254f4515e6,
MNT_MODE_IN 4, MNT_MODE_OUT 0, MNT_DO_STAB 1): trimmed copies in tests/data/px4 of flights of
shots/dolly_facade.yaml planned for px4-sih, streamed and flown as a mission by tests/sitl/px4.py
(PX4's ULogs and fly's tlogs), and of the gimbal probe, re-created by
`tests/data/px4/trim.py --px4-dir PATH`; its README says what each is."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from tests.conftest import TESTS
from tests.data.px4.gimbal_probe import SEGMENTS
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.recordings import read_track

DATA = TESTS / "data" / "px4"
PLAN = DATA / "dolly_facade.plan.json"
STREAM = {kind: DATA / f"dolly_facade-stream.trimmed.{kind}" for kind in ("ulg", "tlog")}
MISSION = {kind: DATA / f"dolly_facade-mission.trimmed.{kind}" for kind in ("ulg", "tlog")}
PROBE = DATA / "gimbal-probe.trimmed.ulg"
LOGS = [*STREAM.values(), *MISSION.values(), PROBE]
MNT_MIN_PITCH = -45.0  # deg, the SITL's default: where PX4's outputs stop


def _compare(log) -> dict:
    r = CliRunner().invoke(app, ["compare", str(PLAN), str(log), "--json"])
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


def test_the_trimmed_logs_stay_small():
    assert all(p.stat().st_size < 400_000 for p in LOGS)
    assert sum(p.stat().st_size for p in LOGS) < 2e6


@pytest.mark.parametrize("log", [*STREAM.values(), *MISSION.values()], ids=lambda p: p.name)
def test_import_flight_of_a_real_px4_log(tmp_path, log):
    from wyfiwyg_cli.shotfile.load import load_shot

    out = tmp_path / "flown.yaml"
    r = CliRunner().invoke(app, ["import-flight", str(log), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.stderr
    shot = load_shot(out)
    where = np.array([k.position for k in shot.keyframes])
    assert len(shot.keyframes) >= 10
    # dolly_facade: from the take-off point to 15 m in front of the facade (north -15), 45 m either
    # side of it, 12 to 12.5 m up. Measured: east -44.9 to 45.0, north -15.5, up 12.6.
    assert where[0, 2] < 1.0
    assert where[:, 0].min() == pytest.approx(-45.0, abs=3.0) and where[:, 0].max() == pytest.approx(45.0, abs=3.0)
    assert where[:, 1].min() == pytest.approx(-15.0, abs=1.0)
    assert where[:, 2].max() == pytest.approx(12.5, abs=1.0)


@pytest.mark.parametrize("log", STREAM.values(), ids=lambda p: p.suffix)
def test_compare_the_streamed_dolly_on_px4(log):
    """Measured (ULog, tlog): position 0.68 and 0.74 m rms (peaks 1.08 and 1.17), path 0.19 and 0.20 m
    rms, 26.3 and 26.2 s flown of 26.4 s planned; an earlier flight of the same code 0.42 m rms. Before
    the stream fed PX4's controller forward it was 1.1 m rms, and a flight that overshot the dolly's
    end never settled within 1 m of it (no flown duration)."""
    s = _compare(log)
    assert s["coverage"] > 0.95
    assert s["position_error_m"]["rms"] < 1.0 and s["position_error_m"]["max"] < 1.5
    assert s["path_distance_m"]["rms"] < 0.4
    ratio = s["duration_s"]["ratio"]
    assert ratio is None or ratio == pytest.approx(1.0, abs=0.05)


def test_the_ulog_camera_is_what_px4_commanded_its_gimbal():
    """PX4 levelled the camera itself (MNT_DO_STAB 1): its outputs are the vehicle's lean taken out of
    the angles fly asked, which read as a yaw-roll-pitch gimbal's joints give the plan's camera back.
    Measured: heading 0.25, pitch 0.26 deg rms (an earlier flight: 0.18 and 0.30; read as ZYX Euler
    angles its heading was 2.0 deg rms, composed with the vehicle's heading only its pitch 2.4)."""
    s = _compare(STREAM["ulg"])
    assert "gimbal_controls" in s["angle_source"] and "MNT_DO_STAB 1" in s["angle_source"]
    assert s["heading_error_deg"]["rms"] < 0.6 and s["pitch_error_deg"]["rms"] < 0.6


def _on_common_times(a, b):
    t = np.arange(max(a.t[0], b.t[0]), min(a.t[-1], b.t[-1]), 0.1)
    return [np.interp(t, x.t, np.unwrap(getattr(x, k))) for x in (a, b) for k in ("heading_rad", "pitch_rad")]


def test_the_ulog_and_the_tlog_see_the_same_camera():
    """Both logs are timed by PX4's boot clock: the camera read from the ULog's commanded outputs
    (body-frame, composed with the vehicle's attitude) and from the tlog's GIMBAL_DEVICE_ATTITUDE_STATUS
    (to the horizon, the setpoint) agree. Measured: pitch within 1.06 deg (0.32 rms), heading 0.17 deg
    rms, 0.53 max."""
    ulog, tlog = read_track(str(STREAM["ulg"])), read_track(str(STREAM["tlog"]))
    uh, up, th, tp = _on_common_times(ulog, tlog)
    assert len(uh) > 400
    assert np.degrees(np.abs(up - tp)).max() < 1.5
    assert np.degrees(np.sqrt(np.mean((uh - th) ** 2))) < 0.6
    assert np.degrees(np.abs(up).max()) > 5.0  # the camera pitched down, as asked


@pytest.mark.parametrize("log", MISSION.values(), ids=lambda p: p.suffix)
def test_px4_s_mission_engine_flies_the_path_in_its_own_time(log):
    """PX4 flew the dolly's 16 waypoints on the path but took 37.1 s of the 26.4 planned (fly's
    `mission limits` check passed, and it predicts no PX4 timing yet), so at equal shot time it was far
    behind. The camera stayed level, or body-fixed in the servo reading: PX4's gimbal denied every
    mission gimbal item ("GIMBAL_MANAGER_PITCHYAW from 1/1 denied, in control: 0/0", the navigator not
    being its primary). Measured (ULog, tlog): path 0.20 and 0.18 m rms, position 13.7 and 5.8 m rms
    (the tlog ends with fly, before the vehicle settled: compare fits its start differently), pitch
    6.1 and 5.6 deg rms."""
    s = _compare(log)
    assert s["path_distance_m"]["rms"] < 0.4
    assert s["position_error_m"]["rms"] > 3.0
    assert s["pitch_error_deg"]["rms"] > 4.0
    if log.suffix == ".ulg":
        assert s["duration_s"]["ratio"] == pytest.approx(1.40, abs=0.1)


def test_the_gimbal_probe_reads_back_the_angles_asked():
    """On the ground, PX4's gimbal asked pitch -30 / yaw 20 deg, then -60 / -40 (yaw from the nose):
    read from gimbal_controls, the camera holds -30 deg and the vehicle's heading + 20, then stops at
    MNT_MIN_PITCH -45 and heading - 40."""
    track = read_track(str(PROBE))
    heading, pitch = np.degrees(np.unwrap(track.heading_rad)), np.degrees(track.pitch_rad)
    # The last second before any angle was asked (the gimbal level): the vehicle's heading, which
    # turned by 2 deg when PX4's estimator aligned it.
    nose = np.median(heading[np.abs(pitch) < 1.0][-10:])
    for asked_pitch, asked_yaw in SEGMENTS:
        held = np.abs(pitch - max(asked_pitch, MNT_MIN_PITCH)) < 0.5
        assert held.sum() > 20  # 2 s of the 5 s asked, at the 10 Hz of the positions
        assert np.median(heading[held]) - nose == pytest.approx(asked_yaw, abs=1.5)
    assert math.isclose(np.min(pitch), MNT_MIN_PITCH, abs_tol=0.5)
