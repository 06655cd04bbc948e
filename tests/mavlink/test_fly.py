"""`fly` and setpoint streaming against the simulated vehicle (loopback UDP), plus the pure parts:
approach legs, preflight checks, the vehicle frame."""

from __future__ import annotations

import json
import math

import numpy as np
import pymap3d
import pytest
from typer.testing import CliRunner

from tests.mav_peer import PX4, Faults, Peer
from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.base.projection import to_north_east
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.mavlink.abort import CorridorExit, LinkLost, PilotTookOver, holds_on_failure
from wyfiwyg_cli.mavlink.link import connect, mavutil
from wyfiwyg_cli.mavlink.state import survey
from wyfiwyg_cli.mavlink.stream import StreamOptions, fly_stream, stream
from wyfiwyg_cli.mission import legs
from wyfiwyg_cli.optimiser.trajectory import GRAVITY, Trajectory
from wyfiwyg_cli.shotfile.types import Limits
from wyfiwyg_cli.shotfile.vehicle import PROFILES

pytestmark = [pytest.mark.usefixtures("fast_clock"), pytest.mark.timeout(30)]
EKF = (47.3977, 8.5456, 488.0)
VEHICLE = PROFILES["default"]


def shot_origin(north: float, east: float, up: float = 0.0) -> Origin:
    lat, lon, alt = pymap3d.enu2geodetic(east, north, up, *EKF)
    return Origin(float(lat), float(lon), float(alt))


def line(duration=1.0, dt=0.05, start=(0.0, 0.0, 10.0), vel=(1.0, 2.0, 0.5), heading=0.5, pitch=-0.3,
         mass=1.5) -> Trajectory:
    n = round(duration / dt)
    t = np.arange(n + 1) * dt
    v = np.asarray(vel, float)
    return Trajectory(
        t=t, position=np.asarray(start, float) + t[:, None] * v, velocity=np.tile(v, (n + 1, 1)),
        body_heading_rad=np.full(n + 1, heading), body_yaw_rate=np.zeros(n + 1), gimbal_yaw_rad=np.full(n + 1, 0.1),
        gimbal_pitch_rad=np.full(n + 1, pitch), force=np.tile(-mass * GRAVITY, (n, 1)), yaw_torque=np.zeros(n),
        gimbal_rates=np.zeros((n, 2)), mass=mass, yaw_inertia=0.03)


FAST = StreamOptions(rate_hz=20.0, corridor_m=1000.0, link_timeout_s=1.0)


# ---- streaming, frames, abort


def test_setpoints_go_through_the_vehicles_ekf_origin():
    origin = shot_origin(north=10.0, east=20.0)  # the shot's zero, 10 m N and 20 m E of the EKF origin
    traj = line()
    with Peer() as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, origin)
        assert info.frame.source == "EKF origin"
        sp = legs.from_trajectory(traj, 20.0)
        report = stream(link, sp, info.frame, FAST)
        link.close()
        peer.wait_until(lambda: len(peer.setpoints) >= report.sent)
    recs = [r.msg for r in peer.setpoints]
    assert len(recs) == report.sent == len(sp.t) - report.skipped
    first = next(m for m in recs)
    assert first.type_mask == 0 and first.coordinate_frame == 1
    k = len(sp.t) - 1
    last = recs[-1]
    e, n, u = traj.position[-1]
    # ArduPilot's local frame is its own sphere (checked against AP_Math in test_review_export_fly),
    # 0.2 % longer in east than the WGS84 tangent plane: 4 cm here.
    lat, lon, _ = pymap3d.enu2geodetic(20.0 + e, 10.0 + n, u, *EKF)
    north, east = to_north_east(lat, lon, EKF[0], EKF[1], "ardupilot")
    assert abs(east - (20.0 + e)) > 0.02
    assert last.x == pytest.approx(north, abs=0.02) and last.y == pytest.approx(east, abs=0.02)
    assert last.z == pytest.approx(-u, abs=0.02)
    assert (last.vx, last.vy, last.vz) == pytest.approx((2.0, 1.0, -0.5), abs=1e-5)
    assert (last.afx, last.afy, last.afz) == pytest.approx((0.0, 0.0, 0.0), abs=1e-5)
    assert last.yaw == pytest.approx(0.5, abs=1e-6)
    gimbal = peer.gimbal[-1].msg
    # ArduPilot: the camera's heading in the earth frame (body yaw 0.5 + pan 0.1), the yaw locked.
    assert gimbal.pitch == pytest.approx(-0.3, abs=1e-6) and gimbal.yaw == pytest.approx(0.6, abs=1e-6)
    assert gimbal.flags == 4 | 8 | 16
    assert report.sent + report.skipped == k + 1


def test_home_position_is_the_fallback_frame():
    with Peer(send_origin=False, home_local=(5.0, -3.0, 0.0)) as peer:
        link = connect(peer.url, timeout=3)
        home = peer.home_geodetic()
        info = survey(link, Origin(*home), timeout=0.2)
        link.close()
    assert info.frame.source == "home"
    assert info.frame.to_local_ned(np.zeros(3)) == pytest.approx([5.0, -3.0, 0.0], abs=0.01)
    assert info.position_enu == pytest.approx([3.0, -5.0, 0.0], abs=0.01)  # vehicle at the EKF origin


def test_turning_setpoints_carry_the_yaw_rate():
    """ArduCopter's GUIDED holds a yaw rate of 0 when given only the yaw, and lags every turn."""
    sp = legs.from_trajectory(line(), 20.0)
    sp.yaw = np.unwrap(0.5 + 0.8 * sp.t) % (2 * np.pi)  # 0.8 rad/s, across the wrap
    with Peer() as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*EKF))
        report = stream(link, sp, info.frame, FAST)
        link.close()
        peer.wait_until(lambda: len(peer.setpoints) >= report.sent)
    rates = [r.msg.yaw_rate for r in peer.setpoints]
    assert rates == pytest.approx([0.8] * len(rates), abs=1e-3)


def _stream_until_fault(peer_kwargs, options, on_tick=None, expected=LinkError):
    held = []
    with Peer(position=(0.0, 0.0, -10.0), **peer_kwargs) as peer:  # at the plan's first pose
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*EKF))
        with pytest.raises(expected) as caught, holds_on_failure(link, held.append):
            stream(link, legs.from_trajectory(line(duration=3.0), 20.0), info.frame, options, on_tick=on_tick)
        link.close()
    return peer, caught.value, held


def test_ctrl_c_commands_brake_and_stops_streaming():
    def interrupt(k):
        if k == 4:
            raise KeyboardInterrupt

    peer, _, held = _stream_until_fault({}, FAST, interrupt, expected=KeyboardInterrupt)
    assert held == ["commanded BRAKE (acknowledged)"]  # and the interrupt goes on: exit 130
    assert peer.modes()[-1] == 17
    assert len(peer.setpoints) == 5


def test_lost_heartbeat_aborts_and_still_sends_the_hold():
    options = StreamOptions(rate_hz=20.0, corridor_m=1000.0, link_timeout_s=0.4)
    peer, error, held = _stream_until_fault({"faults": Faults(silent_after=0.2)}, options)
    assert isinstance(error, LinkLost) and "no heartbeat" in error.message
    assert "not confirmed" in held[0]
    assert 176 in peer.command_ids()  # heard by the vehicle even though it no longer answers
    assert len(peer.setpoints) < 3.0 * 20


def test_leaving_the_corridor_aborts_with_a_hold():
    options = StreamOptions(rate_hz=20.0, corridor_m=5.0, link_timeout_s=1.0)
    faults = Faults(drift_after=0.3, drift=(30.0, 0.0, 0.0))
    peer, error, held = _stream_until_fault({"faults": faults}, options)
    assert isinstance(error, CorridorExit) and "left the corridor" in error.message
    assert float(error.message.split("corridor: ")[1].split(" m")[0]) > 25  # the 30 m drift, not the plan
    assert float(error.message.split("at t = ")[1].split(" s")[0]) >= 0.3  # when the drift began
    assert peer.modes()[-1] == 17 and held == ["commanded BRAKE (acknowledged)"]


def test_a_vehicle_that_stops_reporting_its_position_is_held():
    options = StreamOptions(rate_hz=20.0, corridor_m=5.0, link_timeout_s=0.4)
    peer, error, held = _stream_until_fault({"faults": Faults(position_silent_after=0.2)}, options)
    assert isinstance(error, LinkLost) and "no position from the vehicle" in error.message
    assert peer.modes()[-1] == 17 and held == ["commanded BRAKE (acknowledged)"]


def test_a_pilot_taking_over_stops_the_stream_without_a_hold():
    traj = line(duration=3.0)
    with Peer(faults=Faults(mode_change_after=0.3), position=(0.0, 0.0, -10.0), armed=True) as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*EKF))
        with pytest.raises(PilotTookOver, match="left GUIDED for LOITER"), holds_on_failure(link):
            fly_stream(link, traj, VEHICLE, Limits(), info, FAST)
        link.close()
    assert peer.modes() == [4]  # our GUIDED only: the pilot's LOITER is not overridden
    assert len(peer.setpoints) < 3.0 * 20


def test_px4_streams_before_offboard_arms_then_holds_at_the_end():
    traj = line(duration=1.0, start=(0.0, 0.0, 10.0))
    with Peer(PX4, position=(0.0, 0.0, -10.0)) as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*EKF))
        report = fly_stream(link, traj, VEHICLE, Limits(), info, StreamOptions(rate_hz=20.0, arm=True))
        link.close()
        peer.wait_until(lambda: len(peer.modes()) >= 2)
    offboard = next(r for r in peer.commands if r.msg.command == 176 and r.msg.param2 == 6)
    arming = next(r for r in peer.commands if r.msg.command == 400)
    assert offboard.t - peer.setpoints[0].t > 1.0  # setpoints were flowing before the switch
    assert offboard.t < arming.t and peer.armed
    # The stream never waits on an acknowledgement: setpoints keep coming right after each command.
    for command in (offboard, arming):
        assert any(command.t < r.t < command.t + 0.5 for r in peer.setpoints)
    assert peer.modes() == [6 << 16, (4 << 16) | (3 << 24)]  # OFFBOARD, then HOLD (AUTO.LOITER)
    assert report.sent > 0 and peer.setpoints[-1].t > arming.t
    # PX4's gimbal was made to listen to us first, then took the angles as a quaternion: with MNT_DO_STAB 0
    # (the peer reports none) nothing locked, the yaw from the nose (PX4 would freeze a locked axis).
    configure = next(r for r in peer.commands if r.msg.command == 1001)
    assert configure.t < peer.gimbal[0].t and peer.gimbal_primary == (255, 190)
    gimbal = peer.gimbal[-1].msg
    yaw, pitch = _yaw_pitch(gimbal.q)
    assert gimbal.flags == 0 and yaw == pytest.approx(0.1, abs=1e-6) and pitch == pytest.approx(-0.3, abs=1e-6)


def _yaw_pitch(q) -> tuple[float, float]:
    w, x, y, z = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)), math.asin(2 * (w * y - z * x))


# ---- approach legs and preflight (pure)


def test_approach_climbs_then_flies_straight_within_cruise_speed():
    traj = line(start=(30.0, -40.0, 25.0))
    sp = legs.approach(VEHICLE, np.zeros(3), 0.0, traj, 10.0)
    names = [p[0] for p in sp.phases]
    assert names == ["climb", "approach"]
    climb = sp.t <= sp.phases[0][2]
    assert np.allclose(sp.position[climb, :2], 0.0)
    assert sp.position[-1] == pytest.approx(traj.position[0]) and np.allclose(sp.velocity[-1], 0.0)
    speed = np.linalg.norm(sp.velocity[:, :2], axis=1)
    assert speed.max() <= VEHICLE.cruise_speed + 1e-9 and speed.max() > 0.8 * VEHICLE.cruise_speed
    assert np.max(sp.velocity[:, 2]) <= VEHICLE.max_ascent_speed + 1e-9
    assert sp.yaw[-1] == pytest.approx(0.5)


def test_preflight_flags_the_fence_and_band():
    from wyfiwyg_cli.mavlink import preflight

    class FakeShot:
        origin = Origin(*EKF)
        vehicle = VEHICLE
        limits = Limits(min_altitude=5.0, max_altitude=20.0, max_distance=30.0)
        terrain = None

    traj = line(duration=2.0, start=(0.0, 0.0, 10.0), vel=(20.0, 0.0, 10.0))  # ends 40 m out, 30 m up
    sp = legs.approach(VEHICLE, np.zeros(3), 0.5, traj, 10.0).then(legs.from_trajectory(traj, 10.0))
    checks = {c.name: c for c in preflight.run(FakeShot, preflight.FlightPlan(sp, "rtl", "stream", False))}
    assert checks["fence"].status == "fail" and "outside the fence" in checks["fence"].detail
    assert checks["altitude band"].status == "fail" and "to 30.0 m" in checks["altitude band"].detail
    assert checks["origin near home"].status == "skipped" and checks["armed"].status == "skipped"
    assert checks["endurance"].status == "pass"


# ---- the command


# Jerk within ArduCopter's GUIDED shaping (PSC_JERK_XY, PSC_JERK_Z: 5 m/s^3), which preflight judges a stream by.
SHOT = """version: 1
name: tiny
origin: {lat: %(lat).8f, lon: %(lon).8f, alt: %(alt).3f}
vehicle: {base: default, max_horizontal_jerk: 5, max_vertical_jerk: 5}
limits: {max_altitude: 40, max_distance: 60}
keyframes:
  - {name: a, position: [0, 0, 10], heading: 0, pitch: -10, time: 0}
  - {name: b, position: [6, 4, 10], heading: 20, pitch: -20, time: %(time_b)g}
"""
TIME_B = 4.5


def shot_text(lat=EKF[0], lon=EKF[1], alt=EKF[2], time_b=TIME_B) -> str:
    return SHOT % {"lat": lat, "lon": lon, "alt": alt, "time_b": time_b}


@pytest.fixture(scope="module")
def shot_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("fly") / "tiny.yaml"
    path.write_text(shot_text())
    return path


def run(*args, input=None, timing=False):
    """fly; a mission whose predicted timing misses the goals fails preflight, which only the tests
    that say `timing=True` are about."""
    extra = [] if timing else ["--accept-timing"]
    return CliRunner().invoke(app, ["fly", *map(str, args), *extra], input=input)


def test_dry_run_needs_no_vehicle_and_prints_the_mission(shot_file):
    r = run(shot_file, "--dry-run", "--json", "--fence")
    assert r.exit_code == 0, r.stderr
    report = json.loads(r.stdout)
    status = {c["name"]: c["status"] for c in report["checks"]}
    assert status["origin near home"] == "skipped" and status["speeds"] == "skipped"
    assert status["altitude band"] == "pass" and "mission tolerance" not in status
    mission = report["would_send"]["mission"]
    assert mission[0].startswith("NAV_WAYPOINT") and mission[1].startswith("NAV_TAKEOFF")
    # ArduPilot: the mission played on board (fly enables the vehicle's scripts where they are off).
    assert sum(m.startswith("NAV_SCRIPT_TIME") for m in mission) == 1 and report["predicted"]["onboard"]
    assert set(report["would_send"]["onboard_files"]) == {"wyfiwyg_shot.lua", "wyfiwyg_shot.txt"}
    assert report["would_send"]["fence"][0].startswith("5003")  # the max_distance circle
    assert report["would_send"]["fence_params"] == {"FENCE_ALT_MAX": 40.0}
    r = run(shot_file, "--dry-run", "--json", "--waypoints")
    report = json.loads(r.stdout)
    assert {c["name"]: c["status"] for c in report["checks"]}["mission tolerance"] == "pass"
    assert not any(m.startswith("NAV_SCRIPT_TIME") for m in report["would_send"]["mission"])


def test_dry_run_stream_lists_setpoints(shot_file):
    r = run(shot_file, "--dry-run", "--mode", "stream", "--firmware", "px4")
    assert r.exit_code == 0, r.stderr
    assert "SET_POSITION_TARGET_LOCAL_NED type_mask 0" in r.stdout and "climb" in r.stdout
    assert "skipped  vehicle ready" in r.stdout


def test_usage_errors_are_exit_2(shot_file, tmp_path):
    assert run(shot_file).exit_code == 2
    assert run(shot_file, "--dry-run", "--rate", "5").exit_code == 2
    assert run(shot_file, "--dry-run", "--end", "crash").exit_code == 2
    no_origin = tmp_path / "no_origin.yaml"
    no_origin.write_text("\n".join(line for line in shot_text(0, 0, 0).splitlines()
                                   if not line.startswith("origin")))
    r = run(no_origin, "--dry-run")
    assert r.exit_code == 2 and "--origin LAT,LON,ALT" in r.stderr


def test_mission_upload_to_arducopter_is_verified(shot_file):
    with Peer(faults=Faults(legacy_requests=True, ardupilot_readback=True, drop_requests={2})) as peer:
        r = run(shot_file, "--connect", peer.url, "--json", "--fence")
    assert r.exit_code == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["verified"] is True and report["mission_items"] == len(peer.missions[0])
    assert peer.missions[0][1].command == 22 and peer.missions[1][0].command == 5003
    assert peer.params["FENCE_ALT_MAX"] == 40.0
    assert not peer.setpoints and 400 not in peer.command_ids()


def test_mission_start_with_arm_and_yes(shot_file):
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--arm", "--yes", "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["started"] is True
    ids = peer.command_ids()
    assert ids.index(176) < ids.index(400) < ids.index(300)  # GUIDED, arm, MISSION_START
    assert peer.modes() == [4] and peer.armed


def test_preflight_failure_is_exit_3_and_sends_nothing(shot_file):
    far = pymap3d.enu2geodetic(0, 800.0, 0, *EKF)  # the vehicle's home 800 m north of the shot origin
    with Peer(ekf_origin=tuple(float(v) for v in far), params={"WPNAV_SPEED": 50}) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes")
    assert r.exit_code == 3
    assert "origin near home" in r.stderr and "speeds" in r.stderr and "nothing was sent" in r.stderr
    assert not peer.missions[0] and not peer.setpoints and 176 not in peer.command_ids()


def test_disarmed_vehicle_without_arm_fails_preflight(shot_file):
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream")
    assert r.exit_code == 3 and "pass --arm" in r.stderr
    assert not peer.setpoints


@pytest.mark.parametrize("answer", ["n\n", ""])  # a no, and end of input
def test_arming_is_refused_without_confirmation(shot_file, answer, monkeypatch):
    import wyfiwyg_cli.commands.fly as fly_command

    monkeypatch.setattr(fly_command, "is_terminal", lambda stream=None: True)
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", input=answer)
    assert r.exit_code == 1 and "not confirmed" in r.stderr
    assert 400 not in peer.command_ids() and not peer.setpoints


def test_arming_without_a_terminal_needs_yes_and_never_prompts(shot_file):
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", input="y\n")
    assert r.exit_code == 2 and "pass --yes" in r.stderr and "Arm the vehicle" not in r.stderr
    assert 400 not in peer.command_ids() and not peer.setpoints


def test_stream_flight_arms_takes_off_flies_and_ends(shot_file):
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--rate", "20",
                "--end", "land", "--json")
    assert r.exit_code == 0, r.stderr
    report = json.loads(r.stdout)
    assert {c["name"]: c["status"] for c in report["checks"]}["speeds"] == "pass"
    ids = peer.command_ids()
    assert ids.index(176) < ids.index(400) < ids.index(22)  # GUIDED, arm, take-off
    assert peer.modes() == [4, 9]  # GUIDED, then LAND at the end
    last = peer.setpoints[-1].msg
    assert (last.x, last.y, last.z) == pytest.approx((4.0, 6.0, -10.0), abs=0.3)  # the plan reaches b
    assert report["max_distance_to_plan_m"] < 1.0
    assert "distance to plan" in r.stderr


def test_rtl_above_the_band_fails_preflight(shot_file):
    with Peer(params={"RTL_ALT": 6000}) as peer:  # 60 m, the shot's band ends at 40 m
        r = run(shot_file, "--connect", peer.url, "--end", "rtl")
    assert r.exit_code == 3 and "end action (rtl): returns at 60 m (RTL_ALT)" in r.stderr
    assert not peer.missions[0]


def test_px4_mission_has_no_condition_yaw_and_no_home_item(shot_file):
    with Peer(PX4) as peer:
        r = run(shot_file, "--connect", peer.url, "--json")
    assert r.exit_code == 0, r.stderr
    commands = [m.command for m in peer.missions[0]]
    assert commands[0] == 22 and 115 not in commands and 82 not in commands
    assert json.loads(r.stdout)["firmware"] == "px4"


def test_a_plan_file_flies_like_its_shot(shot_file, tmp_path):
    plan = tmp_path / "tiny.plan.json"
    assert CliRunner().invoke(app, ["plan", str(shot_file), "-o", str(plan)]).exit_code == 0
    from_plan = json.loads(run(plan, "--dry-run", "--json").stdout)
    from_shot = json.loads(run(shot_file, "--dry-run", "--json").stdout)
    assert from_plan["would_send"]["mission"] == from_shot["would_send"]["mission"]


def test_ctrl_c_in_a_streamed_flight_holds_and_exits_130(shot_file):
    import signal
    import threading

    with Peer(position=(0.0, 0.0, -10.0), armed=True) as peer:
        # The interrupt arrives once setpoints flow, as a user's Ctrl-C would, in the main thread.
        def press_ctrl_c():
            if peer.wait_until(lambda: len(peer.setpoints) >= 5, timeout=10):
                signal.raise_signal(signal.SIGINT)

        presser = threading.Thread(target=press_ctrl_c)
        presser.start()
        r = run(shot_file, "--connect", peer.url, "--mode", "stream")
        presser.join()
        peer.wait_until(lambda: peer.modes()[-1:] == [17])
    assert r.exit_code == 130
    assert "interrupted (Ctrl-C)" in r.stderr and "abort: commanded BRAKE (acknowledged)" in r.stderr
    assert peer.modes() == [4, 17]  # GUIDED, then BRAKE; never the end action


def test_endurance_counts_the_approach_and_the_return():
    from wyfiwyg_cli.mavlink import preflight
    from wyfiwyg_cli.shotfile.vehicle import with_overrides

    short = with_overrides(VEHICLE, {"max_flight_time": 30.0})

    class FakeShot:
        origin = Origin(*EKF)
        vehicle = short
        limits = Limits()
        terrain = None

    traj = line(duration=10.0, start=(0.0, 100.0, 20.0), vel=(0.0, 1.0, 0.0))
    sp = legs.approach(short, np.zeros(3), 0.5, traj, 10.0).then(legs.from_trajectory(traj, 10.0))
    plan = preflight.FlightPlan(sp, "rtl", "mission", False)
    check = next(c for c in preflight.run(FakeShot, plan) if c.name == "endurance")
    # 10 s of shot alone fits in 30 s; with a 100 m approach and the 110 m way back it does not.
    assert check.status == "fail" and "shot 10 s" in check.detail
    approach = sp.phase_duration("climb") + sp.phase_duration("approach")
    back = 110.0 / short.cruise_speed + 20.0 / short.max_descent_speed
    assert f"= {approach + 10.0 + back:.0f} s of 30 s" in check.detail


# ---- a vehicle still getting ready (an ArduCopter reports its EKF origin ~19 s after boot, its home
# and local position only ~35-38 s)


def test_fly_waits_for_a_vehicle_getting_ready_and_says_for_what(shot_file):
    # Long enough that the first round of requests, slower in clock seconds on the fast clock, asks
    # before the origin is there.
    with Peer(position=(0.0, 0.0, -10.0), origin_after=2.0, position_after=4.0) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "mission", "--ready-timeout", "20")
        waited = clock.monotonic() - peer.boot
    assert r.exit_code == 0, r.stderr
    assert waited >= 4.0
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("waiting for the vehicle")]
    assert "EKF origin (GPS_GLOBAL_ORIGIN)" in lines[0] and "LOCAL_POSITION_NED" in lines[0]
    assert any("EKF origin" not in ln and "HOME_POSITION" in ln for ln in lines[1:])
    assert peer.missions[0], "the mission is uploaded once the vehicle is ready"
    assert "pass     vehicle ready" in r.stdout


def test_a_vehicle_that_never_gets_ready_fails_naming_what_is_missing(shot_file):
    with Peer(origin_after=0.0, position_after=math.inf) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--ready-timeout", "1.5")
    assert r.exit_code == 3
    line = next(ln for ln in r.stderr.splitlines() if "vehicle ready" in ln)
    assert "has not reported its home (HOME_POSITION), a local position (LOCAL_POSITION_NED)" in line
    assert "it has reported its EKF origin" in line and "neither" not in line
    assert not peer.setpoints and 400 not in peer.command_ids()


@pytest.mark.parametrize("value", ["nan", "-1", "0"])
def test_ready_timeout_must_be_positive(shot_file, value):
    r = run(shot_file, "--connect", "udpout:127.0.0.1:9", "--ready-timeout", value)
    assert r.exit_code == 2 and "--ready-timeout" in r.stderr


def test_tlog_records_both_directions_and_reads_back(shot_file, tmp_path):
    tlog = tmp_path / "flight.tlog"
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--rate", "20",
                "--tlog", tlog)
    assert r.exit_code == 0, r.stderr
    assert f"wrote {tlog}" in r.stderr and not list(tmp_path.glob(".*.tmp"))
    log = mavutil().mavlink_connection(str(tlog))
    kinds = {"from vehicle": set(), "from us": set()}
    while (msg := log.recv_msg()) is not None:
        kinds["from vehicle" if msg.get_srcSystem() == 1 else "from us"].add(msg.get_type())
    assert {"HEARTBEAT", "LOCAL_POSITION_NED", "COMMAND_ACK"} <= kinds["from vehicle"]
    assert {"HEARTBEAT", "SET_POSITION_TARGET_LOCAL_NED", "COMMAND_LONG"} <= kinds["from us"]


def test_tlog_is_kept_when_the_flight_fails(shot_file, tmp_path):
    tlog = tmp_path / "failed.tlog"
    with Peer(origin_after=0.0, position_after=math.inf) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--ready-timeout", "1",
                "--tlog", tlog)
    assert r.exit_code == 3 and tlog.stat().st_size > 0


# ---- parameters set for a mission, recorded, restored


def test_mission_sets_wp_yaw_behavior_for_the_flight_and_restores_it(shot_file, tmp_path):
    record = tmp_path / "params.json"
    with Peer() as peer:
        sets = []
        original = peer._on_PARAM_SET

        def watch_set(msg, now):
            sets.append((msg.param_id, msg.param_value, bool(peer.missions[0]), peer.armed))
            original(msg, now)

        peer._on_PARAM_SET = watch_set
        r = run(shot_file, "--connect", peer.url, "--arm", "--yes", "--json", "--param-record", record)
        assert r.exit_code == 0, r.stderr
        report = json.loads(r.stdout)
        restored_values = {k: peer.params[k] for k in report["params_set"]}
    # the engine's limits raised so that it can keep the plan's pace, WP_YAW_BEHAVIOR 0 for the headings
    assert report["params_set"]["WP_YAW_BEHAVIOR"] == [2.0, 0.0]
    assert report["params_set"]["WPNAV_JERK"] == [1.0, 10.0]
    old, new = report["params_set"]["WPNAV_ACCEL"]
    assert old == 250.0 and new > 250.0
    originals = {k: v[0] for k, v in report["params_set"].items()}
    assert report["params_restored"] == originals and restored_values == originals
    # set before the upload, put back once the mission had been flown (armed, after the last waypoint)
    assert sets[0] == ("WP_YAW_BEHAVIOR", 0.0, False, False) and sets[-1][2:] == (True, True)
    assert {s[0]: s[1] for s in sets[-len(originals):]} == originals
    assert json.loads(record.read_text())["vehicles"] == {}


def test_upload_without_arming_keeps_the_parameters_until_the_next_fly(shot_file, tmp_path):
    record = tmp_path / "params.json"
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--json", "--param-record", record)
        assert r.exit_code == 0, r.stderr
        assert peer.params["WP_YAW_BEHAVIOR"] == 0.0  # the uploaded mission needs it when it flies
        saved = json.loads(record.read_text())["vehicles"]["1"]
        assert saved["WP_YAW_BEHAVIOR"] == {"original": 2.0, "set": 0.0}
        # the next run (here a dry-run-free stream preflight) restores it first and says so
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--param-record", record)
        assert "restored parameters an earlier flight left changed" in r.stderr
        assert peer.params["WP_YAW_BEHAVIOR"] == 2.0


def test_a_parameter_changed_since_is_not_restored(shot_file, tmp_path):
    record = tmp_path / "params.json"
    with Peer() as peer:
        run(shot_file, "--connect", peer.url, "--param-record", record)
        peer.params["WP_YAW_BEHAVIOR"] = 1.0  # somebody set it since: theirs now
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--param-record", record)
        restored = next(ln for ln in r.stderr.splitlines() if "restored parameters" in ln)
        assert "WP_YAW_BEHAVIOR" not in restored and peer.params["WP_YAW_BEHAVIOR"] == 1.0
        assert "WPNAV_ACCEL = 250" in restored
    assert json.loads(record.read_text())["vehicles"] == {}


def test_an_earlier_original_is_never_overwritten(tmp_path):
    from wyfiwyg_cli.mavlink import params

    record = tmp_path / "params.json"
    with Peer() as peer:
        link = connect(peer.url, timeout=3)
        assert params.apply(link, {"WP_YAW_BEHAVIOR": 0.0}, record) == {"WP_YAW_BEHAVIOR": (2.0, 0.0)}
        # a run that died left 0; the next one sets another value: the original stays 2
        params.apply(link, {"WP_YAW_BEHAVIOR": 3.0}, record)
        assert json.loads(record.read_text())["vehicles"]["1"]["WP_YAW_BEHAVIOR"] == {"original": 2.0, "set": 3.0}
        assert params.restore(link, record) == {"WP_YAW_BEHAVIOR": 2.0}
        link.close()


def test_a_damaged_parameter_record_is_exit_2(shot_file, tmp_path):
    record = tmp_path / "params.json"
    record.write_text("{not json")
    with Peer() as peer:
        r = run(shot_file, "--connect", peer.url, "--param-record", record)
    assert r.exit_code == 2 and str(record) in r.stderr and "Traceback" not in r.stderr


# ---- the plan against what the vehicle says it can do


@pytest.mark.parametrize(("params", "words"), [
    ({"ANGLE_MAX": 1000.0}, "tilt"),  # 10 deg: the tiny shot accelerates at over 5 m/s^2
    ({"MNT1_PITCH_MIN": -15.0}, "gimbal pitch -20..-10 outside -15..30 deg (MNT1_PITCH_MIN, MNT1_PITCH_MAX)"),
    ({"MNT1_TYPE": 0.0}, "no gimbal (MNT1_TYPE 0), and the plan moves one"),
    ({"PSC_JERK_XY": 1.0}, "> 1.0 m/s^3 (PSC_JERK_XY)"),  # GUIDED would cut its corners
])
def test_a_plan_beyond_the_vehicle_fails_preflight_naming_the_parameter(shot_file, params, words):
    with Peer(params=params) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes")
    assert r.exit_code == 3
    line = next(ln for ln in r.stderr.splitlines() if "vehicle limits" in ln)
    assert words in line and next(iter(params)) in line
    assert not peer.setpoints and 400 not in peer.command_ids()


def test_stream_is_not_judged_by_wpnav_accel_but_a_mission_flies_with_enough(shot_file):
    with Peer(params={"WPNAV_ACCEL": 100.0}) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--json")
        checks = {c["name"]: c for c in json.loads(r.stdout)["checks"]}
        assert checks["vehicle limits"]["status"] == "pass" and "WPNAV_ACCEL" not in checks["vehicle limits"]["detail"]
        r = run(shot_file, "--connect", peer.url, "--mode", "mission", "--json")
        report = json.loads(r.stdout)
        assert r.exit_code == 0, r.stderr
        assert report["params_set"]["WPNAV_ACCEL"][0] == 100.0
        assert "(WPNAV_ACCEL)" in {c["name"]: c for c in report["checks"]}["vehicle limits"]["detail"]


def test_a_mission_that_cannot_keep_the_plans_timing_fails_preflight(tmp_path):
    shot_file = tmp_path / "tight.yaml"  # without a jerk bound, faster than ArduCopter's engine can follow
    shot_file.write_text(shot_text(time_b=2.5).replace("{base: default, max_horizontal_jerk: 5, max_vertical_jerk: 5}",
                                                        "default"))
    r = run(shot_file, "--dry-run", "--json", "--waypoints", timing=True)
    assert r.exit_code == 3
    report = json.loads(r.stdout)
    check = {c["name"]: c for c in report["checks"]}["mission timing"]
    assert check["status"] == "fail" and "--accept-timing" in check["detail"]
    assert "(limit 1 m rms)" in check["detail"]  # the tolerance asked for, not a multiple the waypoints used
    predicted = report["predicted"]
    # ArduCopter's engine cannot cover 7 m in 2.5 s from rest to rest at WPNAV_JERK 10, WPNAV_ACCEL 4
    assert predicted["duration_s"] > 1.05 * predicted["plan_duration_s"]
    r = run(shot_file, "--dry-run", "--json", "--waypoints")
    assert r.exit_code == 0 and "accepted (--accept-timing)" in r.stdout
    # Played on board, the same shot keeps the plan's clock.
    r = run(shot_file, "--dry-run", "--json", timing=True)
    assert r.exit_code == 0 and json.loads(r.stdout)["predicted"]["duration_error"] == 0.0


def test_a_servo_mount_without_roll_servo_is_pointed_through_the_bank(shot_file):
    pans = {}
    for roll_servo in (False, True):
        with Peer(params={"SERVO11_FUNCTION": 8.0} if roll_servo else {}) as peer:
            r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes")
        assert r.exit_code == 0, r.stderr
        pans[roll_servo] = np.array([g.msg.yaw for g in peer.gimbal])  # earth frame, same body yaw in both
    # the tiny shot accelerates sideways to its heading: without a roll servo the camera pans through
    # the bank by degrees; with one, ArduPilot levels the camera and gets the plan's own angles
    n = min(len(pans[False]), len(pans[True]))
    assert np.max(np.abs(pans[False][:n] - pans[True][:n])) > math.radians(1.0)


def test_a_mission_flies_over_a_serial_link(shot_file):
    """A USB telemetry radio: DEVICE:BAUD, pyserial on one end of a pseudo-terminal, the vehicle on the other."""
    with Peer(serial=True) as peer:
        r = run(shot_file, "--connect", peer.url, "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["verified"] is True and peer.missions[0]


@pytest.mark.parametrize("url", ["bogus:foo", "udpin:0.0.0.0:99999", "tcp:host", "/dev/ttyUSB0:fast",
                                 "/dev/ttyUSB0,0", "serial:"])
def test_a_malformed_connection_is_exit_2_even_in_a_dry_run(shot_file, url):
    r = run(shot_file, "--dry-run", "--connect", url)
    assert r.exit_code == 2 and "--connect" in r.stderr, r.stderr


def test_two_baud_rates_are_exit_2(shot_file):
    r = run(shot_file, "--dry-run", "--connect", "/dev/ttyUSB0:57600", "--baud", "115200")
    assert r.exit_code == 2 and "two baud rates" in r.stderr


@pytest.mark.parametrize("device", ["/dev/ttyNOSUCH0:57600", "regular"])
def test_a_serial_device_that_cannot_open_is_exit_1(shot_file, tmp_path, device):
    if device == "regular":  # a regular file is neither replayed as a log nor taken for a device
        (tmp_path / "log.tlog").write_bytes(b"")
        device = f"serial:{tmp_path / 'log.tlog'}"
    r = run(shot_file, "--connect", device, "--ready-timeout", "1")
    assert r.exit_code == 1 and "serial device" in r.stderr and "internal error" not in r.stderr, r.stderr


def test_a_shot_flown_directly_says_its_plans_warnings(tmp_path):
    shot = tmp_path / "far.yaml"  # keyframe b beyond what the vehicle can reach in 1 s: a missed keyframe
    shot.write_text(shot_text(time_b=1.0))
    r = run(shot, "--dry-run", "--mode", "stream")
    assert f"{shot}: warning: keyframes[1] (b) missed" in r.stderr


def test_a_stream_for_a_vehicle_with_drag_feeds_it_forward_and_restores_the_gain(tmp_path):
    shot = tmp_path / "drag.yaml"
    shot.write_text(shot_text().replace("max_vertical_jerk: 5}", "max_vertical_jerk: 5, drag: 0.45}"))
    with Peer() as peer:
        r = run(shot, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--json")
        assert r.exit_code == 0, r.stderr
        report = json.loads(r.stdout)
        assert report["params_set"] == {"PSC_VELXY_FF": [0.0, 0.45]}
        assert report["params_restored"] == {"PSC_VELXY_FF": 0.0} and peer.params["PSC_VELXY_FF"] == 0.0
