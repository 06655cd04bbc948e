"""`wyfiwyg compare PLAN LOG`: the flown log's position and camera-angle error against the plan,
with the plan's start found in the log."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from tests import recording_files as rf
from wyfiwyg_cli.base.fileio import write_json_atomic
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.optimiser.planfile import plan_to_dict
from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.optimiser.trajectory import Trajectory
from wyfiwyg_cli.recordings import load_recording
from wyfiwyg_cli.recordings.deviation import (
    ARRIVAL_RADIUS,
    SETTLE_S,
    _mean_square,
    deviation,
    fit_offset,
    path_distance,
)
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.shotfile.vehicle import G

T, DT = 20.0, 0.05
P0, V = np.array([-30.0, 10.0, 25.0]), np.array([3.0, 0.0, 0.0])  # east at 3 m/s
HEADING, PITCH = math.radians(90.0), math.radians(-10.0)


def line_plan(tmp_path) -> tuple[str, Trajectory]:
    """A plan file of a straight, level, constant-speed line: exact positions at every time."""
    n = int(T / DT)
    t = np.arange(n + 1) * DT
    shot_text = (
        "version: 1\nname: line\n"
        f"origin: {{lat: {rf.ORIGIN.lat}, lon: {rf.ORIGIN.lon}, alt: {rf.ORIGIN.alt}}}\n"
        "timing: {start: free, end: free}\nkeyframes:\n"
        f"  - {{position: {P0.tolist()}, heading: 90, pitch: -10, time: 0}}\n"
        f"  - {{position: {(P0 + V * T).tolist()}, heading: 90, pitch: -10, time: {T}}}\n"
    )
    shot = load_shot(tmp_path / "line.yaml", text=shot_text)
    m = shot.vehicle.mass
    traj = Trajectory(
        t=t,
        position=P0 + V * t[:, None],
        velocity=np.tile(V, (n + 1, 1)),
        body_heading_rad=np.full(n + 1, HEADING),
        body_yaw_rate=np.zeros(n + 1),
        gimbal_yaw_rad=np.zeros(n + 1),
        gimbal_pitch_rad=np.full(n + 1, PITCH),
        force=np.tile([0.0, 0.0, m * G], (n, 1)),
        yaw_torque=np.zeros(n),
        gimbal_rates=np.zeros((n, 2)),
        mass=m,
        yaw_inertia=shot.vehicle.yaw_inertia,
        keyframe_times=shot.times,
        keyframe_names=["k1", "k2"],
    )
    # The planner's plan of this shot is the line itself (no jerk, no keyframe error): the plan file
    # is its own, and verifies.
    planned = plan_shot(shot)
    assert np.abs(planned.trajectory.position - traj.position).max() < 1e-3
    path = tmp_path / "line.plan.json"
    write_json_atomic(path, plan_to_dict(planned))
    return str(path), traj


def flown_line(tmp_path, lead=7.3, north_off=1.0, heading_off=2.0, pitch_off=-1.0) -> str:
    """The line flown 1 m north of the plan, started `lead` s after the log, camera a little off."""
    t = np.arange(0.0, T + lead + 3.0, 0.1)
    pos = P0 + V * (t - lead)[:, None] + [0.0, north_off, 0.0]
    h = np.full_like(t, HEADING + math.radians(heading_off))
    poses = rf.Poses(t, pos, h, np.full_like(t, PITCH + math.radians(pitch_off)), h)
    return str(rf.write_csv(tmp_path / "flown.csv", poses))


def run(*args):
    return CliRunner().invoke(app, ["compare", *map(str, args)])


def test_compare_finds_the_start_and_measures_the_errors(tmp_path):
    plan, _ = line_plan(tmp_path)
    r = run(plan, flown_line(tmp_path), "--json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["offset_fitted"] and s["offset_s"] == pytest.approx(7.3, abs=0.02)
    assert s["position_error_m"]["rms"] == pytest.approx(1.0, abs=0.01)
    assert s["position_error_m"]["max"] == pytest.approx(1.0, abs=0.07)
    assert s["heading_error_deg"]["rms"] == pytest.approx(2.0, abs=1e-3)
    assert s["pitch_error_deg"]["max"] == pytest.approx(1.0, abs=1e-3)
    assert s["coverage"] == pytest.approx(1.0, abs=0.01)
    assert s["position_error_m"]["max_near_keyframe"] in ("k1", "k2")


def test_compare_with_a_given_offset_and_table(tmp_path):
    plan, _ = line_plan(tmp_path)
    r = run(plan, flown_line(tmp_path), "--offset", "8.3")  # 1 s late: 3 m behind along the line
    assert r.exit_code == 0, r.stderr
    assert "(given)" in r.stdout
    row = next(ln for ln in r.stdout.splitlines() if ln.startswith("position m"))
    rms = float(row.split()[2])
    assert rms == pytest.approx(math.hypot(3.0, 1.0), abs=0.01)


def test_fit_offset_directly(tmp_path):
    _, traj = line_plan(tmp_path)
    rec = load_recording(flown_line(tmp_path, lead=4.05, north_off=0.0))
    assert fit_offset(traj, rec) == pytest.approx(4.05, abs=0.01)
    dev = deviation(traj, rec)
    assert dev.position_error.max() < 0.05


@pytest.mark.parametrize("suffix,magic", [(".png", b"\x89PNG"), (".svg", b"<?xml")])
def test_plot_is_written(tmp_path, suffix, magic):
    plan, _ = line_plan(tmp_path)
    target = tmp_path / f"err{suffix}"
    r = run(plan, flown_line(tmp_path), "--plot", target)
    assert r.exit_code == 0, r.stderr
    assert target.read_bytes().startswith(magic) and f"wrote {target}" in r.stderr


def test_compare_errors_exit_2(tmp_path):
    plan, _ = line_plan(tmp_path)
    log = flown_line(tmp_path)
    r = run(plan, log, "--plot", tmp_path / "err.jpg")
    assert r.exit_code == 2 and "expected a .png or .svg" in r.stderr
    r = run(plan, log, "--offset", "500")
    assert r.exit_code == 2 and "does not overlap" in r.stderr
    mission = rf.write_litchi(tmp_path / "m.csv", np.array([[0, 0, 10.0], [10, 0, 10.0]]), [0, 0], [0, 0])
    r = run(plan, mission)
    assert r.exit_code == 2 and "without times" in r.stderr
    r = run(plan, tmp_path / "nothing.tlog")
    assert r.exit_code == 2 and "no such file" in r.stderr


def test_compare_an_imported_and_planned_flight_with_its_log(tmp_path):
    truth = rf.orbit_flight(duration=40.0)
    log = rf.write_tlog(tmp_path / "f.tlog", truth)
    cli = CliRunner()
    assert cli.invoke(app, ["import-flight", str(log), "-o", str(tmp_path / "f.yaml")]).exit_code == 0
    assert (
        cli.invoke(app, ["plan", str(tmp_path / "f.yaml"), "-o", str(tmp_path / "f.plan.json")]).exit_code
        == 0
    )
    r = run(tmp_path / "f.plan.json", log, "--json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["offset_s"] == pytest.approx(5.5, abs=0.2)  # the plan starts at take-off
    assert s["position_error_m"]["rms"] < 0.3
    assert s["heading_error_deg"]["max"] < 3.0


def test_a_repeating_flight_matches_at_its_first_repeat(tmp_path):
    t = np.arange(601) * 0.1
    phase = 2 * np.pi * t / 20.0  # three identical 20 s loops
    pos = np.column_stack([30 * np.sin(phase), 30 * np.cos(phase), np.full_like(t, 20.0)])
    h = np.unwrap(phase + np.pi)
    rec = load_recording(str(rf.write_csv(tmp_path / "loops.csv", rf.Poses(t, pos, h, np.zeros_like(t), h))))
    n = 100
    traj = Trajectory(
        t=np.arange(n + 1) * 0.1,
        position=pos[200 : 200 + n + 1] * 1.0,
        velocity=np.gradient(pos[200 : 200 + n + 1], 0.1, axis=0),
        body_heading_rad=h[200 : 200 + n + 1],
        body_yaw_rate=np.zeros(n + 1),
        gimbal_yaw_rad=np.zeros(n + 1),
        gimbal_pitch_rad=np.zeros(n + 1),
        force=np.tile([0.0, 0.0, 1.5 * G], (n, 1)),
        yaw_torque=np.zeros(n),
        gimbal_rates=np.zeros((n, 2)),
        mass=1.5,
        yaw_inertia=0.03,
    )  # seconds 20-30 of the log, the same as seconds 0-10 and 40-50
    assert fit_offset(traj, rec) == pytest.approx(0.0, abs=0.02)
    assert deviation(traj, rec).position_error.max() < 0.05


# ---- the distance to the planned path, the flown duration, and slower flights


def _trajectory(t: np.ndarray, pos: np.ndarray, names: list[str] | None = None) -> Trajectory:
    """A plan through sampled positions (level, camera fixed), keyframes at its ends."""
    n = len(t) - 1
    return Trajectory(
        t=t,
        position=pos,
        velocity=np.gradient(pos, t, axis=0),
        body_heading_rad=np.full(n + 1, HEADING),
        body_yaw_rate=np.zeros(n + 1),
        gimbal_yaw_rad=np.zeros(n + 1),
        gimbal_pitch_rad=np.full(n + 1, PITCH),
        force=np.tile([0.0, 0.0, 1.5 * G], (n, 1)),
        yaw_torque=np.zeros(n),
        gimbal_rates=np.zeros((n, 2)),
        mass=1.5,
        yaw_inertia=0.03,
        keyframe_times=np.array([0.0, t[-1]]),
        keyframe_names=names or ["start", "end"],
    )


def _legs(points: np.ndarray, durations, rate: float, hold: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Rest-to-rest legs between `points` (smoothstep in time), `hold` s still after each."""
    ts, ps, t0 = [], [], 0.0
    for a, b, d in zip(points[:-1], points[1:], durations, strict=True):
        tau = np.arange(0.0, d, 1.0 / rate)
        s = (tau / d) ** 2 * (3 - 2 * tau / d)
        ts += [t0 + tau, t0 + d + np.arange(0.0, hold, 1.0 / rate)]
        ps += [a + (b - a) * s[:, None], np.tile(b, (len(ts[-1]), 1))]
        t0 += d + hold
    return np.concatenate(ts + [[t0]]), np.concatenate(ps + [points[-1:]])


def _flown(t: np.ndarray, pos: np.ndarray, lead: float, after: float, rate: float = 10.0):
    """`pos` sampled at `t`, flown after hovering `lead` s at its start, then hovering `after` s."""
    lt = np.arange(0.0, lead + t[-1] + after, 1.0 / rate)
    at = np.column_stack([np.interp(lt - lead, t, pos[:, k]) for k in range(3)])
    h = np.full(len(lt), HEADING)
    return rf.Poses(lt, at, h, np.full(len(lt), PITCH), h)


def _last_metre(length: float) -> float:
    """The fraction u of a smoothstep leg of `length` m spent within ARRIVAL_RADIUS of its end:
    length (3 u^2 - 2 u^3) = ARRIVAL_RADIUS."""
    return min(r.real for r in np.roots([-2 * length, 3 * length, 0.0, -ARRIVAL_RADIUS]) if 0 < r.real < 0.5)


CORNERS = np.array([[0.0, 0.0, 20.0], [30.0, 0.0, 20.0], [30.0, 30.0, 25.0], [0.0, 40.0, 30.0]])


def test_path_distance_is_the_nearest_point_of_the_polyline():
    t = np.arange(0.0, 30.05, 0.05)
    pos = np.column_stack([np.interp(t, [0, 10, 20, 30], CORNERS[:, k]) for k in range(3)])
    traj = _trajectory(t, pos)
    points = np.random.default_rng(1).uniform([-10, -10, 10], [40, 50, 40], (300, 3))
    dist, foot, foot_t = path_distance(traj, points)
    # Brute force over every segment of the polyline through the stage positions.
    a, seg = pos[:-1], np.diff(pos, axis=0)
    along = np.clip(np.einsum("pij,ij->pi", points[:, None] - a, seg) / np.einsum("ij,ij->i", seg, seg), 0, 1)
    brute = np.linalg.norm(points[:, None] - (a + along[..., None] * seg), axis=2).min(axis=1)
    np.testing.assert_allclose(dist, brute, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(points - foot, axis=1), dist, atol=1e-9)
    np.testing.assert_allclose(traj.at_time(foot_t).position, foot, atol=0.01)


def test_an_on_time_flight_takes_the_plans_duration(tmp_path):
    plan, traj = line_plan(tmp_path)
    poses = _flown(traj.t, traj.position + [0.0, 0.5, 0.0], lead=7.3, after=5.0)
    r = run(plan, rf.write_csv(tmp_path / "f.csv", poses), "--json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["offset_s"] == pytest.approx(7.3, abs=0.02)
    assert s["path_distance_m"]["rms"] == pytest.approx(0.5, abs=0.01)
    # Within the 1 m radius 0.5 m to the side, the flight arrives 0.04 s sooner than the plan.
    assert s["duration_s"]["flown"] == pytest.approx(T, abs=0.1) and s["duration_s"]["plan"] == T
    r = run(plan, rf.write_csv(tmp_path / "f.csv", poses))
    assert f"duration: flown {s['duration_s']['flown']:.2f} s, planned {T:.2f} s (1.00x)" in r.stdout
    assert next(ln for ln in r.stdout.splitlines() if ln.startswith("path m")).split()[2] == "0.500"


def test_a_slower_flight_starts_where_it_started(tmp_path):
    """At half the plan's speed: compared at equal times the flight falls 30 m behind, but the start
    is where it left, the path is kept, and the duration is twice the plan's."""
    plan, traj = line_plan(tmp_path)
    slow = traj.t * 2.0
    poses = _flown(slow, traj.position + [0.0, 0.3, 0.0], lead=9.0, after=5.0)
    r = run(plan, rf.write_csv(tmp_path / "slow.csv", poses), "--json", "--plot", tmp_path / "slow.png")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["offset_s"] == pytest.approx(9.0, abs=0.05)
    assert s["position_error_m"]["max"] == pytest.approx(30.0, abs=0.5)
    assert s["path_distance_m"]["max"] == pytest.approx(0.3, abs=0.01)
    # The last metre (0.95 m along the line, 0.3 m to the side) counts at the plan's speed.
    last = math.sqrt(ARRIVAL_RADIUS**2 - 0.3**2) / 1.5 - ARRIVAL_RADIUS / 3.0
    assert s["duration_s"]["flown"] == pytest.approx(2 * T - last, abs=0.02)
    assert s["duration_s"]["ratio"] == pytest.approx(2.0, abs=0.02)
    assert (tmp_path / "slow.png").read_bytes().startswith(b"\x89PNG")


def test_a_mission_that_stops_at_each_waypoint_starts_where_it_started(tmp_path):
    """Legs flown 2.5 to 4 times slower than planned, with 3 s stops: compared at equal times the
    plan fits best 50 s into the flight; matched in order at any pace it starts where it started."""
    t, pos = _legs(CORNERS, [15.0, 15.0, 15.0], rate=20.0)
    traj = _trajectory(t, pos)
    ft, fpos = _legs(CORNERS, [37.5, 60.0, 45.0], rate=10.0, hold=3.0)
    rec = load_recording(str(rf.write_csv(tmp_path / "mission.csv", _flown(ft, fpos, lead=12.0, after=10.0))))
    assert _mean_square(traj, rec, t, np.array([12.0]))[0] > 100.0  # at equal times: far off
    dev = deviation(traj, rec)
    assert dev.offset == pytest.approx(12.0, abs=0.1)
    # Arrived at the last stop, less the last metre of the last leg, which counts at the plan's pace.
    u = _last_metre(np.linalg.norm(CORNERS[3] - CORNERS[2]))
    assert dev.duration == pytest.approx(ft[-1] - 3.0 - (45.0 - 15.0) * u, abs=0.02)
    assert dev.path_distance.max() < 0.01 and dev.path_t[-1] == pytest.approx(dev.duration, abs=0.1)


def test_a_closed_path_arrives_only_after_leaving(tmp_path):
    """A loop that ends where it starts: hovering at the start is not arriving at the end."""
    t = np.arange(0.0, 20.0 + 1e-9, 0.05)
    phase = 2 * np.pi * (t / 20.0) ** 2 * (3 - 2 * t / 20.0)
    pos = np.column_stack([20 * np.sin(phase), 20 - 20 * np.cos(phase), np.full_like(t, 25.0)])
    traj = _trajectory(t, pos)
    poses = _flown(t, pos, lead=6.0, after=5.0)
    rec = load_recording(str(rf.write_csv(tmp_path / "loop.csv", poses)))
    dev = deviation(traj, rec)
    assert dev.offset == pytest.approx(6.0, abs=0.05)
    assert dev.duration == pytest.approx(20.0, abs=0.1)
    assert dev.path_distance.max() < 0.01


def test_a_stop_near_the_end_earlier_in_the_shot_is_not_the_arrival(tmp_path):
    """The first leg stops 0.5 m from where the shot ends: the arrival is the last leg's."""
    corners = np.array([[0.0, 0.0, 20.0], [10.0, 0.0, 20.0], [20.0, 20.0, 20.0], [10.0, 0.5, 20.0]])
    traj = _trajectory(*_legs(corners, [8.0, 12.0, 12.0], rate=20.0, hold=2.0))
    ft, fpos = _legs(corners, [16.0, 24.0, 24.0], rate=10.0, hold=3.0)
    rec = load_recording(str(rf.write_csv(tmp_path / "back.csv", _flown(ft, fpos, lead=5.0, after=5.0))))
    dev = deviation(traj, rec)
    assert dev.offset == pytest.approx(5.0, abs=0.1)
    u = _last_metre(np.linalg.norm(corners[3] - corners[2]))
    assert dev.duration == pytest.approx(ft[-1] - 3.0 - 24.0 * u + 12.0 * u + 2.0, abs=0.02)


def test_a_flight_that_never_settles_has_no_duration(tmp_path):
    plan, _ = line_plan(tmp_path)
    r = run(plan, flown_line(tmp_path), "--json")  # it flies on past the end
    s = json.loads(r.stdout)
    assert s["duration_s"]["flown"] is None and s["duration_s"]["ratio"] is None
    assert "never settled within 1 m" in run(plan, flown_line(tmp_path)).stdout


def test_the_help_states_the_arrival_rule():
    text = " ".join(run("--help").stdout.split())
    assert f"within {ARRIVAL_RADIUS:g} m of the plan's final position and stays there until {SETTLE_S:g} s" in text


def test_angles_past_nadir_compare_as_the_same_pointing():
    from wyfiwyg_cli.recordings.deviation import angle_errors

    r = np.radians
    # a gimbal at its -90 deg stop on a vehicle pitched 3 deg nose-down: pitch -87, heading turned round
    dh, dp = angle_errors(np.array([r(190.0)]), np.array([r(-87.0)]), np.array([r(10.0)]), np.array([r(-90.0)]))
    assert np.degrees(dh[0]) == pytest.approx(0.0, abs=1e-9) and np.degrees(dp[0]) == pytest.approx(-3.0)
    # away from nadir nothing changes
    dh, dp = angle_errors(np.array([r(30.0)]), np.array([r(-20.0)]), np.array([r(10.0)]), np.array([r(-25.0)]))
    assert np.degrees(dh[0]) == pytest.approx(20.0) and np.degrees(dp[0]) == pytest.approx(5.0)
