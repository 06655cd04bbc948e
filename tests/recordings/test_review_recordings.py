"""Adversarial review of issue 6 (`import-flight`, `compare`, wyfiwyg_cli/recordings/): files laid out
as the autopilots and tools write them, with the defects real logs have. A test marked xfail pins a
bug (its reason says what happens and what should); the others guard behaviour checked correct."""

from __future__ import annotations

import math
import os
import struct
from pathlib import Path

import numpy as np
import pytest

from tests import recording_files as rf
from tests.commands.test_compare import flown_line, line_plan
from tests.conftest import run_cli
from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings import load_recording
from wyfiwyg_cli.recordings.angles import interp_angle
from wyfiwyg_cli.shotfile.load import load_shot

# ---- helpers: logs with what real autopilots write before the GPS has a fix


def _mav():
    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import ardupilotmega

    class _Sink:
        def write(self, data):
            pass

    return ardupilotmega.MAVLink(_Sink(), 1, 1)


def tlog_records(mav, t_unix: float, msgs) -> bytes:
    stamp = struct.pack(">Q", int(t_unix * 1e6))
    return b"".join(stamp + m.pack(mav) for m in msgs)


def tlog_with_no_fix_start(path: Path, poses: rf.Poses, seconds: float = 2.0) -> Path:
    """ArduPilot streams GLOBAL_POSITION_INT from boot: lat = lon = alt = 0 until the EKF has a
    position, then the real fix. The flight itself is written by the shared builder, its boot clock
    (time_boot_ms) continuing from the records before the fix."""
    mav = _mav()
    pre = bytearray()
    for i in range(int(seconds * 10)):
        ms = i * 100
        pre += tlog_records(
            mav,
            rf.T0_UNIX - seconds + ms * 1e-3,
            [
                mav.global_position_int_encode(ms, 0, 0, 0, 0, 0, 0, 0, 0),
                mav.attitude_encode(ms, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0),
            ],
        )
    later = rf.Poses(poses.t + seconds, poses.position, poses.heading_rad, poses.pitch_rad, poses.body_heading_rad)
    body = rf.write_tlog(path, later, t0=rf.T0_UNIX - seconds).read_bytes()
    path.write_bytes(bytes(pre) + body)
    return path


def write_ulog_refs(path: Path, poses: rf.Poses, ref: np.ndarray) -> Path:
    """A ULog whose vehicle_local_position carries the per-sample EKF origin `ref` (M, 3): PX4 writes
    NaN there (xy_global false) until the global origin is set, which is after boot."""
    topics = {k: rf.ULOG_TOPICS[k] for k in ("vehicle_local_position", "vehicle_attitude")}
    out = bytearray(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", rf.BOOT_US))
    out += rf._ulog_msg("B", bytes(40))
    for name, fields in topics.items():
        out += rf._ulog_msg("F", f"{name}:{''.join(f'{t} {n};' for t, n in fields)}".encode())
    for i, name in enumerate(topics):
        out += rf._ulog_msg("A", struct.pack("<BH", 0, i) + name.encode())
    ned = rf.px4_local_ned(poses.position, rf.ORIGIN)
    q = rf._quat_wxyz(poses.body_heading_rad, np.zeros(len(poses.t)))
    codes = {n: struct.Struct("<H" + "".join(rf._ULOG_CODES[t] for t, _ in f)) for n, f in topics.items()}
    for i, t in enumerate(poses.t):
        us = rf.BOOT_US + int(round(t * 1e6))
        out += rf._ulog_msg(
            "D", codes["vehicle_local_position"].pack(0, us, *ned[i], float(poses.body_heading_rad[i]), *ref[i])
        )
        out += rf._ulog_msg("D", codes["vehicle_attitude"].pack(1, us, *q[i]))
    path.write_bytes(bytes(out))
    return path


def _refs(n: int, unset: int, value: float) -> np.ndarray:
    ref = np.tile([rf.ORIGIN.lat, rf.ORIGIN.lon, rf.ORIGIN.alt], (n, 1))
    ref[:unset] = value
    return ref


# ---- origins of vehicle logs


def test_tlog_that_starts_before_the_gps_fix_keeps_the_take_off_origin(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    rec = load_recording(str(tlog_with_no_fix_start(tmp_path / "boot.tlog", poses)))
    assert abs(rec.origin.lat - rf.ORIGIN.lat) < 1e-6 and abs(rec.origin.lon - rf.ORIGIN.lon) < 1e-6
    assert np.abs(rec.position).max() < 100.0


def test_import_of_a_tlog_that_starts_before_the_fix(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    log = tlog_with_no_fix_start(tmp_path / "boot.tlog", poses)
    r = run_cli("import-flight", log, "-o", tmp_path / "boot.yaml")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "boot.yaml")
    assert abs(shot.origin.lat - rf.ORIGIN.lat) < 1e-6
    assert max(np.abs(k.position).max() for k in shot.keyframes) < 100.0


def test_ulog_origin_is_the_first_valid_ekf_reference(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    log = write_ulog_refs(tmp_path / "px4.ulg", poses, _refs(len(poses.t), 30, np.nan))
    r = run_cli("import-flight", log, "-o", tmp_path / "px4.yaml")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "px4.yaml")
    assert abs(shot.origin.lat - rf.ORIGIN.lat) < 1e-7 and abs(shot.origin.alt - rf.ORIGIN.alt) < 0.01


def test_ulog_zero_reference_before_the_origin_is_set(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    log = write_ulog_refs(tmp_path / "px4.ulg", poses, _refs(len(poses.t), 30, 0.0))
    rec = load_recording(str(log))
    assert abs(rec.origin.lat - rf.ORIGIN.lat) < 1e-7 and abs(rec.origin.lon - rf.ORIGIN.lon) < 1e-7


def test_ulog_with_a_valid_reference_throughout_keeps_positions(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    log = write_ulog_refs(tmp_path / "px4.ulg", poses, _refs(len(poses.t), 0, 0.0))
    rec = load_recording(str(log))
    assert rec.origin == rf.ORIGIN
    # the kept part starts at the last sample on the ground; positions to the centimetre
    k = int(round(rec.log_start * 10))
    np.testing.assert_allclose(rec.position, poses.position[k : k + len(rec.t)], atol=0.01)


# ---- angles


def test_one_nan_angle_does_not_spread_to_later_samples():
    ts = np.arange(10.0)
    a = np.linspace(0.0, 0.9, 10)
    a[2] = np.nan
    got = interp_angle(np.array([5.5, 8.0]), ts, a)
    np.testing.assert_allclose(got, [0.55, 0.8], atol=1e-9)


# ---- compare: options are input, never an internal error


def test_compare_rate_inf_is_an_input_error(tmp_path):
    plan, _ = line_plan(tmp_path)
    r = run_cli("compare", plan, flown_line(tmp_path), "--rate", "inf")
    assert r.exit_code == 2 and "--rate" in r.stderr


def test_compare_absurd_rate_is_an_input_error(tmp_path):
    plan, _ = line_plan(tmp_path)
    r = run_cli("compare", plan, flown_line(tmp_path), "--rate", "1e9")
    assert r.exit_code == 2 and "--rate" in r.stderr


def test_compare_nan_offset_is_an_input_error(tmp_path):
    plan, _ = line_plan(tmp_path)
    r = run_cli("compare", plan, flown_line(tmp_path), "--offset", "nan")
    assert r.exit_code == 2 and r.stdout == ""


def test_earth_studio_across_the_antimeridian(tmp_path):
    poses = rf.orbit_flight(duration=20.0)
    where = Origin(-16.5, 179.9995, 10.0)  # Fiji: the orbit crosses longitude 180
    log = rf.write_earth_studio(tmp_path / "fiji.json", poses, origin=where)
    rec = load_recording(str(log), origin=where)
    np.testing.assert_allclose(rec.position, poses.position, atol=0.01)
    turned = np.degrees(rec.heading_rad - poses.heading_rad)
    np.testing.assert_allclose(turned - 360.0 * np.round(turned[0] / 360.0), 0.0, atol=0.1)
    assert math.isclose(rec.origin.lon, 179.9995)


def _tlog_records(raw: bytes):
    """(unix time, MAVLink 2 packet, message id) of each record the shared builder wrote (unsigned)."""
    pos = 0
    while pos < len(raw):
        (us,) = struct.unpack(">Q", raw[pos : pos + 8])
        size = 12 + raw[pos + 9]  # 10-byte header, payload, 2-byte checksum
        pkt = raw[pos + 8 : pos + 8 + size]
        yield us * 1e-6, pkt, pkt[7] | pkt[8] << 8 | pkt[9] << 16
        pos += 8 + size


def test_tlog_record_walker_reads_the_builder_back(tmp_path):
    poses = rf.orbit_flight(duration=3.0)
    recs = list(_tlog_records(rf.write_tlog(tmp_path / "a.tlog", poses).read_bytes()))
    assert [m for _, _, m in recs[:3]] == [33, 30, 285]  # position, attitude, gimbal per sample
    assert len(recs) == 3 * len(poses.t)


def test_one_unknown_gimbal_attitude_drops_only_itself(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    raw = rf.write_tlog(tmp_path / "g.tlog", poses).read_bytes()
    mav, out, done = _mav(), bytearray(), False
    for t, pkt, msgid in _tlog_records(raw):
        if msgid == 285 and not done and t >= rf.T0_UNIX + 20.0:
            unknown = [math.nan] * 4
            nan_q = mav.gimbal_device_attitude_status_encode(0, 0, 20000, 64, unknown, 0.0, 0.0, 0.0, 0)
            pkt, done = nan_q.pack(mav), True
        out += struct.pack(">Q", int(round(t * 1e6))) + pkt
    (tmp_path / "g2.tlog").write_bytes(bytes(out))
    rec = load_recording(str(tmp_path / "g2.tlog"))
    assert rec.log_start + rec.duration > 29.0, rec.notes


def _level_then_climb(t: np.ndarray) -> rf.Poses:
    """Logging started in the air (the ground station connected after take-off): 20 s level at 30 m
    above home, then a climb to 40 m."""
    up = np.where(t < 20.0, 30.0, np.minimum(30.0 + 2.0 * (t - 20.0), 40.0))
    pos = np.column_stack([2.0 * t, np.zeros_like(t), up])
    h = np.full_like(t, 1.0)
    return rf.Poses(t, pos, h, np.zeros_like(t), h)


def test_a_log_that_starts_in_the_air_keeps_its_level_flight(tmp_path):
    t = np.arange(0.0, 40.0, 0.1)
    rec = load_recording(str(rf.write_tlog(tmp_path / "air.tlog", _level_then_climb(t))))
    assert rec.log_start < 0.5 and rec.duration > 39.0, rec.notes


def test_take_off_from_the_ground_is_still_cut(tmp_path):
    t = np.arange(0.0, 40.0, 0.1)
    poses = _level_then_climb(t)
    poses.position[:, 2] = np.where(t < 10.0, 0.0, np.minimum(3.0 * (t - 10.0), 30.0))
    rec = load_recording(str(rf.write_tlog(tmp_path / "ground.tlog", poses)))
    assert 9.5 < rec.log_start <= 10.05 and any("on the ground" in n for n in rec.notes)


def test_earth_studio_null_coordinate_is_not_an_internal_error(tmp_path):
    import json

    doc = json.loads(rf.write_earth_studio(tmp_path / "e.json", rf.orbit_flight(duration=5.0)).read_text())
    for f in doc["cameraFrames"]:
        f["coordinate"] = None
    (tmp_path / "null.json").write_text(json.dumps(doc))
    r = run_cli("import-flight", tmp_path / "null.json", "-o", tmp_path / "null.yaml")
    assert r.exit_code in (0, 2), r.stderr
    assert "internal error" not in r.stderr


def _litchi_imperial(path: Path, alt_ft: list[float]) -> Path:
    """Litchi Mission Hub with imperial units names the length columns in feet (litchiutilities.com
    'Litchi CSV Format': altitude(m) or altitude(ft), curvesize(m) or curvesize(ft))."""
    enu = np.array([[0.0, 0.0, 0.0], [60.0, 0.0, 0.0], [60.0, 80.0, 0.0]])
    p = rf.write_litchi(path, enu, [0, 90, 180], [-10, -20, -30])
    text = p.read_text().replace("altitude(m)", "altitude(ft)").replace("curvesize(m)", "curvesize(ft)")
    lines = text.splitlines()
    for i, a in enumerate(alt_ft, start=1):
        cells = lines[i].split(",")
        cells[2] = f"{a:g}"
        lines[i] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    return p


def test_litchi_mission_in_feet(tmp_path):
    log = _litchi_imperial(tmp_path / "ft.csv", [100.0, 200.0, 328.084])
    rec = load_recording(str(log))
    np.testing.assert_allclose(rec.position[:, 2], [30.48, 60.96, 100.0], atol=0.01)


def test_litchi_metric_altitudes_are_above_the_take_off_point(tmp_path):
    enu = np.array([[0.0, 0.0, 20.0], [60.0, 0.0, 35.0], [60.0, 80.0, 50.0]])
    log = rf.write_litchi(tmp_path / "m.csv", enu, [0, 90, 180], [-10, -20, -30])
    take_off = Origin(rf.ORIGIN.lat, rf.ORIGIN.lon, 488.0)
    rec = load_recording(str(log), origin=take_off)
    np.testing.assert_allclose(rec.position, enu, atol=0.01)
    np.testing.assert_allclose(np.degrees(rec.pitch_rad), [-10, -20, -30], atol=0.01)


def test_start_inside_the_flight_keeps_the_window(tmp_path):
    t = np.arange(0.0, 40.0, 0.1)
    poses = _level_then_climb(t)
    poses.position[:, 2] = np.interp(t, [0, 5, 15, 25, 30, 40], [0, 0, 30, 30, 40, 40])
    rec = load_recording(str(rf.write_tlog(tmp_path / "trim.tlog", poses)), start=17.0)
    assert abs(rec.log_start - 17.0) < 0.15, rec.notes


def test_fast_but_smooth_earth_studio_move_is_not_a_glitch(tmp_path):
    t = np.arange(0.0, 20.0, 1.0 / 30.0)
    pos = np.column_stack([200.0 * t, np.zeros_like(t), np.full_like(t, 300.0)])
    h = np.full_like(t, math.pi / 2)
    log = rf.write_earth_studio(tmp_path / "fly.json", rf.Poses(t, pos, h, np.full_like(t, -0.3), h), rate=30)
    r = run_cli("import-flight", log, "-o", tmp_path / "fly.yaml")
    assert r.exit_code == 0, r.stderr
    assert "faster than" in r.stderr


def test_a_real_gps_glitch_is_still_dropped_and_reported(tmp_path):
    t = np.arange(0.0, 30.0, 0.1)
    pos = np.column_stack([2.0 * t, np.zeros_like(t), np.full_like(t, 20.0)])
    pos[100:103, 0] += 40.0  # three samples 40 m off, then back on track
    h = np.zeros_like(t)
    rec = load_recording(str(rf.write_csv(tmp_path / "g.csv", rf.Poses(t, pos, h, h, h))))
    assert len(rec.t) == len(t) - 3
    assert any("dropped 3 samples that jump 40 m" in n for n in rec.notes), rec.notes
    np.testing.assert_allclose(rec.position[:, 0], 2.0 * rec.t, atol=1e-3)


def test_unicode_shot_name_survives_import(tmp_path):
    log = rf.write_csv(tmp_path / "Côte d'Azur 🌅.csv", rf.orbit_flight(duration=20.0))
    r = run_cli("import-flight", log, "-o", tmp_path / "azur.yaml")
    assert r.exit_code == 0, r.stderr
    assert load_shot(tmp_path / "azur.yaml").name == "Côte d'Azur 🌅"


def test_accented_shot_name_survives_import(tmp_path):
    log = rf.write_csv(tmp_path / "flight.csv", rf.orbit_flight(duration=20.0))
    r = run_cli("import-flight", log, "-o", tmp_path / "x.yaml", "--name", 'Zürich "Grossmünster"')
    assert r.exit_code == 0, r.stderr
    assert load_shot(tmp_path / "x.yaml").name == 'Zürich "Grossmünster"'


# ---- truncated logs (a crash or a pulled battery cuts the file mid-message)


@pytest.mark.parametrize(
    "writer",
    [rf.write_ulog, rf.write_dataflash_bin, rf.write_tlog, rf.write_dataflash_text],
    ids=lambda w: w.__name__,
)
def test_a_log_cut_mid_message_imports_what_came_before(tmp_path, writer):
    poses = rf.orbit_flight(duration=30.0)
    raw = writer(tmp_path / "whole", poses).read_bytes()
    cut = tmp_path / "cut"
    cut.write_bytes(raw[: int(len(raw) * 0.6003)])
    rec = load_recording(str(cut))
    assert 17.0 < rec.log_start + rec.duration < 18.5
    k = int(round(rec.log_start * 10))
    np.testing.assert_allclose(rec.position, poses.position[k : k + len(rec.t)], atol=0.02)


# ---- compare


def _hover_trajectory(heading_deg: float, duration: float = 10.0, dt: float = 0.05):
    from wyfiwyg_cli.optimiser.trajectory import Trajectory
    from wyfiwyg_cli.shotfile.vehicle import G

    n = int(duration / dt)
    t = np.arange(n + 1) * dt
    return Trajectory(
        t=t,
        position=np.tile([5.0, -3.0, 20.0], (n + 1, 1)),
        velocity=np.zeros((n + 1, 3)),
        body_heading_rad=np.full(n + 1, math.radians(heading_deg)),
        body_yaw_rate=np.zeros(n + 1),
        gimbal_yaw_rad=np.zeros(n + 1),
        gimbal_pitch_rad=np.full(n + 1, math.radians(-30.0)),
        force=np.tile([0.0, 0.0, G], (n, 1)),
        yaw_torque=np.zeros(n),
        gimbal_rates=np.zeros((n, 2)),
        mass=1.0,
        yaw_inertia=0.01,
        keyframe_times=[0.0, duration],
        keyframe_names=["a", "b"],
    )


def test_compare_heading_error_across_north(tmp_path):
    from wyfiwyg_cli.recordings.deviation import deviation

    t = np.arange(0.0, 10.05, 0.1)
    pos = np.tile([5.0, -2.0, 20.0], (len(t), 1))  # 1 m north of the plan
    poses = rf.Poses(t, pos, np.full_like(t, math.radians(0.5)), np.full_like(t, math.radians(-28.0)), 0 * t)
    rec = load_recording(str(rf.write_csv(tmp_path / "n.csv", poses, origin=None)))
    dev = deviation(_hover_trajectory(359.5), rec, offset=0.0)
    np.testing.assert_allclose(np.degrees(dev.heading_error), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.degrees(dev.pitch_error), 2.0, atol=1e-6)
    np.testing.assert_allclose(dev.position_error, 1.0, atol=1e-6)


def test_compare_a_tlog_finds_the_start_and_the_error(tmp_path):
    import json

    plan, _ = line_plan(tmp_path)
    csv = Path(flown_line(tmp_path, lead=7.3, north_off=1.0))
    rows = np.loadtxt(csv, delimiter=",", comments="#", skiprows=2)
    heading, pitch = np.radians(rows[:, 4]), np.radians(rows[:, 5])
    poses = rf.Poses(rows[:, 0], rows[:, 1:4], heading, pitch, heading)
    log = rf.write_tlog(tmp_path / "flown.tlog", poses)
    r = run_cli("compare", plan, log, "--json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert abs(s["offset_s"] - 7.3) < 0.05 and s["offset_fitted"]
    assert abs(s["position_error_m"]["rms"] - 1.0) < 0.02
    assert abs(s["heading_error_deg"]["rms"] - 2.0) < 0.05 and abs(s["pitch_error_deg"]["rms"] - 1.0) < 0.05


def test_planned_import_of_a_landing_stays_above_the_ground(tmp_path):
    from wyfiwyg_cli.optimiser.planner import plan_shot

    t = np.arange(0.0, 40.0, 0.1)
    up = np.interp(t, [0, 3, 8, 30, 34, 40], [0, 0, 30, 30, 0, 0])
    east = np.interp(t, [0, 8, 30, 40], [0, 0, 150, 150])
    h = np.full_like(t, 1.5)
    poses = rf.Poses(t, np.column_stack([east, 0 * t, up]), h, np.full_like(t, -0.2), h)
    r = run_cli("import-flight", rf.write_csv(tmp_path / "land.csv", poses), "-o", tmp_path / "land.yaml")
    assert r.exit_code == 0, r.stderr
    plan = plan_shot(load_shot(tmp_path / "land.yaml"))
    assert plan.trajectory.position[:, 2].min() > -0.01


def test_mavlink1_tlog_reads_back(tmp_path):
    """Older firmware and SiK radios log MAVLink 1 packets (magic 0xFE)."""
    from pymavlink.dialects.v10 import ardupilotmega as v1

    class _Sink:
        def write(self, data):
            pass

    mav = v1.MAVLink(_Sink(), 1, 1)
    poses = rf.orbit_flight(duration=20.0)
    lat, lon, alt = geo.enu_to_geodetic(poses.position, rf.ORIGIN)
    yaw = (poses.body_heading_rad + np.pi) % (2 * np.pi) - np.pi
    out = bytearray()
    for i, t in enumerate(poses.t):
        ms = int(t * 1000)
        out += tlog_records(
            mav,
            rf.T0_UNIX + t,
            [
                mav.global_position_int_encode(
                    ms, round(lat[i] * 1e7), round(lon[i] * 1e7), round(alt[i] * 1e3),
                    round(poses.position[i, 2] * 1e3), 0, 0, 0, 65535,
                ),
                mav.attitude_encode(ms, 0.0, 0.0, float(yaw[i]), 0.0, 0.0, 0.0),
            ],
        )
    (tmp_path / "v1.tlog").write_bytes(bytes(out))
    rec = load_recording(str(tmp_path / "v1.tlog"))
    k = int(round(rec.log_start * 10))
    np.testing.assert_allclose(rec.position, poses.position[k : k + len(rec.t)], atol=0.01)
    turned = np.degrees(rec.heading_rad - poses.body_heading_rad[k : k + len(rec.t)])
    np.testing.assert_allclose(turned - 360.0 * np.round(turned / 360.0), 0.0, atol=0.1)
    assert "no gimbal" in rec.angle_source


def test_tlog_wall_clock_stepping_back_keeps_the_flight_in_order(tmp_path):
    t = np.arange(0.0, 40.0, 0.1)
    pos = np.column_stack([2.0 * t, np.zeros_like(t), np.full_like(t, 20.0)])
    h = np.full_like(t, 1.5)
    raw = rf.write_tlog(tmp_path / "flight.tlog", rf.Poses(t, pos, h, 0 * t, h)).read_bytes()
    out = bytearray()
    for stamp, pkt, _ in _tlog_records(raw):
        if stamp >= rf.T0_UNIX + 19.95:  # the wall clock steps back a minute; time_boot_ms does not
            stamp -= 60.0
        out += struct.pack(">Q", int(round(stamp * 1e6))) + pkt
    (tmp_path / "step.tlog").write_bytes(bytes(out))
    rec = load_recording(str(tmp_path / "step.tlog"))
    assert np.all(np.diff(rec.position[:, 0]) > 0), "the flight's halves are out of order"
    assert rec.duration == pytest.approx(39.9, abs=0.2)


def test_litchi_focus_poi_gimbal_points_at_the_poi(tmp_path):
    enu = np.array([[0.0, 0.0, 30.0], [30.0, 0.0, 30.0]])
    log = rf.write_litchi(tmp_path / "poi.csv", enu, [0, 0], [0, 0])
    poi_lat, poi_lon, _ = geo.enu_to_geodetic(np.array([[0.0, 30.0, 0.0]]), rf.ORIGIN)
    lines = log.read_text().splitlines()
    for i in (1, 2):
        cells = lines[i].split(",")
        cells[6] = "1"  # gimbalmode: focus POI
        cells[40], cells[41], cells[42] = f"{poi_lat[0]:.9f}", f"{poi_lon[0]:.9f}", "0"
        lines[i] = ",".join(cells)
    log.write_text("\n".join(lines) + "\n")
    rec = load_recording(str(log))
    want = [-45.0, -math.degrees(math.atan2(30.0, math.hypot(30.0, 30.0)))]
    np.testing.assert_allclose(np.degrees(rec.pitch_rad), want, atol=0.05)
    assert not rec.timed


def test_import_json_summary_is_alone_on_stdout(tmp_path):
    import json

    log = rf.write_tlog(tmp_path / "f.tlog", rf.orbit_flight(duration=20.0))
    r = run_cli("import-flight", log, "-o", tmp_path / "f.yaml", "--json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["format"] == "tlog" and s["output"] == str(tmp_path / "f.yaml")
    assert s["keyframes"] == len(load_shot(tmp_path / "f.yaml").keyframes)
    assert "note:" in r.stderr and "note:" not in r.stdout


# ---- flights without GPS (indoors: optical flow, motion capture)


def test_indoor_ulog_imports_without_an_origin(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    log = write_ulog_refs(tmp_path / "indoor.ulg", poses, _refs(len(poses.t), len(poses.t), np.nan))
    r = run_cli("import-flight", log, "-o", tmp_path / "indoor.yaml")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "indoor.yaml")
    assert shot.origin is None
    assert max(np.abs(k.position).max() for k in shot.keyframes) < 100.0


def test_indoor_tlog_is_not_imported_at_null_island(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    ned = geo.enu_to_ned(poses.position)
    mav, out = _mav(), bytearray()
    yaw = (poses.body_heading_rad + np.pi) % (2 * np.pi) - np.pi
    for i, t in enumerate(poses.t):
        ms = int(t * 1000)
        out += tlog_records(
            mav,
            rf.T0_UNIX + t,
            [
                mav.global_position_int_encode(ms, 0, 0, 0, round(poses.position[i, 2] * 1e3), 0, 0, 0, 0),
                mav.local_position_ned_encode(ms, *map(float, ned[i]), 0.0, 0.0, 0.0),
                mav.attitude_encode(ms, 0.0, 0.0, float(yaw[i]), 0.0, 0.0, 0.0),
            ],
        )
    (tmp_path / "indoor.tlog").write_bytes(bytes(out))
    r = run_cli("import-flight", tmp_path / "indoor.tlog", "-o", tmp_path / "indoor.yaml")
    if r.exit_code == 2:
        return
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "indoor.yaml")
    horizontal = max(np.hypot(*k.position[:2]) for k in shot.keyframes)
    assert horizontal > 20.0, "the orbit (radius 40 m) was lost"
    assert shot.origin is None or (shot.origin.lat, shot.origin.lon) != (0.0, 0.0)


def test_dataflash_with_timems_columns_is_not_an_internal_error(tmp_path):
    poses = rf.orbit_flight(duration=20.0)
    lat, lon, alt = geo.enu_to_geodetic(poses.position, rf.ORIGIN)
    lines = [
        "FMT, 128, 89, FMT, BBnNZ, Type,Length,Name,Format,Columns",
        "FMT, 130, 45, GPS, BIHBcLLeeEefI, Status,TimeMS,Week,NSats,HDop,Lat,Lng,RelAlt,Alt,Spd,GCrs,VZ,T",
    ]
    for i, t in enumerate(poses.t):
        lines.append(
            f"GPS, 3, {int(t * 1000) + 5000}, 1800, 10, 1.2, {lat[i]:.7f}, {lon[i]:.7f}, "
            f"{poses.position[i, 2]:.2f}, {alt[i]:.2f}, 0.0, 0.0, 0.0, 0"
        )
    (tmp_path / "old.log").write_text("\n".join(lines) + "\n")
    r = run_cli("import-flight", tmp_path / "old.log", "-o", tmp_path / "old.yaml")
    assert r.exit_code in (0, 2) and "internal error" not in r.stderr, r.stderr


def test_compare_with_swapped_arguments_gives_a_short_message(tmp_path):
    plan, _ = line_plan(tmp_path)
    r = run_cli("compare", flown_line(tmp_path), plan)
    assert r.exit_code == 2
    assert len(r.stderr) < 600, len(r.stderr)


def test_tlog_copies_from_a_second_link_are_dropped(tmp_path):
    t = np.arange(0.0, 30.0, 0.1)
    pos = np.column_stack([10.0 * t, np.zeros_like(t), np.full_like(t, 20.0)])
    h = np.full_like(t, 1.5)
    one = rf.write_tlog(tmp_path / "one.tlog", rf.Poses(t, pos, h, 0 * t, h))
    recs = list(_tlog_records(one.read_bytes()))
    recs += [(stamp + 0.25, pkt, m) for stamp, pkt, m in recs if m == 33]  # GLOBAL_POSITION_INT again
    recs.sort(key=lambda r: r[0])
    (tmp_path / "two.tlog").write_bytes(
        b"".join(struct.pack(">Q", int(round(stamp * 1e6))) + pkt for stamp, pkt, _ in recs)
    )
    rec = load_recording(str(tmp_path / "two.tlog"))
    assert len(rec.t) == len(t)
    np.testing.assert_allclose(rec.position[:, 0], 10.0 * (rec.t + rec.log_start), atol=0.05)


# ---- CSV quoting: one stray double quote


def _csv_with_stray_quote(path: Path, duration: float) -> Path:
    log = rf.write_csv(path, rf.orbit_flight(duration=duration, ground=0.0))
    lines = log.read_text().splitlines()
    lines[10] += ',"gimbal 5 deg low'  # an extra note cell whose quote is never closed
    path.write_text("\n".join(lines) + "\n")
    return path


def test_stray_quote_does_not_silently_swallow_the_rest_of_the_log(tmp_path):
    log = _csv_with_stray_quote(tmp_path / "q.csv", 20.0)
    try:
        rec = load_recording(str(log))
    except Exception as exc:  # an input error naming the line is a fine answer
        assert ":11:" in getattr(exc, "message", "")
        return
    assert len(rec.t) >= 199, rec.notes


def test_stray_quote_in_a_long_log_is_an_input_error(tmp_path):
    log = _csv_with_stray_quote(tmp_path / "q.csv", 600.0)
    r = run_cli("import-flight", log, "-o", tmp_path / "q.yaml")
    assert r.exit_code == 2 and "q.csv" in r.stderr, r.stderr


def test_csv_times_in_nanoseconds_are_an_input_error(tmp_path):
    t = np.arange(0.0, 1800.0, 1.0)
    rows = [f"{int(1.7e18 + ti * 1e9)},{50 * math.sin(ti / 100):.3f},0,30,90,-10" for ti in t]
    (tmp_path / "ns.csv").write_text("t,east,north,up,heading,pitch\n" + "\n".join(rows) + "\n")
    r = run_cli("import-flight", tmp_path / "ns.csv", "-o", tmp_path / "ns.yaml")
    assert r.exit_code == 2 and "ns.csv" in r.stderr, r.stderr


def test_compare_a_tlog_with_its_take_off_offset_fitted_or_given(tmp_path):
    """The log starts on the ground (5 s), climbs, and flies the plan from 12 s: the ground part is cut
    from the recording, and --offset still counts from the log's first sample."""
    import json

    from tests.commands.test_compare import HEADING, P0, PITCH, T, V

    plan, _ = line_plan(tmp_path)
    lead = 12.0
    t = np.arange(0.0, lead + T + 3.0, 0.1)
    pos = P0 + V * (t - lead)[:, None]
    pre = t < lead
    tau = np.clip((t[pre] - 5.0) / (lead - 5.0), 0.0, 1.0)
    pos[pre, 0] = (P0 - V * lead)[0] + V[0] * lead * tau
    pos[pre, 1] = P0[1]
    pos[pre, 2] = P0[2] * (3 * tau**2 - 2 * tau**3)
    h = np.full_like(t, HEADING)
    log = rf.write_tlog(tmp_path / "f.tlog", rf.Poses(t, pos, h, np.full_like(t, PITCH), h))
    for extra in ([], ["--offset", "12"]):
        r = run_cli("compare", plan, log, "--json", *extra)
        assert r.exit_code == 0, r.stderr
        s = json.loads(r.stdout)
        assert abs(s["offset_s"] - lead) < 0.02 and s["offset_fitted"] == (not extra)
        assert s["position_error_m"]["max"] < 0.02 and s["heading_error_deg"]["max"] < 0.01


# ---- a camera looking straight down (mapping, top-down shots)


def _nadir_flight() -> rf.Poses:
    poses = rf.orbit_flight(duration=30.0)
    poses.pitch_rad[:] = -math.pi / 2
    poses.heading_rad[:] = math.radians(30.0) + 0.02 * poses.t  # the image top turns slowly
    return poses


def test_quaternion_heading_at_nadir_is_the_image_top():
    from wyfiwyg_cli.recordings.angles import quaternion_yaw_pitch

    want = np.radians([30.0, 120.0, -150.0])
    yaw, pitch = quaternion_yaw_pitch(rf._quat_wxyz(want, np.full(3, -math.pi / 2)))
    np.testing.assert_allclose(np.degrees(pitch), -90.0, atol=1e-6)
    np.testing.assert_allclose(np.degrees(yaw), np.degrees(want), atol=0.1)


def test_quaternion_heading_just_off_nadir_is_right():
    from wyfiwyg_cli.recordings.angles import quaternion_yaw_pitch

    want = np.radians([30.0, 120.0, -150.0])
    yaw, pitch = quaternion_yaw_pitch(rf._quat_wxyz(want, np.full(3, math.radians(-89.5))))
    np.testing.assert_allclose(np.degrees(yaw), np.degrees(want), atol=0.01)
    np.testing.assert_allclose(np.degrees(pitch), -89.5, atol=1e-6)


@pytest.mark.parametrize("writer", [rf.write_tlog, rf.write_ulog], ids=["tlog", "ulog"])
def test_nadir_gimbal_keeps_the_image_top_heading(tmp_path, writer):
    poses = _nadir_flight()
    rec = load_recording(str(writer(tmp_path / "nadir", poses)))
    k = int(round(rec.log_start * 10))
    err = np.degrees(rec.heading_rad - poses.heading_rad[k : k + len(rec.t)])
    assert np.abs((err + 180.0) % 360.0 - 180.0).max() < 0.1


def test_start_end_on_an_untimed_mission_are_not_ignored_silently(tmp_path):
    enu = np.array([[0.0, 0.0, 20.0], [60.0, 0.0, 35.0], [60.0, 80.0, 50.0]])
    log = rf.write_litchi(tmp_path / "m.csv", enu, [0, 90, 180], [-10, -20, -30])
    r = run_cli("import-flight", log, "-o", tmp_path / "m.yaml", "--start", "5", "--end", "9")
    assert r.exit_code == 2 or "--start" in r.stderr, r.stderr


def test_ulog_with_only_global_positions(tmp_path):
    """An older or minimal PX4 log without vehicle_local_position: lat/lon/alt AMSL, origin at the
    first sample."""
    poses = rf.orbit_flight(duration=20.0)
    lat, lon, alt = geo.enu_to_geodetic(poses.position, rf.ORIGIN)
    fields = {
        "vehicle_global_position": "uint64_t timestamp;double lat;double lon;float alt;",
        "vehicle_attitude": "uint64_t timestamp;float[4] q;",
    }
    out = bytearray(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", rf.BOOT_US)) + rf._ulog_msg("B", bytes(40))
    for name, f in fields.items():
        out += rf._ulog_msg("F", f"{name}:{f}".encode())
    for i, name in enumerate(fields):
        out += rf._ulog_msg("A", struct.pack("<BH", 0, i) + name.encode())
    q = rf._quat_wxyz(poses.body_heading_rad, np.zeros(len(poses.t)))
    for i, t in enumerate(poses.t):
        us = rf.BOOT_US + int(round(t * 1e6))
        out += rf._ulog_msg("D", struct.pack("<HQddf", 0, us, lat[i], lon[i], alt[i]))
        out += rf._ulog_msg("D", struct.pack("<HQ4f", 1, us, *q[i]))
    (tmp_path / "g.ulg").write_bytes(bytes(out))
    rec = load_recording(str(tmp_path / "g.ulg"))
    assert abs(rec.origin.lat - rf.ORIGIN.lat) < 1e-9 and abs(rec.origin.alt - rf.ORIGIN.alt) < 0.01
    k = int(round(rec.log_start * 10))
    np.testing.assert_allclose(rec.position, poses.position[k : k + len(rec.t)], atol=0.02)


def test_earth_studio_nan_positions_are_named_as_positions(tmp_path):
    import json

    doc = json.loads(rf.write_earth_studio(tmp_path / "e.json", rf.orbit_flight(duration=3.0)).read_text())
    for f in doc["cameraFrames"]:
        f["position"] = {"x": math.nan, "y": 0.0, "z": 0.0}
    (tmp_path / "nan.json").write_text(json.dumps(doc))
    r = run_cli("import-flight", tmp_path / "nan.json", "-o", tmp_path / "nan.yaml")
    assert r.exit_code == 2 and "position" in r.stderr.replace(str(tmp_path), ""), r.stderr


def test_tlog_over_a_reboot_keeps_the_flights_apart(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    first = rf.write_tlog(tmp_path / "a.tlog", poses).read_bytes()
    moved = rf.Poses(poses.t + 0.05, poses.position + [100.0, 0.0, 0.0], poses.heading_rad, poses.pitch_rad,
                     poses.body_heading_rad)
    second = rf.write_tlog(tmp_path / "b.tlog", moved, t0=rf.T0_UNIX + 300.0).read_bytes()
    (tmp_path / "two.tlog").write_bytes(first + second)
    rec = load_recording(str(tmp_path / "two.tlog"))
    assert len(rec.t) >= 240, rec.notes
    k = int(round(rec.log_start * 10))
    np.testing.assert_allclose(rec.position[:200], poses.position[k : k + 200], atol=0.02)


def _ulog_banked(path: Path, poses: rf.Poses, pitch_deg: float, roll_deg: float) -> Path:
    """A PX4 log without a gimbal whose body flies nose-down and banked, as a multicopter does when it
    moves and turns: vehicle_attitude carries yaw, pitch and roll."""
    from scipy.spatial.transform import Rotation

    n = len(poses.t)
    topics = {k: rf.ULOG_TOPICS[k] for k in ("vehicle_local_position", "vehicle_attitude")}
    out = bytearray(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", rf.BOOT_US)) + rf._ulog_msg("B", bytes(40))
    for name, fields in topics.items():
        out += rf._ulog_msg("F", f"{name}:{''.join(f'{t} {n};' for t, n in fields)}".encode())
    for i, name in enumerate(topics):
        out += rf._ulog_msg("A", struct.pack("<BH", 0, i) + name.encode())
    ned = geo.enu_to_ned(poses.position)
    tilt = np.full(n, math.radians(pitch_deg)), np.full(n, math.radians(roll_deg))
    ypr = np.column_stack([poses.body_heading_rad, *tilt])
    q = Rotation.from_euler("ZYX", ypr).as_quat()[:, [3, 0, 1, 2]]
    codes = {k: struct.Struct("<H" + "".join(rf._ULOG_CODES[t] for t, _ in f)) for k, f in topics.items()}
    o = rf.ORIGIN
    for i, t in enumerate(poses.t):
        us = rf.BOOT_US + int(round(t * 1e6))
        yaw = float(poses.body_heading_rad[i])
        local = codes["vehicle_local_position"].pack(0, us, *ned[i], yaw, o.lat, o.lon, o.alt)
        out += rf._ulog_msg("D", local)
        out += rf._ulog_msg("D", codes["vehicle_attitude"].pack(1, us, *q[i]))
    path.write_bytes(bytes(out))
    return path


def test_banked_body_heading_is_its_yaw(tmp_path):
    poses = rf.orbit_flight(duration=20.0)
    rec = load_recording(str(_ulog_banked(tmp_path / "bank.ulg", poses, -15.0, 20.0)))
    k = int(round(rec.log_start * 10))
    err = np.degrees(rec.heading_rad - poses.body_heading_rad[k : k + len(rec.t)])
    assert np.abs((err + 180.0) % 360.0 - 180.0).max() < 0.1


def test_compare_does_not_measure_inside_gaps_of_the_log(tmp_path):
    import json

    from tests.commands.test_compare import HEADING, P0, PITCH, T, V

    plan, _ = line_plan(tmp_path)
    t = np.arange(0.0, T + 0.05, 0.1)
    t = t[(t < 5.0) | (t > 15.0)]  # the link dropped for 10 s
    pos = P0 + V * t[:, None] + [0.0, 1.0, 0.0]
    h = np.full_like(t, HEADING)
    log = rf.write_csv(tmp_path / "gap.csv", rf.Poses(t, pos, h, np.full_like(t, PITCH), h))
    r = run_cli("compare", plan, log, "--json", "--offset", "0")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["samples"] <= 110 and s["coverage"] <= 0.55, (s["samples"], s["coverage"])


# ---- damaged format definitions (an SD card or a cut download flips bytes anywhere)


def test_dataflash_with_a_damaged_pos_format_is_an_input_error(tmp_path):
    raw = bytearray(rf.write_dataflash_bin(tmp_path / "a.bin", rf.orbit_flight(duration=15.0)).read_bytes())
    at = raw.index(b"TimeUS,Lat,Lng,Alt")
    raw[at + 11 : at + 14] = b"L\xb1g"  # one flipped byte in the POS definition
    (tmp_path / "damaged.bin").write_bytes(bytes(raw))
    r = run_cli("import-flight", tmp_path / "damaged.bin", "-o", tmp_path / "d.yaml")
    assert r.exit_code == 2 and "damaged.bin" in r.stderr, r.stderr


def test_ulog_with_a_damaged_topic_format_is_an_input_error(tmp_path):
    raw = bytearray(rf.write_ulog(tmp_path / "a.ulg", rf.orbit_flight(duration=15.0)).read_bytes())
    at = raw.index(b"vehicle_local_position:uint64_t timestamp")
    raw[at + len("vehicle_local_position:uint64_t t")] = ord("}")
    (tmp_path / "damaged.ulg").write_bytes(bytes(raw))
    r = run_cli("import-flight", tmp_path / "damaged.ulg", "-o", tmp_path / "d.yaml")
    assert r.exit_code == 2 and "damaged.ulg" in r.stderr, r.stderr


def test_dataflash_text_with_a_damaged_number_is_not_an_internal_error(tmp_path):
    log = rf.write_dataflash_text(tmp_path / "a.log", rf.orbit_flight(duration=15.0))
    lines = log.read_text().splitlines()
    k = [i for i, ln in enumerate(lines) if ln.startswith("MNT,")][20]
    cells = lines[k].split(", ")
    cells[10] = "0.l00000000"  # YawE, one character flipped
    lines[k] = ", ".join(cells)
    (tmp_path / "damaged.log").write_text("\n".join(lines) + "\n")
    r = run_cli("import-flight", tmp_path / "damaged.log", "-o", tmp_path / "d.yaml")
    assert r.exit_code in (0, 2) and "internal error" not in r.stderr, r.stderr


def test_indoor_px4_tlog_with_only_local_positions(tmp_path):
    poses = rf.orbit_flight(duration=30.0)
    ned = geo.enu_to_ned(poses.position)
    yaw = (poses.body_heading_rad + np.pi) % (2 * np.pi) - np.pi
    mav, out = _mav(), bytearray()
    for i, t in enumerate(poses.t):
        ms = int(t * 1000)
        out += tlog_records(
            mav,
            rf.T0_UNIX + t,
            [
                mav.local_position_ned_encode(ms, *map(float, ned[i]), 0.0, 0.0, 0.0),
                mav.attitude_encode(ms, 0.0, 0.0, float(yaw[i]), 0.0, 0.0, 0.0),
            ],
        )
    (tmp_path / "px4_indoor.tlog").write_bytes(bytes(out))
    rec = load_recording(str(tmp_path / "px4_indoor.tlog"))
    assert rec.origin is None
    k = int(round(rec.log_start * 10))
    np.testing.assert_allclose(rec.position, poses.position[k : k + len(rec.t)], atol=0.01)


def test_fit_offset_memory_is_bounded_for_long_flights():
    import tracemalloc

    from wyfiwyg_cli.recordings.deviation import fit_offset
    from wyfiwyg_cli.recordings.track import Recording

    traj = _hover_trajectory(0.0, duration=600.0)
    traj.position[:] = np.column_stack(
        [20 * np.sin(traj.t / 30), 20 * np.cos(traj.t / 45), np.full(len(traj.t), 25.0)]
    )
    lt = np.arange(0.0, 900.0, 0.1)
    lead = 123.4
    s = lt - lead
    pos = np.column_stack([20 * np.sin(s / 30), 20 * np.cos(s / 45), np.full(len(lt), 25.0)])
    rec = Recording(file="x", format="csv", t=lt, position=pos, heading_rad=0 * lt, pitch_rad=0 * lt, origin=None,
                    angle_source="")
    tracemalloc.start()
    try:
        offset = fit_offset(traj, rec)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert abs(offset - lead) < 0.01
    assert peak < 64e6, f"{peak / 1e6:.0f} MB"


def _rolled_earth_studio_rotation(heading_deg, pitch_deg, roll_deg, lat_deg, lon_deg) -> np.ndarray:
    """Earth Studio XYZ Euler degrees of a camera pointing at (heading, pitch) and rolled about its
    optical axis (a 'dutch' angle): camera axes +X right, +Y image down, +Z forward."""
    from scipy.spatial.transform import Rotation

    h, p, r = (math.radians(a) for a in (heading_deg, pitch_deg, roll_deg))
    fwd = np.array([math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])
    right = np.array([math.cos(h), -math.sin(h), 0.0])
    down = np.cross(fwd, right)
    right, down = math.cos(r) * right + math.sin(r) * down, -math.sin(r) * right + math.cos(r) * down
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl, so, co = math.sin(la), math.cos(la), math.sin(lo), math.cos(lo)
    enu_to_ecef = np.array([[-so, -sl * co, cl * co], [co, -sl * so, cl * so], [0.0, cl, sl]])
    cam = enu_to_ecef @ np.column_stack([right, down, fwd])
    return Rotation.from_matrix(cam).as_euler("XYZ", degrees=True)


def test_rolled_earth_studio_camera_heading_is_where_it_points():
    from wyfiwyg_cli.recordings.earth_studio import camera_angles

    rot = _rolled_earth_studio_rotation(45.0, -30.0, 20.0, 47.4, 8.5)
    heading, pitch = camera_angles(rot[None], np.array([47.4]), np.array([8.5]))
    assert abs(math.degrees(pitch[0]) + 30.0) < 0.01
    assert abs(math.degrees(heading[0]) - 45.0) < 0.1


def test_level_earth_studio_camera_heading_without_roll():
    from wyfiwyg_cli.recordings.earth_studio import camera_angles

    rot = _rolled_earth_studio_rotation(45.0, -30.0, 0.0, -33.9, 151.2)  # Sydney
    heading, pitch = camera_angles(rot[None], np.array([-33.9]), np.array([151.2]))
    assert abs(math.degrees(heading[0]) - 45.0) < 0.01 and abs(math.degrees(pitch[0]) + 30.0) < 0.01


def test_a_shot_imported_from_the_ground_starts_at_rest(tmp_path):
    t = np.arange(0.0, 40.0, 0.1)
    up = np.interp(t, [0, 5, 15, 40], [0, 0, 25, 25])  # 5 s on the ground, then 2.5 m/s up
    east = np.interp(t, [0, 15, 40], [0, 0, 100])
    h = np.full_like(t, 1.0)
    log = rf.write_tlog(tmp_path / "to.tlog", rf.Poses(t, np.column_stack([east, 0 * t, up]), h, 0 * t, h))
    r = run_cli("import-flight", log, "-o", tmp_path / "to.yaml")
    assert r.exit_code == 0, r.stderr
    shot = load_shot(tmp_path / "to.yaml")
    assert shot.keyframes[0].position[2] < 0.2  # the shot starts where the vehicle stood
    assert shot.timing.start == "rest"
