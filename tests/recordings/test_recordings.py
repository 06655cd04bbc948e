"""Readers of every recorded-flight format and the cleaning of logs, on files built by
tests/recording_files.py from known poses."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests import recording_files as rf
from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings import detect_format, load_recording, read_track
from wyfiwyg_cli.recordings.earth_studio import camera_angles

# The one-frame file from a real Earth Studio export quoted in the reference notes.
REAL_FRAME = {
    "name": "tiny",
    "width": 1280,
    "height": 720,
    "frameRate": 30,
    "numFrames": 1,
    "durationSeconds": 0.0333,
    "cameraFrames": [
        {
            "position": {"x": -42678.781502606646, "y": 5888848.319876273, "z": 2597862.329064446},
            "rotation": {"x": 113.80464864735724, "y": 0.3799131434521951, "z": 179.83240322335283},
            "coordinate": {"latitude": 23.804093, "longitude": 90.4152376, "altitude": 65545.34379005432},
            "fovVertical": 20,
        }
    ],
    "trackPoints": [],
}

WRITERS = {
    "csv": rf.write_csv,
    "earth-studio": rf.write_earth_studio,
    "tlog": rf.write_tlog,
    "dataflash": rf.write_dataflash_bin,
    "dataflash-text": rf.write_dataflash_text,
    "ulog": rf.write_ulog,
}
SUFFIX = {
    "csv": ".csv",
    "earth-studio": ".json",
    "tlog": ".tlog",
    "dataflash": ".bin",
    "dataflash-text": ".log",
    "ulog": ".ulg",
}


def wrapped_deg(a):
    return np.abs((np.degrees(a) + 180.0) % 360.0 - 180.0)


def assert_matches(rec, truth: rf.Poses, pos_tol=0.02, ang_tol_deg=0.1):
    """The recording's samples are the truth's from `log_start` on: times, positions, angles."""
    first = int(np.argmin(np.abs(truth.t - truth.t[0] - rec.log_start)))
    sl = slice(first, first + len(rec.t))
    np.testing.assert_allclose(rec.t, truth.t[sl] - truth.t[first], atol=1e-3)
    np.testing.assert_allclose(rec.position, truth.position[sl], atol=pos_tol)
    assert wrapped_deg(rec.heading_rad - truth.heading_rad[sl]).max() < ang_tol_deg
    assert np.degrees(np.abs(rec.pitch_rad - truth.pitch_rad[sl])).max() < ang_tol_deg


def test_earth_studio_real_frame_is_nadir_heading_north(tmp_path):
    path = tmp_path / "tiny.json"
    path.write_text(json.dumps(REAL_FRAME))
    track = read_track(str(path))
    assert track.format == "earth-studio"
    assert wrapped_deg(track.heading_rad[0]) < 0.1
    assert abs(math.degrees(track.pitch_rad[0]) + 90.0) < 0.1
    lat, lon, alt = track.geodetic[0]
    c = REAL_FRAME["cameraFrames"][0]["coordinate"]
    assert (
        abs(lat - c["latitude"]) < 1e-6
        and abs(lon - c["longitude"]) < 1e-6
        and abs(alt - c["altitude"]) < 1.0
    )


def test_earth_studio_angles_of_level_and_tilted_cameras():
    poses = rf.Poses(
        np.arange(4.0),
        np.zeros((4, 3)),
        np.radians([0.0, 90.0, 225.0, 300.0]),
        np.radians([0.0, -30.0, 10.0, -89.0]),
        np.zeros(4),
    )
    frames = rf.earth_studio_frames(poses, rf.ORIGIN)
    rot = np.array([[f["rotation"][k] for k in "xyz"] for f in frames])
    lat = np.array([f["coordinate"]["latitude"] for f in frames])
    lon = np.array([f["coordinate"]["longitude"] for f in frames])
    heading, pitch = camera_angles(rot, lat, lon)
    assert wrapped_deg(heading - poses.heading_rad).max() < 1e-6
    np.testing.assert_allclose(np.degrees(pitch), np.degrees(poses.pitch_rad), atol=1e-6)


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_every_format_reads_back_the_flight(tmp_path, fmt):
    truth = rf.orbit_flight(duration=30.0)
    path = WRITERS[fmt](tmp_path / f"flight{SUFFIX[fmt]}", truth)
    assert detect_format(str(path)) == fmt
    rec = load_recording(str(path), origin=rf.ORIGIN)
    assert rec.format == fmt
    assert rec.origin == rf.ORIGIN
    assert_matches(rec, truth)
    if fmt in ("tlog", "dataflash", "dataflash-text", "ulog"):
        assert rec.log_start == pytest.approx(5.5, abs=0.15)
        assert any("on the ground" in n and "before take-off" in n for n in rec.notes)
        assert "gimbal" in rec.angle_source
    else:
        assert rec.log_start == 0.0


@pytest.mark.parametrize("fmt", ["tlog", "dataflash", "ulog"])
def test_vehicle_logs_name_the_take_off_point_as_origin(tmp_path, fmt):
    truth = rf.orbit_flight(duration=20.0)
    path = WRITERS[fmt](tmp_path / f"f{SUFFIX[fmt]}", truth)
    rec = load_recording(str(path))
    assert rec.origin.lat == pytest.approx(rf.ORIGIN.lat, abs=1e-7)
    assert rec.origin.lon == pytest.approx(rf.ORIGIN.lon, abs=1e-7)
    assert rec.origin.alt == pytest.approx(rf.ORIGIN.alt, abs=0.01)


@pytest.mark.parametrize("gimbal", ["earth", "body", "mount"])
def test_tlog_gimbal_yaw_in_either_frame(tmp_path, gimbal):
    truth = rf.orbit_flight(duration=20.0)
    rec = load_recording(str(rf.write_tlog(tmp_path / "g.tlog", truth, gimbal=gimbal)))
    assert_matches(rec, truth)
    assert ("earth frame" if gimbal == "earth" else "yaw from the vehicle's heading") in rec.angle_source


# ---- ArduPilot mounts: the servo mount reports body-frame angles under flags that say otherwise


def _ardupilot_log(tmp_path, fmt: str, truth: rf.Poses, servo: bool, mount_type: int | None):
    path = tmp_path / f"ap{SUFFIX[fmt]}"
    if fmt == "tlog":
        return rf.write_tlog(path, truth, gimbal="servo" if servo else "ardupilot", mount_type=mount_type)
    return WRITERS[fmt](path, truth, mount="servo" if servo else "stabilised", mount_type=mount_type)


@pytest.mark.parametrize("fmt", ["dataflash", "dataflash-text", "tlog"])
def test_servo_mount_angles_are_composed_with_the_vehicle_attitude(tmp_path, fmt):
    truth = rf.leaning(rf.orbit_flight(duration=30.0))
    servo = truth.servo_angles()
    # The data tell the readings apart: read as earth-frame, or added to the vehicle's angles, the
    # servo's angles would be off by degrees.
    assert np.degrees(np.abs(servo[:, 1] - truth.pitch_rad)).max() > 5.0
    added = servo[:, 0] + truth.body_heading_rad
    assert wrapped_deg(added - truth.heading_rad).max() > 2.0
    rec = load_recording(str(_ardupilot_log(tmp_path, fmt, truth, servo=True, mount_type=1)))
    assert_matches(rec, truth, ang_tol_deg=0.05)
    assert "servo mount (MNT1_TYPE 1)" in rec.angle_source and "body-frame" in rec.angle_source


@pytest.mark.parametrize("fmt", ["dataflash", "tlog"])
def test_stabilised_ardupilot_mount_by_its_type(tmp_path, fmt):
    truth = rf.leaning(rf.orbit_flight(duration=30.0))
    rec = load_recording(str(_ardupilot_log(tmp_path, fmt, truth, servo=False, mount_type=8)))
    assert_matches(rec, truth, ang_tol_deg=0.05)
    assert "Siyi mount (MNT1_TYPE 8)" in rec.angle_source


@pytest.mark.parametrize("fmt", ["dataflash", "tlog"])
@pytest.mark.parametrize("servo", [True, False], ids=["servo", "stabilised"])
def test_unknown_ardupilot_mount_type_is_read_in_the_steadier_frame(tmp_path, fmt, servo):
    """Without MNT1_TYPE in the log: a servo mount's angles cancel the vehicle's every lean, so they
    read steadier as body-frame; a stabilised gimbal's read steadier as they are."""
    truth = rf.leaning(rf.orbit_flight(duration=30.0))
    rec = load_recording(str(_ardupilot_log(tmp_path, fmt, truth, servo=servo, mount_type=None)))
    assert_matches(rec, truth, ang_tol_deg=0.05)
    assert "a type the log does not name" in rec.angle_source
    assert ("taken as a servo mount" if servo else "taken as stabilised") in rec.angle_source


@pytest.mark.parametrize("fmt", ["tlog", "ulog"])
def test_a_gimbal_device_status_is_read_by_its_flags(tmp_path, fmt):
    """Not from an ArduPilot autopilot (no ArduPilot HEARTBEAT), or PX4's: roll and pitch to the
    horizon, as MAVLink says, however the vehicle leans."""
    truth = rf.leaning(rf.orbit_flight(duration=30.0))
    rec = load_recording(str(WRITERS[fmt](tmp_path / f"g{SUFFIX[fmt]}", truth, gimbal="body")))
    assert_matches(rec, truth, ang_tol_deg=0.05)
    assert rec.angle_source.startswith("the gimbal (")


@pytest.mark.parametrize("gimbal", ["earth", "body"])
def test_ulog_gimbal_yaw_in_either_frame(tmp_path, gimbal):
    truth = rf.orbit_flight(duration=20.0)
    rec = load_recording(str(rf.write_ulog(tmp_path / "g.ulg", truth, gimbal=gimbal)))
    assert_matches(rec, truth)


@pytest.mark.parametrize("fmt", ["tlog", "ulog", "dataflash"])
def test_without_gimbal_heading_from_the_body_and_pitch_as_told(tmp_path, fmt):
    truth = rf.orbit_flight(duration=20.0)
    path = tmp_path / f"n{SUFFIX[fmt]}"
    if fmt == "dataflash":
        rf.write_dataflash_bin(path, truth, mount=None)
    else:
        WRITERS[fmt](path, truth, gimbal=None)
    rec = load_recording(str(path), pitch_deg=-20.0)
    assert "body heading" in rec.angle_source and "-20" in rec.angle_source
    body = rf.Poses(
        truth.t,
        truth.position,
        truth.body_heading_rad,
        np.full(len(truth.t), math.radians(-20)),
        truth.body_heading_rad,
    )
    assert_matches(rec, body)


def test_csv_without_pitch_column_or_origin(tmp_path):
    truth = rf.orbit_flight(duration=10.0)
    rec = load_recording(str(rf.write_csv(tmp_path / "p.csv", truth, origin=None, pitch=False)), pitch_deg=-5)
    assert rec.origin is None
    assert "no pitch column" in rec.angle_source
    np.testing.assert_allclose(np.degrees(rec.pitch_rad), -5.0)


def test_csv_origin_option_reprojects_positions(tmp_path):
    truth = rf.orbit_flight(duration=10.0)
    path = rf.write_csv(tmp_path / "p.csv", truth)
    other = Origin(rf.ORIGIN.lat + 0.001, rf.ORIGIN.lon, rf.ORIGIN.alt - 10.0)  # 111 m north, 10 m lower
    rec = load_recording(str(path), origin=other)
    np.testing.assert_allclose(
        rec.position - truth.position, np.tile([0.0, -111.2, 10.0], (len(rec.t), 1)), atol=0.3
    )


def test_litchi_waypoints_without_times(tmp_path):
    enu = np.array([[0.0, 0.0, 10.0], [50.0, 0.0, 20.0], [50.0, 60.0, 30.0]])
    path = rf.write_litchi(tmp_path / "m.csv", enu, [0, 90, 180], [-10, -30, -45], stay_ms=[0, 2000, 0])
    assert detect_format(str(path)) == "litchi"
    rec = load_recording(str(path), origin=rf.ORIGIN)
    assert not rec.timed
    np.testing.assert_allclose(rec.position, enu, atol=0.02)
    np.testing.assert_allclose(np.degrees(rec.heading_rad), [0, 90, 180], atol=1e-6)
    np.testing.assert_allclose(np.degrees(rec.pitch_rad), [-10, -30, -45], atol=1e-6)
    np.testing.assert_allclose(rec.holds, [0, 2, 0])


def _csv_rows(tmp_path, t, pos, name="c.csv"):
    lines = ["t,east,north,up,heading,pitch"] + [
        f"{a},{p[0]},{p[1]},{p[2]},10,-5" for a, p in zip(t, pos, strict=True)
    ]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_gps_glitch_dropped_and_reported(tmp_path):
    t = np.arange(0, 10, 0.1)
    pos = np.column_stack([2.0 * t, np.zeros_like(t), np.full_like(t, 20.0)])
    pos[40:43, 0] += 40.0  # three samples 40 m off
    rec = load_recording(_csv_rows(tmp_path, t, pos))
    assert len(rec.t) == len(t) - 3
    note = next(n for n in rec.notes if "jump" in n)
    assert note.startswith("dropped 3 samples that jump 40 m in 0.1 s")
    assert np.abs(rec.position[:, 0] - 2.0 * rec.t).max() < 1e-9


def test_glitch_at_the_start_drops_the_start(tmp_path):
    t = np.arange(0, 5, 0.1)
    pos = np.column_stack([np.zeros_like(t), t, np.full_like(t, 10.0)])
    pos[:2, 1] = 500.0
    rec = load_recording(_csv_rows(tmp_path, t, pos))
    assert len(rec.t) == len(t) - 2 and rec.log_start == pytest.approx(0.2)


def test_repeated_and_unordered_timestamps_and_gaps(tmp_path):
    t = np.concatenate([np.arange(0, 5, 0.5), [4.5, 4.5], np.arange(20, 25, 0.5)])
    t[[1, 2]] = t[[2, 1]]
    pos = np.column_stack([t, np.zeros_like(t), np.full_like(t, 5.0)])
    rec = load_recording(_csv_rows(tmp_path, t, pos))
    assert np.all(np.diff(rec.t) > 0)
    assert any("repeated timestamps" in n and n.startswith("dropped 2") for n in rec.notes)
    assert any(n.startswith("sorted") for n in rec.notes)
    assert rec.gaps == [(4.5, 20.0)]
    assert any("gap" in n and "15.5 s" in n for n in rec.notes)


def test_start_end_window(tmp_path):
    truth = rf.orbit_flight(duration=30.0)
    rec = load_recording(str(rf.write_csv(tmp_path / "w.csv", truth)), start=10.0, end=20.0)
    assert rec.log_start == pytest.approx(10.0) and rec.duration == pytest.approx(10.0, abs=0.11)
    assert_matches(rec, truth)


@pytest.mark.parametrize("fmt", ["tlog", "dataflash", "ulog"])
def test_ground_after_landing_dropped(tmp_path, fmt):
    truth = rf.orbit_flight(duration=30.0)
    back = rf.Poses(
        np.concatenate([truth.t, truth.t[-1] + 0.1 + truth.t]),
        np.vstack([truth.position, truth.position[::-1]]),
        np.concatenate([truth.heading_rad, truth.heading_rad[::-1]]),
        np.concatenate([truth.pitch_rad, truth.pitch_rad[::-1]]),
        np.concatenate([truth.body_heading_rad, truth.body_heading_rad[::-1]]),
    )
    rec = load_recording(str(WRITERS[fmt](tmp_path / f"l{SUFFIX[fmt]}", back)))
    assert any("after landing" in n for n in rec.notes)
    assert rec.duration == pytest.approx(2 * (30.0 - 5.5), abs=0.5)


# ---- broken files


def test_broken_files_are_input_errors(tmp_path):
    truth = rf.orbit_flight(duration=10.0)
    cases = {}
    data = rf.write_tlog(tmp_path / "t.tlog", truth).read_bytes()
    (tmp_path / "short.tlog").write_bytes(data[:30])
    cases["short.tlog"] = "no position messages"
    ulg = rf.write_ulog(tmp_path / "u.ulg", truth).read_bytes()
    (tmp_path / "short.ulg").write_bytes(ulg[:10])
    cases["short.ulg"] = "not a readable ULog file"
    (tmp_path / "bin_fmt_only.bin").write_bytes(
        rf.write_dataflash_bin(tmp_path / "b.bin", truth).read_bytes()[:267]
    )
    cases["bin_fmt_only.bin"] = "no position messages"
    es = rf.write_earth_studio(tmp_path / "e.json", truth).read_text()
    (tmp_path / "short.json").write_text(es[: len(es) // 2])
    cases["short.json"] = "invalid JSON"
    (tmp_path / "words.txt").write_text("hello, world\n1,2\n")
    cases["words.txt"] = "unrecognised flight log format"
    (tmp_path / "empty.csv").write_text("")
    cases["empty.csv"] = "empty"
    (tmp_path / "bad.csv").write_text("t,east,north,up,heading\n0,1,2,3,4\n0.5,x,2,3,4\n")
    cases["bad.csv"] = "bad.csv:3:2: east: expected a number, found 'x'"
    (tmp_path / "one.csv").write_text("t,east,north,up,heading\n0,1,2,3,4\n")
    cases["one.csv"] = "fewer than two usable samples"
    for name, text in cases.items():
        with pytest.raises(InputError) as exc:
            load_recording(str(tmp_path / name))
        assert text in exc.value.message, (name, exc.value.message)


def test_wrong_format_option_is_an_input_error(tmp_path):
    path = rf.write_csv(tmp_path / "c.csv", rf.orbit_flight(duration=5.0))
    with pytest.raises(InputError, match="not a readable ULog"):
        load_recording(str(path), fmt="ulog")
    with pytest.raises(InputError, match="--format: expected one of"):
        load_recording(str(path), fmt="kml")


@settings(max_examples=30, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-500, 500),
            st.floats(-500, 500),
            st.floats(0, 119),
            st.floats(-720, 720),
            st.floats(-90, 90),
        ),
        min_size=2,
        max_size=20,
    )
)
def test_plain_csv_round_trip(tmp_path_factory, rows):
    t = np.arange(len(rows)) * 0.5
    arr = np.array(rows)
    poses = rf.Poses(t, arr[:, :3], np.radians(arr[:, 3]), np.radians(arr[:, 4]), np.radians(arr[:, 3]))
    path = rf.write_csv(tmp_path_factory.mktemp("h") / "h.csv", poses)
    track = read_track(str(path))
    np.testing.assert_allclose(track.enu, poses.position, atol=1e-4)
    assert wrapped_deg(track.heading_rad - poses.heading_rad).max() < 1e-3
    np.testing.assert_allclose(np.degrees(track.pitch_rad), arr[:, 4], atol=1e-3)


def test_damaged_timestamp_dropped(tmp_path):
    t = np.arange(0, 10, 0.1)
    t[50] = 900.0  # one damaged clock value
    pos = np.column_stack([t.clip(0, 10), np.zeros_like(t), np.full_like(t, 5.0)])
    rec = load_recording(_csv_rows(tmp_path, t, pos))
    assert len(rec.t) == len(t) - 1 and rec.duration == pytest.approx(9.9) and not rec.gaps
    assert any(n.startswith("dropped 1 samples whose timestamps stand apart") for n in rec.notes)


def test_damaged_dataflash_bytes_become_a_note_not_output(tmp_path, capfd):
    truth = rf.orbit_flight(duration=20.0)
    data = bytearray(rf.write_dataflash_bin(tmp_path / "d.bin", truth).read_bytes())
    header = data.index(b"\xa3\x95\x81", 3000)  # a POS message's header
    data[header : header + 2] = b"\x00\x00"
    (tmp_path / "damaged.bin").write_bytes(bytes(data))
    rec = load_recording(str(tmp_path / "damaged.bin"))
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""
    assert any("skipped damaged data" in n for n in rec.notes)
    assert len(rec.t) > 100


def test_earth_studio_local_coordinate_space_is_refused(tmp_path):
    doc = json.loads(json.dumps(REAL_FRAME))
    doc["cameraFrames"][0]["position"] = {"x": 12.0, "y": -40.0, "z": 300.0}
    path = tmp_path / "local.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="Coordinate Space: Global"):
        read_track(str(path))


def test_tlog_gimbal_on_its_own_boot_clock_is_timed_by_the_autopilot(tmp_path):
    """A MAVLink gimbal (component 154) stamps GIMBAL_DEVICE_ATTITUDE_STATUS with its own
    time_boot_ms, 1000 s off the autopilot's: its samples are placed by the records' clock."""
    import os
    import struct

    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import ardupilotmega

    class _Sink:
        def write(self, data):
            pass

    ap, gimbal = ardupilotmega.MAVLink(_Sink(), 1, 1), ardupilotmega.MAVLink(_Sink(), 1, 154)
    poses = rf.orbit_flight(duration=20.0)
    lat, lon, alt = geo.enu_to_geodetic(poses.position, rf.ORIGIN)
    q = rf._quat_wxyz(poses.heading_rad, poses.pitch_rad)
    out = bytearray()
    for i, t in enumerate(poses.t):
        ms = int(round(t * 1000))
        stamp = struct.pack(">Q", int(round((rf.T0_UNIX + t) * 1e6)))
        fix = [round(lat[i] * 1e7), round(lon[i] * 1e7), round(alt[i] * 1e3), round(poses.position[i, 2] * 1e3)]
        out += stamp + ap.global_position_int_encode(ms, *fix, 0, 0, 0, 65535).pack(ap)
        status = gimbal.gimbal_device_attitude_status_encode(0, 0, ms + 1_000_000, 64, list(q[i]), 0, 0, 0, 0)
        out += stamp + status.pack(gimbal)
    (tmp_path / "g.tlog").write_bytes(bytes(out))
    rec = load_recording(str(tmp_path / "g.tlog"))
    k = int(round(rec.log_start * 10))
    turned = np.degrees(rec.heading_rad - poses.heading_rad[k : k + len(rec.t)])
    np.testing.assert_allclose(turned - 360.0 * np.round(turned / 360.0), 0.0, atol=0.1)
    np.testing.assert_allclose(np.degrees(rec.pitch_rad), np.degrees(poses.pitch_rad[k : k + len(rec.t)]), atol=0.1)


def test_ulog_ekf_origin_reset_is_converted_into_the_first_frame(tmp_path):
    """PX4 moves its EKF origin (ref_lat/lon/alt) on a reset; x, y, z then count from the new one."""
    import struct

    poses = rf.orbit_flight(duration=20.0)
    moved = Origin(rf.ORIGIN.lat + 0.001, rf.ORIGIN.lon - 0.002, rf.ORIGIN.alt + 3.0)
    half = len(poses.t) // 2
    local = rf.px4_local_ned(poses.position, rf.ORIGIN)
    local[half:] = rf.px4_local_ned(geo.geodetic_to_enu(*geo.enu_to_geodetic(poses.position[half:], rf.ORIGIN), moved),
                                    moved)
    fields = rf.ULOG_TOPICS["vehicle_local_position"]
    out = bytearray(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", rf.BOOT_US)) + rf._ulog_msg("B", bytes(40))
    out += rf._ulog_msg("F", f"vehicle_local_position:{''.join(f'{t} {n};' for t, n in fields)}".encode())
    out += rf._ulog_msg("A", struct.pack("<BH", 0, 0) + b"vehicle_local_position")
    code = struct.Struct("<H" + "".join(rf._ULOG_CODES[t] for t, _ in fields))
    for i, (t, ned) in enumerate(zip(poses.t, local, strict=True)):
        ref = rf.ORIGIN if i < half else moved
        us = rf.BOOT_US + int(round(t * 1e6))
        row = code.pack(0, us, *ned, float(poses.body_heading_rad[i]), ref.lat, ref.lon, ref.alt)
        out += rf._ulog_msg("D", row)
    (tmp_path / "reset.ulg").write_bytes(bytes(out))
    rec = load_recording(str(tmp_path / "reset.ulg"))
    assert rec.origin == rf.ORIGIN and any("reset 1 time" in n for n in rec.notes), rec.notes
    k = int(round(rec.log_start * 10))
    np.testing.assert_allclose(rec.position, poses.position[k : k + len(rec.t)], atol=0.01)
