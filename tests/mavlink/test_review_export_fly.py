"""Review of issue 5 (`export` and `fly`) by testing: what a real autopilot, a consumer app or a user
with real files would run into. Each known bug is an xfail(strict) test that flips when it is fixed;
the other tests guard behaviour that was checked and found right.

The vehicle peers below extend tests/mav_peer.Peer with what the real firmwares do to stored items
(read from AP_Mission.cpp and PX4's mavlink_mission.cpp), which the shared peer does not model.
"""

from __future__ import annotations

import csv
import io
import json
import math
from types import SimpleNamespace

import numpy as np
import pymap3d
import pytest

from tests.conftest import run_cli
from tests.export.test_export_common import ORIGIN, arc_trajectory, build
from tests.mav_peer import PX4, Faults, Peer
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.base.geo import Origin, geodetic_to_enu
from wyfiwyg_cli.export.formats import FORMATS, ExportOptions, export_trajectory
from wyfiwyg_cli.export.mavlink_items import ARDUPILOT_SETTLE_S, mission_items
from wyfiwyg_cli.export.waypoints import Waypoint, WaypointPlan, choose_waypoints
from wyfiwyg_cli.mavlink import mission as mp
from wyfiwyg_cli.mavlink.flight import FlyOptions, home_item, prepare
from wyfiwyg_cli.mavlink.link import connect
from wyfiwyg_cli.mavlink.state import VehicleInfo
from wyfiwyg_cli.mission.items import FRAME_GLOBAL_RELATIVE_ALT
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.shotfile.types import Limits

# The timeout is a hang guard: several exports simulate ArduPilot's engine, slow on a loaded machine.
pytestmark = [pytest.mark.usefixtures("fast_clock"), pytest.mark.timeout(60)]
FAST = mp.Timeouts(default=0.15, item=0.05, retries=5)
LIMITS = Limits(min_altitude=5.0, max_altitude=60.0,
                fence=np.array([[-20.0, -20.0], [50.0, -20.0], [50.0, 50.0], [-20.0, 50.0]]),
                max_distance=100.0)

SHOT = """version: 1
name: review reveal
origin: {{lat: {lat}, lon: {lon}, alt: {alt}}}
limits: {{max_altitude: 60, fence: [[-30, -40], [40, -40], [40, 30], [-30, 30]]}}
keyframes:
  - {{position: [0, -30, 3], heading: 0, pitch: 0}}
  - {{position: [0, -20, 15], heading: 10, pitch: -15, hold: 1.5}}
  - {{position: [20, 0, 25], heading: -30, pitch: -30, time: 12}}
"""


@pytest.fixture(scope="module")
def arc():
    return arc_trajectory()


@pytest.fixture(scope="module")
def shot_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("review") / "reveal.yaml"
    path.write_text(SHOT.format(lat=ORIGIN.lat, lon=ORIGIN.lon, alt=ORIGIN.alt))
    return path


def _f32(x: float) -> float:
    return float(np.float32(x))


class ArduCopterStorage(Peer):
    """Stores items the way AP_Mission does: NAV_TAKEOFF keeps only param1 (minimum pitch, plane only)
    and its location; param2-4 read back as 0 (AP_Mission.cpp, mavlink_int_to_mission_cmd)."""

    def _on_MISSION_ITEM_INT(self, msg, now) -> None:
        if msg.command == 22:
            msg.param2 = msg.param3 = msg.param4 = 0.0
        super()._on_MISSION_ITEM_INT(msg, now)


class PX4Storage(Peer):
    """Stores NAV yaw the way PX4 does: yaw = wrap_2pi(radians(param4)) in float32, read back as
    degrees(yaw) (mavlink_mission.cpp parse_/format_mavlink_mission_item)."""

    def _on_MISSION_ITEM_INT(self, msg, now) -> None:
        if msg.command in (16, 21, 22) and msg.frame != 2 and not math.isnan(msg.param4):
            two_pi = np.float32(2 * math.pi)
            yaw = np.float32(math.radians(msg.param4))
            if not (0 <= yaw < two_pi):
                yaw = np.float32(yaw - two_pi * np.floor(yaw / two_pi))
            msg.param4 = _f32(math.degrees(yaw))
        super()._on_MISSION_ITEM_INT(msg, now)


def _ap_mission(traj):
    wp = choose_waypoints(traj)
    return [home_item(ORIGIN), *mission_items(wp, ORIGIN, "ardupilot")]


def _upload_problems(peer, sent) -> list[str]:
    """What upload_verified objects to (empty when the read-back matches)."""
    link = connect(peer.url, timeout=3)
    try:
        mp.upload_verified(link, sent, mp.MISSION, FAST)
    except LinkError as exc:
        return exc.lines()
    finally:
        link.close()
    return []


# ---- MAVLink missions against what real firmware stores


def test_ardupilot_upload_verifies_against_arducopters_storage(arc):
    sent = _ap_mission(arc)
    assert sent[1].command == 22 and sent[1].params[3] == pytest.approx(80.0)
    with ArduCopterStorage(faults=Faults(legacy_requests=True, ardupilot_readback=True)) as peer:
        problems = _upload_problems(peer, sent)
    assert len(peer.missions[0]) == len(sent)
    assert problems == []  # today: ["...", "item 1: param4 80 -> 0"]


def test_ardupilot_storage_peer_still_passes_a_north_facing_takeoff():
    """The peer above is fair: with a take-off yaw of 0 the same upload verifies."""
    sent = [home_item(ORIGIN), mp.MissionItem(22, FRAME_GLOBAL_RELATIVE_ALT, (0, 0, 0, 0), ORIGIN.lat,
                                              ORIGIN.lon, 10.0),
            mp.MissionItem(16, FRAME_GLOBAL_RELATIVE_ALT, (0, 0, 0, 45.0), ORIGIN.lat + 1e-4, ORIGIN.lon, 10.0)]
    with ArduCopterStorage(faults=Faults(legacy_requests=True, ardupilot_readback=True)) as peer:
        assert _upload_problems(peer, sent) == []


def _north_facing_traj():
    """A straight 20 m leg north, camera facing north with solver noise just below 0 deg."""
    t = np.linspace(0.0, 10.0, 101)
    vel = np.column_stack([np.zeros_like(t), 2.0 * np.sin(np.pi * t / 10.0) ** 2, np.zeros_like(t)])
    traj = build(t, vel, np.zeros_like(t), np.zeros((100, 2)), np.array([0.0, 0.0, 15.0]),
                 heading0=-1e-9, pitch0=-0.2)
    return traj


def test_px4_upload_verifies_a_north_facing_mission():
    wp = choose_waypoints(_north_facing_traj())
    sent = mission_items(wp, ORIGIN, "px4")
    # Solver noise just below north is written as 0, not 359.999…, which float32 storage would make 360.
    assert [it.params[3] for it in sent if it.command == 16][0] == 0.0
    with PX4Storage(PX4) as peer:
        assert _upload_problems(peer, sent) == []  # today: "item N: param4 360 -> 0"


def test_px4_storage_peer_passes_ordinary_headings(arc):
    """float32 and the radian round trip of PX4 are within compare's tolerance away from north."""
    sent = mission_items(choose_waypoints(arc), ORIGIN, "px4")
    with PX4Storage(PX4) as peer:
        assert _upload_problems(peer, sent) == []
    assert [m.command for m in peer.missions[0]] == [it.command for it in sent]
    assert 115 not in [m.command for m in peer.missions[0]]


# ---- frames: the mission's relative altitudes are relative to the vehicle's home


def _fake_result(shot_file, traj):
    return SimpleNamespace(shot=load_shot(shot_file), trajectory=traj, summary={})


def test_mission_altitudes_account_for_a_home_higher_than_the_origin(shot_file, arc):
    result = _fake_result(shot_file, arc)
    o = result.shot.origin
    home = Origin(o.lat, o.lon, o.alt + 30.0)
    info = VehicleInfo("ardupilot", False, None, home, np.zeros(3))
    prepared = prepare(result, FlyOptions(mode="mission"), "ardupilot", info)
    near = next(c for c in prepared.checks if c.name == "origin near home")
    nav = [it for it in prepared.items[1:] if it.command == 16]
    wps = prepared.waypoint_plan.waypoints
    converted = all(abs(it.z - (w.position[2] - 30.0)) < 0.01 for it, w in zip(nav, wps, strict=True))
    assert near.status == "fail" or converted


def test_mission_home_item_is_the_vehicles_home(shot_file, arc):
    result = _fake_result(shot_file, arc)
    o = result.shot.origin
    home = Origin(o.lat + 1e-5, o.lon, o.alt)
    info = VehicleInfo("ardupilot", False, None, home, np.zeros(3))
    prepared = prepare(result, FlyOptions(mode="mission"), "ardupilot", info)
    assert prepared.items[0].x == home.lat and prepared.items[0].frame == 0
    assert prepared.items[0].z == pytest.approx(home.alt)
    near = next(c for c in prepared.checks if c.name == "origin near home")
    assert near.status == "pass" and "1.1 m" in near.detail


def test_stream_starts_where_the_vehicle_is(shot_file, arc):
    result = _fake_result(shot_file, arc)
    here = np.array([7.0, -4.0, 0.0])
    info = VehicleInfo("ardupilot", True, None, None, here)
    sp = prepare(result, FlyOptions(mode="stream"), "ardupilot", info).setpoints
    assert sp.position[0] == pytest.approx(here)
    assert np.linalg.norm(sp.velocity[0]) < 1e-9
    k = int(np.searchsorted(sp.t, sp.phases[-1][1]))
    assert sp.position[k] == pytest.approx(arc.position[0], abs=1e-6)
    # No jump between consecutive setpoints larger than the profile's speed allows.
    step = np.linalg.norm(np.diff(sp.position, axis=0), axis=1) / np.diff(sp.t)
    assert step.max() <= result.shot.vehicle.max_horizontal_speed + 1e-6


# ---- the engine model behind the reported deviation


def test_mavlink_gimbal_items_are_flown_within_the_reported_deviation(arc):
    exported = export_trajectory(arc, FORMATS["qgc-plan"], ORIGIN, "arc", LIMITS, ExportOptions())
    wps = exported.plan.waypoints
    step = max(abs(b.gimbal_pitch_deg - a.gimbal_pitch_deg) for a, b in zip(wps, wps[1:], strict=False))
    # The gimbal item steps the pitch at the start of its leg: the reported deviation counts that step,
    # so a mission reported within tolerance has no leg whose pitch jumps by more than the tolerance.
    assert exported.plan.max_deviation_deg >= step - 1e-9
    assert not exported.within_tolerance or step <= exported.plan.tolerance_deg + 1e-9


# ---- file formats as their consumers read them


def _signed_area(xy) -> float:
    x, y = np.asarray(xy, float).T
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_qgc_plan_is_strict_json_with_a_clockwise_fence_and_band(arc):
    exported = export_trajectory(arc, FORMATS["qgc-plan"], ORIGIN, "arc", LIMITS, ExportOptions())

    def no_constants(token):
        raise AssertionError(f"non-JSON token {token}")

    doc = json.loads(exported.data, parse_constant=no_constants)
    assert {"fileType", "version", "groundStation", "mission"} <= doc.keys()
    mission = doc["mission"]
    assert {"plannedHomePosition", "items", "firmwareType"} <= mission.keys() and mission["version"] == 2
    for it in mission["items"]:
        assert {"type", "frame", "command", "autoContinue", "params"} <= it.keys()
        assert len(it["params"]) == 7 and isinstance(it["autoContinue"], bool)
    assert not any(p is None for it in mission["items"] for p in it["params"])  # ArduPilot: no NaN
    polygon = doc["geoFence"]["polygons"][0]["polygon"]  # [lat, lon] pairs
    assert _signed_area([(lon, lat) for lat, lon in polygon]) < 0  # clockwise
    enu = geodetic_to_enu(np.array(polygon)[:, 0], np.array(polygon)[:, 1], ORIGIN.alt, ORIGIN)
    assert sorted(map(tuple, np.round(enu[:, :2], 2))) == sorted(map(tuple, LIMITS.fence))
    assert doc["geoFence"]["circles"][0]["circle"]["radius"] == 100.0
    # Positional items are relative to home: the first waypoint sits at the plan's first altitude.
    first = next(it for it in mission["items"] if it["command"] == 16)
    assert first["frame"] == 3 and first["params"][6] == pytest.approx(arc.position[0, 2], abs=1e-3)


@pytest.mark.parametrize("origin", [
    Origin(64.1466, 179.99990, 5.0),  # just west of the antimeridian: the arc crosses it
    Origin(-77.8463, 166.6683, 20.0),  # McMurdo: far south, longitudes shrink
], ids=["antimeridian", "far-south"])
def test_wpl_positions_round_trip_anywhere(arc, origin):
    exported = export_trajectory(arc, FORMATS["wpl"], origin, "arc", None, ExportOptions())
    rows = [line.split("\t") for line in exported.data.splitlines()[1:]]
    assert all(len(r) == 12 for r in rows)
    nav = [r for r in rows if r[3] == "16" and r[2] == "3"]
    lat = np.array([float(r[8]) for r in nav])
    lon = np.array([float(r[9]) for r in nav])
    assert np.all(np.abs(lon) <= 180.0) and np.all(np.abs(lat) <= 90.0)
    enu = geodetic_to_enu(lat, lon, origin.alt, origin)
    wps = exported.plan.waypoints
    assert np.max(np.abs(enu[:, :2] - np.array([w.position[:2] for w in wps]))) < 0.01
    assert [float(r[10]) for r in nav] == pytest.approx([w.position[2] for w in wps], abs=1e-6)


def test_litchi_rows_follow_the_header_and_record_once(arc):
    exported = export_trajectory(arc, FORMATS["litchi"], ORIGIN, "arc", None, ExportOptions())
    rows = list(csv.reader(io.StringIO(exported.data)))
    header, body = rows[0], rows[1:]
    assert len(header) == 46 and all(len(r) == 46 for r in body)
    cols = {name: [r[i] for r in body] for i, name in enumerate(header)}
    actions = [(r[header.index(f"actiontype{k}")], r[header.index(f"actionparam{k}")])
               for r in body for k in range(1, 16)]
    assert sum(a == "2" for a, _ in actions) == 1 and sum(a == "3" for a, _ in actions) == 1
    assert all(-90 <= float(p) <= 30 for p in cols["gimbalpitchangle"])
    assert all(0 <= float(h) < 360 for h in cols["heading(deg)"])
    assert len(body) == exported.plan.count


# ---- the CLI contract


def test_export_json_is_the_only_stdout_and_names_deviation(shot_file, tmp_path):
    target = tmp_path / "out.plan"
    r = run_cli("export", shot_file, "--format", "qgc-plan", "-o", target, "--json", "--accept-timing")
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert any("deviation" in k for k in summary)
    assert summary["max_deviation_m"] <= summary["tolerance_m"]
    assert summary["max_deviation_deg"] <= summary["tolerance_deg"]
    doc = json.loads(target.read_text())
    nav = [it for it in doc["mission"]["items"] if it["command"] == 16]
    assert len(nav) == summary["waypoints"] and str(target) in r.stderr


def test_export_into_a_directory_is_a_usage_error_without_traceback(shot_file, tmp_path):
    r = run_cli("export", shot_file, "--format", "wpl", "-o", tmp_path)
    assert r.exit_code == 2 and f"{tmp_path}: is a directory" in r.stderr


def test_export_that_cannot_write_does_not_report_written(shot_file, tmp_path):
    (tmp_path / "a-file").write_text("")
    r = run_cli("export", shot_file, "--format", "wpl", "-o", tmp_path / "a-file" / "x.wpl", "--json",
                "--accept-timing")
    assert r.exit_code == 1
    assert r.stdout == "" or json.loads(r.stdout)["written"] is False


def test_export_shot_with_bom_and_windows_line_endings(tmp_path):
    shot = tmp_path / "win.yaml"
    shot.write_bytes(b"\xef\xbb\xbf" + SHOT.format(lat=ORIGIN.lat, lon=ORIGIN.lon, alt=ORIGIN.alt)
                     .replace("\n", "\r\n").encode())
    r = run_cli("export", shot, "--format", "geojson", "-o", tmp_path / "win.geojson")
    assert r.exit_code == 0, r.stderr
    doc = json.loads((tmp_path / "win.geojson").read_text())
    assert doc["features"][0]["geometry"]["type"] == "LineString"


def test_fly_dry_run_json_skips_what_needs_a_vehicle(shot_file):
    r = run_cli("fly", shot_file, "--dry-run", "--json", "--mode", "mission", "--accept-timing")
    assert r.exit_code == 0, r.stderr
    report = json.loads(r.stdout)
    status = {c["name"]: c["status"] for c in report["checks"]}
    assert status["origin"] == "pass" and status["origin near home"] == "skipped"
    assert status["speeds"] == "skipped" and status["fence"] == "pass"
    assert report["dry_run"] is True and report["would_send"]["mission"][0].startswith("NAV_WAYPOINT")


def test_fly_dry_run_outside_the_fence_is_exit_3(tmp_path):
    shot = tmp_path / "out.yaml"
    shot.write_text(SHOT.format(lat=ORIGIN.lat, lon=ORIGIN.lon, alt=ORIGIN.alt)
                    .replace("[[-30, -40], [40, -40], [40, 30], [-30, 30]]", "[[5, -40], [40, -40], [40, 30], [5, 30]]")
                    .replace("[0, -30, 3]", "[10, -30, 3]").replace("[0, -20, 15]", "[10, -20, 15]"))
    r = run_cli("fly", shot, "--dry-run", "--mode", "stream")
    # The take-off point (the origin) is outside the fence, so the approach leaves it.
    assert r.exit_code == 3, r.stdout + r.stderr
    assert "fence" in r.stderr and "nothing was sent" in r.stderr


def test_fly_without_origin_says_how_to_give_one(tmp_path):
    shot = tmp_path / "bare.yaml"
    shot.write_text("\n".join(line for line in SHOT.format(lat=0, lon=0, alt=0).splitlines()
                              if not line.startswith("origin")))
    r = run_cli("fly", shot, "--dry-run")
    assert r.exit_code == 2 and "--origin" in r.stderr and str(shot) in r.stderr


def test_waypoint_engine_deviation_is_measured_on_the_written_waypoints(arc):
    plan = choose_waypoints(arc, 0.5, 2.0)
    from wyfiwyg_cli.export.waypoints import simulate

    p, h, g = simulate(plan.waypoints, arc.t)
    assert float(np.max(np.linalg.norm(p - arc.position, axis=1))) == pytest.approx(plan.max_deviation_m)
    assert plan.max_deviation_m <= 0.5 and plan.within_tolerance
    assert isinstance(plan, WaypointPlan) and all(isinstance(w, Waypoint) for w in plan.waypoints)


class ArduPilotSequencing(Peer):
    """ArduPilot's MissionItemProtocol::handle_mission_item: an item whose seq is not the one being
    requested (a duplicate) is answered with MISSION_ACK(INVALID_SEQUENCE) and the upload goes on."""

    def _on_MISSION_ITEM_INT(self, msg, now) -> None:
        up = self._upload
        if up is not None and msg.mission_type == up["type"] and msg.seq != len(up["items"]):
            self.mav.mission_ack_send(255, 190, 13, msg.mission_type)
            return
        super()._on_MISSION_ITEM_INT(msg, now)


def test_ardupilot_upload_survives_a_duplicated_request(arc):
    sent = _ap_mission(arc)
    with ArduPilotSequencing(faults=Faults(duplicate_requests={2}, legacy_requests=True)) as peer:
        problems = _upload_problems(peer, sent)
    assert problems == []
    assert [m.command for m in peer.missions[0]] == [it.command for it in sent]


def _hold_in_the_middle():
    """North 4 m, hover 1.9 s (not a whole number of seconds), north 4.5 m."""
    t = np.linspace(0.0, 10.0, 101)

    def bump(a, b):
        s = np.clip((t - a) / (b - a), 0.0, 1.0)
        return np.where((t > a) & (t < b), np.sin(np.pi * s) ** 2, 0.0)

    vel = np.column_stack([np.zeros_like(t), 2.0 * bump(0.0, 4.0) + 2.0 * bump(5.5, 10.0), np.zeros_like(t)])
    return build(t, vel, np.zeros_like(t), np.zeros((100, 2)), np.array([0.0, 0.0, 15.0]), heading0=0.3,
                 pitch0=-0.2)


def test_ardupilot_holds_keep_their_fraction_of_a_second():
    wp = choose_waypoints(_hold_in_the_middle())
    holds = [w.hold_s for w in wp.waypoints]
    assert max(holds) == pytest.approx(1.9, abs=0.11)
    items = mission_items(wp, ORIGIN, "ardupilot", video=False)
    flown, nav = [], -1
    for it in items:
        if it.command == 16:
            flown.append(float(int(it.params[0])))  # what AP_Mission keeps
            nav += 1
        elif it.command == 93 and nav >= 0:
            flown[nav] += it.params[0]
    # the first waypoint also gets ArduPilot's settling delay before the shot starts
    assert flown[0] == pytest.approx(holds[0] + ARDUPILOT_SETTLE_S, abs=0.05)
    assert flown[1:] == pytest.approx(holds[1:], abs=0.05)


def test_ardupilot_fence_band_floor_is_active():
    from wyfiwyg_cli.mavlink.fence import upload_fence

    limits = Limits(min_altitude=5.0, max_altitude=60.0, fence=LIMITS.fence, max_distance=None)
    with Peer(params={"FENCE_TYPE": 7.0, "FENCE_ENABLE": 0.0, "FENCE_ALT_MIN": -10.0}) as peer:
        link = connect(peer.url, timeout=3)
        try:
            summary = upload_fence(link, limits, ORIGIN, FAST)
        finally:
            link.close()
        assert summary["fence_items"] == 4 and peer.params["FENCE_ALT_MIN"] == 5.0
        assert [m.command for m in peer.missions[1]] == [5001] * 4
    fence_type = int(peer.params["FENCE_TYPE"])
    assert fence_type & 8 and fence_type & 4 and fence_type & 1


def test_geojson_cuts_a_path_that_crosses_the_antimeridian(arc):
    origin = Origin(64.1466, 179.99990, 5.0)
    exported = export_trajectory(arc, FORMATS["geojson"], origin, "arc", None, ExportOptions())
    path = json.loads(exported.data)["features"][0]["geometry"]
    lines = path["coordinates"] if path["type"] == "MultiLineString" else [path["coordinates"]]
    for line in lines:
        lon = np.array([c[0] for c in line])
        assert np.max(np.abs(np.diff(lon))) < 1.0  # no segment spans the globe


def _closed_tcp_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_fly_refused_tcp_connection_keeps_stdout_clean(shot_file, monkeypatch):
    import time

    monkeypatch.setattr(time, "sleep", lambda s: None)  # pymavlink sleeps 1 s between its retries
    r = run_cli("fly", shot_file, "--connect", f"tcp:127.0.0.1:{_closed_tcp_port()}", "--connect-timeout", "0.5",
                "--json")
    assert r.exit_code == 1 and "cannot open the connection" in r.stderr
    assert r.stdout == ""


def test_geojson_carries_a_max_distance_limit_and_the_band(arc):
    limits = Limits(min_altitude=5.0, max_altitude=60.0, fence=None, max_distance=80.0)
    exported = export_trajectory(arc, FORMATS["geojson"], ORIGIN, "arc", limits, ExportOptions())
    fences = [f for f in json.loads(exported.data)["features"] if f["properties"]["kind"] == "fence"]
    assert fences and fences[0]["properties"]["max_altitude_m"] == 60.0


EKF = (47.3977, 8.5456, 488.0)  # the shared peer's EKF origin (and home)
TINY_EAST = """version: 1
name: tiny east
origin: {{lat: {:.7f}, lon: {:.7f}, alt: {:.1f}}}
limits: {{max_altitude: 40, max_distance: 60}}
keyframes:
  - {{name: a, position: [0, 0, 10], heading: 90, pitch: -10, time: 0}}
  - {{name: b, position: [6, 4, 10], heading: 110, pitch: -20, time: 2.5}}
""".format(*EKF)


def test_fly_mission_to_arducopter_with_an_east_facing_start(tmp_path):
    shot = tmp_path / "east.yaml"
    shot.write_text(TINY_EAST)
    with ArduCopterStorage(faults=Faults(legacy_requests=True, ardupilot_readback=True)) as peer:
        r = run_cli("fly", shot, "--connect", peer.url, "--json", "--accept-timing")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["verified"] is True


CONTROL_NAMES = """version: 1
name: "bell\\u0007 & <shot>"
origin: {lat: 47.39, lon: 8.54, alt: 400}
keyframes:
  - {name: "k\\u0001", position: [0, 0, 10], heading: 0, pitch: 0}
  - {position: [10, 0, 10], heading: 10, pitch: -10, time: 5}
"""


@pytest.mark.parametrize("fmt", ["kml", "dji-kmz"])
def test_names_with_control_characters_still_give_well_formed_xml(tmp_path, fmt):
    import zipfile

    from lxml import etree

    shot = tmp_path / "ctl.yaml"
    shot.write_text(CONTROL_NAMES)
    target = tmp_path / f"ctl.{fmt}"
    r = run_cli("export", shot, "--format", fmt, "-o", target)
    if r.exit_code == 2:  # rejected as input: also a fix
        return
    assert r.exit_code == 0, r.stderr
    if fmt == "kml":
        texts = [target.read_bytes()]
    else:
        with zipfile.ZipFile(target) as zf:
            texts = [zf.read(n) for n in zf.namelist()]
    for text in texts:
        etree.fromstring(text)


def test_px4_heading_steps_are_counted_in_the_reported_deviation(arc):
    exported = export_trajectory(arc, FORMATS["qgc-plan"], ORIGIN, "arc", LIMITS, ExportOptions(firmware="px4"))
    wps = exported.plan.waypoints
    step = max(abs(b.heading_deg - a.heading_deg) for a, b in zip(wps, wps[1:], strict=False))
    assert 115 not in [it["command"] for it in json.loads(exported.data)["mission"]["items"]]
    # PX4 turns to each waypoint's yaw at the start of the leg: the deviation counts that step.
    assert exported.plan.max_deviation_deg >= step - 1e-9
    assert not exported.within_tolerance or step <= exported.plan.tolerance_deg + 1e-9


HOVER = """version: 1
name: hover
origin: {lat: 47.39, lon: 8.54, alt: 400}
keyframes:
  - {position: [0, 0, 10], heading: 30, pitch: -10}
  - {position: [0, 0, 10], heading: 30, pitch: -10, time: 6}
"""


def test_litchi_hover_shot_is_a_flyable_mission(tmp_path):
    shot = tmp_path / "hover.yaml"
    shot.write_text(HOVER)
    target = tmp_path / "hover.csv"
    r = run_cli("export", shot, "--format", "litchi", "-o", target, "--json")
    if r.exit_code == 3:
        assert not target.exists() and "waypoint" in r.stderr
        return
    assert r.exit_code == 0, r.stderr
    rows = list(csv.reader(io.StringIO(target.read_text())))[1:]
    assert len(rows) >= 2


def test_litchi_pan_in_place_has_no_coincident_waypoints(tmp_path):
    shot = tmp_path / "pan.yaml"
    shot.write_text(HOVER.replace("heading: 30, pitch: -10, time: 6", "heading: 90, pitch: -10, time: 8")
                    .replace("heading: 30", "heading: 0"))
    target = tmp_path / "pan.csv"
    r = run_cli("export", shot, "--format", "litchi", "-o", target)
    if r.exit_code == 3:
        return
    assert r.exit_code == 0, r.stderr
    rows = list(csv.reader(io.StringIO(target.read_text())))[1:]
    lat = np.array([float(row[0]) for row in rows])
    lon = np.array([float(row[1]) for row in rows])
    enu = geodetic_to_enu(lat, lon, np.full(len(rows), 400.0), Origin(47.39, 8.54, 400.0))
    assert np.all(np.linalg.norm(np.diff(enu, axis=0), axis=1) >= 0.5)


LOCATION_SCALING_FACTOR = 0.011131884502145034  # ArduPilot AP_Math/location.h: m per 1e-7 deg, R = 6378100


def _ardupilot_local_ne(lat, lon, origin: Origin) -> np.ndarray:
    """Where ArduPilot's EKF puts a WGS84 point in its local frame (Location::get_distance_NE)."""
    dlat = round(lat * 1e7) - round(origin.lat * 1e7)
    dlon = round(lon * 1e7) - round(origin.lon * 1e7)
    scale = math.cos(math.radians((lat + origin.lat) / 2))
    return np.array([dlat * LOCATION_SCALING_FACTOR, dlon * LOCATION_SCALING_FACTOR * scale])


def test_ardupilot_setpoints_land_on_the_plan_in_its_own_local_frame():
    from wyfiwyg_cli.mavlink.state import survey

    origin = Origin(*EKF)
    with Peer() as peer:
        link = connect(peer.url, timeout=3)
        try:
            frame = survey(link, origin).frame
        finally:
            link.close()
    assert frame.source == "EKF origin"
    enu = np.array([224.0, 224.0, 20.0])
    lat, lon, _ = pymap3d.enu2geodetic(*enu, origin.lat, origin.lon, origin.alt)
    sent = frame.to_local_ned(enu)
    assert np.linalg.norm(sent[:2] - _ardupilot_local_ne(lat, lon, Origin(*EKF))) < 0.1


class StraysAfterMissionStart(Peer):
    """An ArduCopter that starts the mission and then reports itself 50 m off the plan (wind, a bad
    compass): what the corridor watch is for."""

    def _reported(self, now: float):
        x, y, z = super()._reported(now)
        started = any(r.msg.command == 300 for r in self.commands)
        return (x + 50.0, y, z) if started else (x, y, z)


def test_fly_mission_with_arm_watches_the_corridor(tmp_path):
    shot = tmp_path / "east.yaml"
    shot.write_text(TINY_EAST.replace("heading: 90", "heading: 0").replace("heading: 110", "heading: 20"))
    with StraysAfterMissionStart(faults=Faults(ardupilot_readback=True)) as peer:
        r = run_cli("fly", shot, "--connect", peer.url, "--arm", "--yes", "--corridor", "5", "--link-timeout", "1",
                    "--accept-timing")
        assert 300 in peer.command_ids()
        assert r.exit_code == 1 and "corridor" in r.stderr
        peer.wait_until(lambda: 17 in peer.modes() or 5 in peer.modes(), timeout=0.5)
    assert peer.modes()[-1] in (17, 5)  # BRAKE or LOITER


def test_litchi_speeds_stay_within_djis_waypoint_speed_range():
    t = np.linspace(0.0, 10.0, 101)
    ramp = np.clip(t / 2.0, 0.0, 1.0) * np.clip((10.0 - t) / 2.0, 0.0, 1.0)
    vel = np.column_stack([20.0 * ramp, np.zeros_like(t), np.zeros_like(t)])
    fast = build(t, vel, np.zeros_like(t), np.zeros((100, 2)), np.array([0.0, 0.0, 30.0]), heading0=1.5)
    exported = export_trajectory(fast, FORMATS["litchi"], ORIGIN, "fast", None, ExportOptions())
    rows = list(csv.reader(io.StringIO(exported.data)))
    speeds = [float(r[rows[0].index("speed(m/s)")]) for r in rows[1:]]
    assert max(speeds) <= 15.0 or not exported.within_tolerance
