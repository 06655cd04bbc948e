"""Keep-out objects (format version 2) on the legs `fly` adds to the plan: the approach routed over
them, the autopilot's RTL checked against them, and exclusion fences."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from tests.mav_peer import Peer
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.mission import legs, route
from wyfiwyg_cli.shotfile import scene
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.shotfile.types import SceneObject
from wyfiwyg_cli.shotfile.vehicle import PROFILES

pytestmark = [pytest.mark.usefixtures("fast_clock"), pytest.mark.timeout(60)]
EKF = (47.3977, 8.5456, 488.0)
VEHICLE = PROFILES["default"]

# Take-off at the origin, a wall 50 m south of it, the shot behind the wall: the straight approach at
# the first pose's 3 m would cross the wall (10 m high, clearance 2 m: 12 m grown).
SHOT = """version: 2
name: behind the wall
origin: {lat: %(lat).8f, lon: %(lon).8f, alt: %(alt).3f}
vehicle: {base: default, max_horizontal_jerk: 5, max_vertical_jerk: 5}
limits: {max_altitude: %(ceiling)g}
keyframes:
  - {name: low, position: [0, -60, 3], heading: 0, pitch: 0, time: 0}
  - {name: aside, position: [8, -62, 5], heading: 20, pitch: -10, time: 5}
scene:
  - {name: wall, box: {center: [0, -50, 5], size: [40, 1, 10]}}
  - {name: far tower, cylinder: {center: [60, 30, 15], radius: 3, height: 30}}
  - {name: shed, box: {center: [-40, 20, 2], size: [4, 6, 4], heading: 30}, clearance: 3}
"""


def shot_file(tmp_path, ceiling=80.0, name="wall.yaml"):
    path = tmp_path / name
    path.write_text(SHOT % {"lat": EKF[0], "lon": EKF[1], "alt": EKF[2], "ceiling": ceiling})
    return path


def run(*args):
    return CliRunner().invoke(app, ["fly", *map(str, args), "--accept-timing"])


def checks_of(report) -> dict:
    return {c["name"]: c for c in report["checks"]}


def dry_run(path, *extra) -> tuple[dict, dict]:
    """A dry run that passes preflight: its report and its keep-out check."""
    r = run(path, "--dry-run", "--json", *extra)
    assert r.exit_code == 0, r.stderr
    report = json.loads(r.stdout)
    return report, checks_of(report)["keep-out"]


WALL = SceneObject("box", "wall", np.array([0.0, -50.0, 5.0]), np.array([40.0, 1.0, 10.0]), clearance=2.0,
                   keep_out=True)


def test_the_approach_climbs_over_the_wall_crosses_and_descends_within_the_limits():
    from tests.mavlink.test_fly import line

    traj = line(start=(0.0, -60.0, 3.0), vel=(1.0, 0.0, 0.0))
    r = route.route_to(np.zeros(3), traj.position[0], [WALL])
    assert r.blocked is None and r.cruise == pytest.approx(12.0) and r.over == (WALL,)
    sp = legs.approach(VEHICLE, np.zeros(3), 0.0, traj, 10.0, r)
    assert [p[0] for p in sp.phases] == ["climb", "approach", "descent"]
    # Every setpoint, and every straight piece between two of them, keeps the clearance.
    assert np.min(scene.segment_distance(sp.position[:-1], sp.position[1:], [WALL])[0]) >= -1e-6
    assert sp.position[-1] == pytest.approx(traj.position[0]) and np.allclose(sp.velocity[[0, -1]], 0.0)
    assert np.max(np.linalg.norm(sp.velocity[:, :2], axis=1)) <= VEHICLE.cruise_speed + 1e-9
    assert np.max(sp.velocity[:, 2]) <= VEHICLE.max_ascent_speed + 1e-9
    assert np.max(-sp.velocity[:, 2]) <= VEHICLE.max_descent_speed + 1e-9
    # The straight approach of before, at the first pose's altitude, went through it.
    straight = route.route_to(np.zeros(3), traj.position[0], [])
    assert np.min(scene.segment_distance(straight.points[:-1], straight.points[1:], [WALL])[0]) < -2.0


@pytest.mark.parametrize("mode", ["mission", "stream"])
def test_reveals_approach_from_take_off_no_longer_crosses_its_wall(mode):
    """Issue 13: reveal's dry run approached from take-off at 3 m, straight through its own wall."""
    from tests.conftest import planned
    from wyfiwyg_cli.mavlink.flight import FlyOptions, prepare

    result = planned("reveal")
    objects = scene.keep_out(result.shot.scene)
    wall = next(o for o in objects if o.name == "wall")
    prepared = prepare(result, FlyOptions(mode=mode, accept_timing=True), "ardupilot")
    sp = prepared.setpoints
    before = sp.t < next(a for name, a, _ in sp.phases if name == "shot")
    approach = sp.position[before]
    assert np.min(scene.segment_distance(approach[:-1], approach[1:], [wall])[0]) >= -1e-6
    assert prepared.route.over == (wall,)
    assert {c.name: c.status for c in prepared.checks}["keep-out"] == "pass"
    if mode == "mission":  # the mission climbs at the take-off, crosses, then comes down to the first waypoint
        from wyfiwyg_cli.mavlink.watch import mission_path

        path = mission_path(np.zeros(3), prepared.route.cruise, prepared.waypoint_plan.waypoints[:1],
                            prepared.route.via)
        assert np.min(scene.segment_distance(path[:-1], path[1:], [wall])[0]) >= -1e-6


def test_a_take_off_beside_a_wall_keeps_the_distance_it_has():
    start = np.array([0.0, -48.0, 0.0])  # 1.5 m from the wall, inside its clearance
    r = route.route_to(start, np.array([0.0, -30.0, 20.0]), [WALL])
    assert r.blocked is None and r.cruise == pytest.approx(20.0) and r.over == ()


def test_dry_run_mission_takes_off_over_the_wall_and_descends_onto_the_first_waypoint(tmp_path):
    report, keep = dry_run(shot_file(tmp_path))
    assert keep["status"] == "pass" and "crosses at 12.0 m, over scene box 'wall'" in keep["detail"]
    mission = report["would_send"]["mission"]
    assert mission[1].startswith("NAV_TAKEOFF") and mission[1].endswith(",12.0")
    # Above the first waypoint, stopped at (a corner flown through would be cut towards the wall).
    assert mission[2].startswith("NAV_WAYPOINT (1, ") and mission[2].endswith(",12.0")
    first = next(m for m in mission[3:] if m.startswith("NAV_WAYPOINT"))

    def where(item):
        return item.split(" at ")[1].split(",")[:2]

    assert first.endswith(",3.0") and where(first) == where(mission[2])


def test_dry_run_stream_flies_the_route(tmp_path):
    report, keep = dry_run(shot_file(tmp_path), "--mode", "stream")
    phases = [row["phase"] for row in report["would_send"]["samples"]]
    assert "descent" in phases and max(row["alt_rel_m"] for row in report["would_send"]["samples"]) >= 11.9
    assert keep["status"] == "pass"


def test_below_a_low_ceiling_the_approach_goes_around_the_wall(tmp_path):
    report, keep = dry_run(shot_file(tmp_path, ceiling=11.0))
    assert keep["status"] == "pass" and "corner(s) around scene box 'wall'" in keep["detail"]
    mission = report["would_send"]["mission"]
    assert mission[1].startswith("NAV_TAKEOFF") and mission[1].endswith(",3.0")
    shot = load_shot(shot_file(tmp_path, ceiling=11.0))
    r = route.route_to(np.zeros(3), np.array([0.0, -60.0, 3.0]), scene.keep_out(shot.scene), 11.0)
    assert r.blocked is None and len(r.points) > 4 and r.around == (shot.scene[0],)
    assert np.min(scene.segment_distance(r.points[:-1], r.points[1:], scene.keep_out(shot.scene))[0]) >= -1e-6
    assert np.max(np.abs(r.points[:, 0])) > 22.0  # past the wall's end, 20 m out, and its clearance


FENCED = SHOT.replace("limits: {max_altitude: %(ceiling)g}",
                      "limits: {max_altitude: %(ceiling)g, fence: [[-15, -70], [15, -70], [15, 10], [-15, 10]]}")


def test_no_route_over_below_the_ceiling_nor_around_inside_the_fence_is_exit_3_naming_the_object(tmp_path):
    path = tmp_path / "fenced.yaml"
    path.write_text(FENCED % {"lat": EKF[0], "lon": EKF[1], "alt": EKF[2], "ceiling": 11.0})
    r = run(path, "--dry-run")
    assert r.exit_code == 3
    assert ("keep-out: the approach must climb to 12.0 m to pass over scene box 'wall' (its top and clearance), "
            "above max_altitude 11 m, and no way around it stays inside the fence") in r.stderr
    assert "nothing was sent" in r.stderr


def test_rtl_alt_too_low_fails_naming_the_object_and_the_altitude(tmp_path):
    path = shot_file(tmp_path)
    with Peer(params={"RTL_ALT": 500.0}) as peer:  # 5 m: below the wall's 12 m
        r = run(path, "--connect", peer.url, "--end", "rtl")
    assert r.exit_code == 3
    assert ("RTL clearance: an RTL at RTL_ALT 5 m crosses scene box 'wall': it needs RTL_ALT >= 12.0 m (1200 cm)"
            in r.stderr)
    assert "failsafe RTL: an RTL from t = " in r.stderr
    assert not peer.missions[0]
    with Peer() as peer:  # ArduCopter's default 15 m clears it
        r = run(path, "--connect", peer.url, "--end", "rtl", "--json")
    assert r.exit_code == 0, r.stderr
    checks = checks_of(json.loads(r.stdout))
    assert checks["RTL clearance"]["status"] == "pass" and checks["failsafe RTL"]["status"] == "pass"


def test_px4s_return_altitude_is_judged_in_metres(tmp_path):
    from tests.mav_peer import PX4

    with Peer(PX4, params={"RTL_RETURN_ALT": 5.0}) as peer:
        r = run(shot_file(tmp_path), "--connect", peer.url, "--end", "rtl")
    assert r.exit_code == 3
    assert "crosses scene box 'wall': it needs RTL_RETURN_ALT >= 12.0 m\n" in r.stderr


def test_dry_run_judges_rtl_by_ardupilots_default(tmp_path):
    r = run(shot_file(tmp_path), "--dry-run", "--json", "--end", "rtl")
    checks = checks_of(json.loads(r.stdout))
    assert checks["RTL clearance"]["status"] == "pass"
    assert "RTL_ALT 15 m, ArduPilot's default" in checks["RTL clearance"]["detail"]


def test_rtl_from_behind_a_tall_wall_needs_its_top():
    tall = SceneObject("box", "tall", np.array([0.0, -50.0, 15.0]), np.array([40.0, 1.0, 30.0]), clearance=2.0,
                       keep_out=True)
    points = np.array([[0.0, -60.0, 5.0], [0.0, -40.0, 5.0]])  # behind it, and on home's side of it
    back = route.rtl(points, np.zeros(3), [tall], 15.0)
    assert back.blocked and back.index == 0 and back.object is tall and back.needed == pytest.approx(32.0)
    assert not route.rtl(points, np.zeros(3), [tall], back.needed).blocked
    assert not route.rtl(points[1:], np.zeros(3), [tall], 15.0).blocked


def test_rtl_cone_keeps_a_return_near_home_low_unless_the_vehicle_turns_it_off():
    # 10 m from home, behind a wall 30 m tall 5 m from home: ArduCopter's cone (RTL_CONE_SLOPE 3) caps
    # the return at 30 m there, whatever RTL_ALT is; a slope below 0.5 is no cone (config.h).
    wall = SceneObject("box", "wall", np.array([0.0, -5.0, 15.0]), np.array([40.0, 1.0, 30.0]), clearance=2.0,
                       keep_out=True)
    points = np.array([[0.0, -10.0, 5.0]])
    capped = route.rtl(points, np.zeros(3), [wall], 40.0)
    assert capped.blocked and capped.capped
    for slope in (0.0, 0.4):
        assert not route.rtl(points, np.zeros(3), [wall], 40.0, slope).blocked
    assert route.return_altitudes(points, np.zeros(3), 40.0, 0.4) == pytest.approx([40.0])


def test_fence_uploads_the_objects_the_flight_stays_outside_of_as_exclusion_zones(tmp_path):
    import pymap3d

    path = shot_file(tmp_path)
    r = run(path, "--dry-run", "--json", "--fence")
    assert r.exit_code == 0, r.stderr
    sent = json.loads(r.stdout)["would_send"]
    # The approach flies over the wall: an exclusion zone has no height, so the wall is none.
    assert sent["fence_skipped"] == ["scene box 'wall' is no exclusion fence: the flight passes over it (a fence "
                                     "zone has no height; clearance 2 m)"]
    with Peer() as peer:
        r = run(path, "--connect", peer.url, "--fence", "--json")
        assert r.exit_code == 0, r.stderr
        items = peer.missions[1]
    assert json.loads(r.stdout)["fence_skipped"] == sent["fence_skipped"]
    assert [m.command for m in items] == [5004] + [5002] * 4
    circle, corners = items[0], items[1:]
    assert circle.param1 == pytest.approx(4.0) and circle.frame in (0, 5)  # radius 3 + half the clearance
    e, n, _ = pymap3d.geodetic2enu(circle.x * 1e-7, circle.y * 1e-7, EKF[2], *EKF)
    assert (e, n) == pytest.approx((60.0, 30.0), abs=0.01)
    assert all(m.param1 == 4 for m in corners)
    got = np.array([pymap3d.geodetic2enu(m.x * 1e-7, m.y * 1e-7, EKF[2], *EKF)[:2] for m in corners])
    shed = SceneObject("box", "shed", np.array([-40.0, 20.0, 2.0]), np.array([4.0, 6.0, 4.0]),
                       heading_rad=np.radians(30.0))
    want = scene.box_corners(shed, grow=1.5)[::2, :2]  # grown by half its 3 m clearance
    assert np.max(np.min(np.linalg.norm(got[:, None] - want[None], axis=2), axis=1)) < 0.02
    assert int(peer.params["FENCE_TYPE"]) & 4  # the polygon bit: ArduPilot enforces zones only with it


def test_fence_read_back_as_arducopter_stores_it_is_the_fence_sent(tmp_path):
    # ArduCopter SITL refused this upload before: its fence items read back with autocontinue 0 and
    # seq 0 is a fence item, not home.
    from tests.mav_peer import Faults

    with Peer(faults=Faults(ardupilot_readback=True)) as peer:
        r = run(shot_file(tmp_path), "--connect", peer.url, "--fence", "--json")
        assert r.exit_code == 0, r.stderr
        assert [m.command for m in peer.missions[1]] == [5004] + [5002] * 4


def test_a_landing_onto_an_object_fails(tmp_path):
    path = tmp_path / "roof.yaml"
    path.write_text((SHOT % {"lat": EKF[0], "lon": EKF[1], "alt": EKF[2], "ceiling": 80})
                    + "  - {name: roof, box: {center: [8, -62, 1], size: [4, 4, 2]}, clearance: 1}\n")
    r = run(path, "--dry-run", "--end", "land")
    assert r.exit_code == 3
    assert "keep-out: the landing descends from the last pose onto scene box 'roof'" in r.stderr
    assert run(path, "--dry-run", "--end", "hold").exit_code == 0


def test_an_object_drawn_where_the_vehicle_takes_off_is_left_out_of_the_approach_and_the_return():
    # The bundled orbit's lighthouse stands on its origin, where a dry run takes off and a mission's home is.
    tower = SceneObject("cylinder", "lighthouse", np.array([0.0, 0.0, 11.0]), np.array([6.0, 6.0, 22.0]),
                        radius=3.0, clearance=2.0, keep_out=True)
    r = route.route_to(np.zeros(3), np.array([0.0, -40.0, 33.0]), [tower, WALL])
    assert r.blocked is None and r.inside == (tower,)
    assert not route.rtl(np.array([[0.0, -40.0, 33.0], [40.0, 0.0, 5.0]]), np.zeros(3), [tower], 15.0).blocked
    # From elsewhere it is kept out of, as any other.
    assert route.rtl(np.array([[40.0, 0.0, 5.0]]), np.array([-40.0, 0.0, 0.0]), [tower], 15.0).blocked


NEAR_WALL = """version: 2
name: over the garden wall
origin: {lat: %(lat).8f, lon: %(lon).8f, alt: %(alt).3f}
vehicle: {base: default, max_horizontal_jerk: 5, max_vertical_jerk: 5}
limits: {max_altitude: 40}
keyframes:
  - {name: a, position: [0, -8, 3], heading: 0, pitch: -10, time: 0}
  - {name: b, position: [2, -9, 3], heading: 10, pitch: -10, time: 3}
scene:
  - {name: garden wall, box: {center: [0, -4, 2], size: [30, 0.5, 4]}, clearance: 0.5}
"""


def test_a_streamed_flight_sends_the_route_over_the_wall(tmp_path):
    path = tmp_path / "garden.yaml"
    path.write_text(NEAR_WALL % {"lat": EKF[0], "lon": EKF[1], "alt": EKF[2]})
    with Peer(position=(0.0, 0.0, -3.0), armed=True) as peer:  # hovering 3 m up, 4 m from the wall
        r = run(path, "--connect", peer.url, "--mode", "stream", "--rate", "20", "--json")
        assert r.exit_code == 0, r.stderr
        sent = np.array([[m.msg.y, m.msg.x, -m.msg.z] for m in peer.setpoints])  # NED -> ENU (the EKF origin)
    wall = SceneObject("box", "garden wall", np.array([0.0, -4.0, 2.0]), np.array([30.0, 0.5, 4.0]),
                       clearance=0.5, keep_out=True)
    assert np.max(sent[:, 2]) == pytest.approx(4.5, abs=0.05)  # the wall's top and its clearance
    assert np.min(scene.signed_distance(sent, [wall])) >= -0.02
    assert sent[-1] == pytest.approx([2.0, -9.0, 3.0], abs=0.3)
