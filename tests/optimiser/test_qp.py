"""The QP and the planner: limits kept on shots built to press against them, convergence in dt, rest
ends and holds, missed keyframes named by their limit, infeasible limits, OSQP against PIQP, and the
QP's own bookkeeping (objective, dynamics rows)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tests.conftest import assert_within_bounds, bound_violations, keyframe_errors, planned
from wyfiwyg_cli.base.errors import InfeasibleError
from wyfiwyg_cli.optimiser import model
from wyfiwyg_cli.optimiser.planner import missed_keyframes, plan_shot
from wyfiwyg_cli.optimiser.qp import build_qp
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.shotfile.vehicle import G

# Shots that press against the limits, with the limits they must touch.
STRESS = {
    "speed": ("""version: 1
vehicle: {max_horizontal_force: 60, max_horizontal_speed: 5}
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 0}
  - {name: far, position: [0, 60, 10], heading: 0, time: 6}
""", {"horizontal speed"}),
    "climb": ("""version: 1
vehicle: {max_thrust: 100, max_ascent_speed: 2}
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 0}
  - {name: high, position: [0, 0, 40], heading: 0, time: 6}
""", {"vertical speed"}),
    "distance": ("""version: 1
limits: {max_distance: 40}
keyframes:
  - {position: [0, -39, 10], heading: 0}
  - {position: [39, 0, 10], heading: 0, time: 6}
  - {position: [0, 39, 10], heading: 0, time: 12}
  - {position: [-39, 0, 10], heading: 0, time: 18}
""", {"max distance", "horizontal speed"}),
    "fence": ("""version: 1
limits: {fence: [[-20, -20], [20, -20], [20, 20], [-20, 20]]}
keyframes:
  - {position: [-19.5, -19.5, 10], heading: 0}
  - {position: [19.5, -19.5, 10], heading: 0, time: 4}
  - {position: [19.5, 19.5, 10], heading: 0, time: 8}
  - {position: [-19.5, 19.5, 10], heading: 0, time: 12}
""", {"fence"}),
    "bounce": ("""version: 1
vehicle: {max_thrust: 100, max_ascent_speed: 20, max_descent_speed: 20}
limits: {min_altitude: 5, max_altitude: 12}
keyframes:
  - {position: [0, 0, 11.9], heading: 0}
  - {position: [10, 0, 5.1], heading: 0, time: 2}
  - {position: [20, 0, 11.9], heading: 0, time: 4}
  - {position: [30, 0, 5.1], heading: 0, time: 6}
""", {"thrust"}),
    "jerk": ("""version: 1
vehicle: {max_horizontal_jerk: 2, max_vertical_jerk: 1}
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [8, 0, 14], heading: 0, time: 3}
  - {position: [8, 8, 10], heading: 0, time: 6}
""", {"horizontal jerk", "vertical jerk"}),
    "drag": ("""version: 1
vehicle: {drag: 0.5, max_horizontal_force: 6}
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {name: far, position: [0, 60, 10], heading: 0, time: 8}
""", {"horizontal force"}),
    "swing": ("""version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [1, 0, 10], heading: 170, pitch: -80, time: 1.5}
  - {position: [2, 0, 10], heading: -20, pitch: 25, time: 3}
""", {"body yaw rate", "gimbal yaw range"}),
}


def _touched(result) -> set[str]:
    prefix = "limit touched: "
    return {w[len(prefix):].split(" at t = ")[0] for w in result.warnings if w.startswith(prefix)}


@pytest.fixture(scope="module")
def stress():
    return {name: plan_shot(load_shot(f"{name}.yaml", text)) for name, (text, _) in STRESS.items()}


@pytest.mark.parametrize("name", list(STRESS))
def test_limits_are_kept_where_the_shot_presses_against_them(stress, name):
    result = stress[name]
    assert STRESS[name][1] <= _touched(result)
    assert_within_bounds(result.trajectory, result.shot)
    # and the touched limits really are reached: the checker is not vacuous
    worst = bound_violations(result.trajectory, result.shot)
    for limit in STRESS[name][1]:
        assert worst[limit] > -0.01, (limit, worst[limit])


def test_the_bound_checker_catches_a_violation(stress):
    result = stress["speed"]
    slower = dataclasses.replace(result.shot.vehicle, max_horizontal_speed=4.9)
    shot = dataclasses.replace(result.shot, vehicle=slower)
    assert bound_violations(result.trajectory, shot)["horizontal speed"] > 1e-3


def test_written_states_follow_the_dynamics_exactly():
    result = planned("reveal")
    traj, shot = result.trajectory, result.shot
    x0 = np.concatenate([traj.position[0], [traj.body_heading_rad[0]], traj.velocity[0], [traj.body_yaw_rate[0]],
                         [traj.gimbal_yaw_rad[0], traj.gimbal_pitch_rad[0]]])
    u = np.column_stack([traj.force, traj.yaw_torque, traj.gimbal_rates])
    x = model.simulate(x0, u, traj.dt, shot.vehicle.mass, shot.vehicle.yaw_inertia)
    assert np.allclose(x[:, model.R], traj.position, atol=1e-9)
    assert np.allclose(x[:, model.V], traj.velocity, atol=1e-9)
    assert np.allclose(x[:, model.PHI_G], traj.gimbal_pitch_rad, atol=1e-12)


# ------------------------------------------------------------------------------------------ missed keyframes


def test_keyframe_missed_for_a_speed_limit_names_the_limit(stress):
    result = stress["speed"]
    missed = [w for w in result.warnings if "missed" in w]
    far = next(w for w in missed if w.startswith("keyframes[1] (far) missed by"))
    assert "held back by the horizontal speed limit" in far
    assert "tolerance 0.5 m, 3 deg" in far
    assert [m.label for m in missed_keyframes(result, 0.5, 3.0)] == ["keyframes[0] (k1)", "keyframes[1] (far)"]
    # 60 m in 6 s from rest to rest at 5 m/s: the vehicle gets no farther than 5 m/s x 6 s
    span = np.linalg.norm(result.trajectory.position[-1] - result.trajectory.position[0])
    assert span < 30
    pos, _, _ = keyframe_errors(result.trajectory, result.shot)
    assert pos[1] == pytest.approx(float(far.split("missed by ")[1].split(" m")[0]), abs=0.006)


def test_keyframe_missed_for_a_vertical_speed_limit_names_it(stress):
    high = next(w for w in stress["climb"].warnings if w.startswith("keyframes[1] (high) missed"))
    assert "held back by the vertical speed limit" in high
    assert stress["climb"].trajectory.velocity[:, 2].max() <= 2 * (1 + 1e-3)


def test_pitch_outside_the_gimbal_range_names_the_gimbal_pitch_range():
    text = """version: 1
vehicle: mavic3
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {name: up, position: [0, 10, 10], heading: 0, pitch: 60}
  - {position: [0, 20, 10], heading: 0}
"""
    result = plan_shot(load_shot("g.yaml", text))
    (missed,) = [w for w in result.warnings if "missed" in w]
    assert missed.startswith("keyframes[1] (up) missed by 0.00 m, heading 0.0 deg, pitch 25.0 deg")
    assert missed.endswith("held back by the gimbal pitch range limit")
    assert math.degrees(result.trajectory.gimbal_pitch_rad.max()) == pytest.approx(35, abs=0.12)


# ------------------------------------------------------------------------------------------ infeasible limits


@pytest.mark.parametrize(("vehicle", "what"), [
    ("{min_thrust: 20}", "vehicle.min_thrust 20 N"),  # 1.5 kg: hover needs 14.7 N
    ("{max_thrust: 10}", "vehicle.max_thrust 10 N"),
    ("{mass: 4, max_thrust: 35, min_thrust: 5}", "m g = 39.2 N"),
])
def test_thrust_bounds_without_hover_are_infeasible(vehicle, what):
    text = f"""version: 1
vehicle: {vehicle}
keyframes:
  - {{position: [0, 0, 10], heading: 0}}
  - {{position: [0, 10, 10], heading: 0}}
"""
    with pytest.raises(InfeasibleError) as info:
        plan_shot(load_shot("t.yaml", text))
    assert info.value.exit_code == 2
    msg = info.value.message
    assert msg.startswith("t.yaml: limits leave no feasible trajectory: vehicle.min_thrust")
    assert what in msg and "hover" in msg


def test_free_ends_without_holds_do_not_need_hover_thrust():
    # a vehicle that cannot hover may still fly a shot that never rests (falling with a push)
    text = """version: 1
vehicle: {min_thrust: 0, max_thrust: 10}
timing: {start: free, end: free}
keyframes:
  - {position: [0, 0, 60], heading: 0, time: 0}
  - {position: [0, 0, 50], heading: 0, time: 2}
"""
    result = plan_shot(load_shot("f.yaml", text))
    assert_within_bounds(result.trajectory, result.shot)


# ------------------------------------------------------------------------------------------ dt, rest, holds


# The discretisation converges at first order in dt (a rest end is one whole still stage, so the
# motion window shrinks by dt). reveal differed by 11 cm at 15.8 s while its filled-in times gave no
# time to speed up from rest and slow down to its hold (7 cm at 4.3 s since).
@pytest.mark.parametrize("name", ["uneven_coast", "flythrough", "orbit", "reveal", "dolly_facade"])
def test_the_plan_converges_in_dt(name):
    coarse = planned(name)
    shot = coarse.shot
    fine = plan_shot(dataclasses.replace(shot, timing=dataclasses.replace(shot.timing, dt=0.02)))
    assert fine.summary["stages"] == round(shot.duration / 0.02)
    assert coarse.summary["dt_s"] == pytest.approx(0.05, rel=0.01)
    t = np.linspace(0, shot.duration, 997)
    gap = np.linalg.norm(coarse.trajectory.at_time(t).position - fine.trajectory.at_time(t).position, axis=1)
    assert gap.max() < 0.10
    head = np.abs(coarse.trajectory.at_time(t).heading_rad - fine.trajectory.at_time(t).heading_rad)
    assert np.degrees(head).max() < 1.0


@pytest.mark.parametrize("name", ["reveal", "orbit", "valley", "flythrough"])
def test_rest_start_and_end(name):
    result = planned(name)
    traj, veh = result.trajectory, result.shot.vehicle
    assert result.shot.timing.start == result.shot.timing.end == "rest"
    for i, stage in ((0, 0), (-1, -1)):
        # to the solver's accuracy on equality rows
        assert np.allclose(traj.velocity[i], 0, atol=1e-6)
        assert traj.body_yaw_rate[i] == pytest.approx(0, abs=1e-6)
        # zero acceleration: the first and last stages hover
        assert np.allclose(traj.force[stage], [0, 0, veh.mass * G], atol=1e-6)
        assert np.allclose(traj.gimbal_rates[stage], 0, atol=1e-8)


def test_free_end_keeps_moving():
    text = """version: 1
timing: {end: free}
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 0}
  - {position: [0, 20, 10], heading: 0, time: 4}
"""
    traj = plan_shot(load_shot("free.yaml", text)).trajectory
    assert np.allclose(traj.velocity[0], 0, atol=1e-9)
    assert np.linalg.norm(traj.velocity[-1]) > 0.5


HOLDS = [("dolly_facade", "centre"), ("reveal", "hold on dome")]


@pytest.mark.parametrize(("name", "keyframe"), HOLDS)
def test_the_vehicle_is_still_during_a_hold(name, keyframe):
    result = planned(name)
    k = next(k for k in result.shot.keyframes if k.name == keyframe)
    assert k.hold > 0
    dt = result.trajectory.dt
    # every stage boundary inside the hold
    t = np.arange(np.ceil(k.time / dt), np.floor((k.time + k.hold) / dt) + 1) * dt
    assert len(t) >= k.hold / dt - 1
    pose = result.trajectory.at_time(t)
    assert np.abs(pose.velocity).max() < 1e-6
    assert np.linalg.norm(pose.position - k.position, axis=1).max() < 0.05
    assert np.ptp(pose.heading_rad) < 1e-6 and np.ptp(pose.pitch_rad) < 1e-6
    assert abs(math.degrees(pose.pitch_rad[0] - k.pitch_rad)) < 0.5
    # and it moves before and after
    assert np.linalg.norm(result.trajectory.at_time(k.time - 1.0).velocity) > 0.1
    assert np.linalg.norm(result.trajectory.at_time(k.time + k.hold + 1.0).velocity) > 0.1


@pytest.mark.parametrize(("name", "keyframe"), HOLDS)
def test_the_vehicle_is_still_for_the_whole_hold(name, keyframe):
    result = planned(name)
    k = next(k for k in result.shot.keyframes if k.name == keyframe)
    pose = result.trajectory.at_time(np.linspace(k.time, k.time + k.hold, 101))
    assert np.linalg.norm(pose.velocity, axis=1).max() < 1e-3


# ------------------------------------------------------------------------------------------ solvers, the QP


# Shots whose keep-out rounds add no rows: with rows, the planes of each round depend on the solution
# before it, so the two solvers solve slightly different problems (test_keepout.py: either keeps them out).
@pytest.mark.parametrize("name", ["orbit", "uneven_coast", "dolly_facade"])
def test_osqp_and_piqp_agree_on_the_objective(name):
    shot = planned(name).shot
    a = plan_shot(shot, backend="osqp")
    b = plan_shot(shot, backend="piqp")
    assert a.summary["solver"]["name"] == "osqp" and b.summary["solver"]["name"] == "piqp"
    fa, fb = a.summary["objective"], b.summary["objective"]
    assert fa > 0
    assert abs(fa - fb) <= 1e-4 * abs(fb), (fa, fb)
    t = np.linspace(0, shot.duration, 301)
    assert np.abs(a.trajectory.at_time(t).position - b.trajectory.at_time(t).position).max() < 0.01


DESCENT = """version: 1
keyframes:
  - {position: [0, 0, 25], heading: 0, pitch: 0}
  - {position: [0, 0, 2], heading: 0, pitch: 0}
"""


def test_osqp_and_piqp_agree_where_a_speed_limit_holds_the_shot():
    shot = load_shot("descent.yaml", DESCENT)
    a = plan_shot(shot, backend="osqp")
    b = plan_shot(shot, backend="piqp")
    assert "limit touched: vertical speed" in " ".join(b.warnings)
    fa, fb = a.summary["objective"], b.summary["objective"]
    assert abs(fa - fb) <= 1e-4 * abs(fb), (fa, fb)
    assert np.allclose(a.trajectory.velocity[-1], 0, atol=1e-6)


def test_objective_is_the_quadratic_form_near_the_origin():
    result = planned("uneven_coast")
    qp, x = result.qp, result.solution.x
    quad = 0.5 * x @ (qp.P @ x + qp.P.T @ x - qp.P.diagonal() * x) + qp.q @ x + qp.const
    assert qp.objective(x) == pytest.approx(quad, rel=1e-6, abs=1e-6)
    assert result.summary["objective"] == pytest.approx(qp.objective(x), rel=1e-6)
    # P is given as its upper triangle
    assert (abs(qp.P - qp.P.tocsr().__class__(np.triu(qp.P.toarray()))) > 0).nnz == 0


def test_dynamics_rows_hold_for_the_simulated_states():
    result = planned("uneven_coast")
    qp, traj = result.qp, result.trajectory
    x = np.column_stack([traj.position, traj.body_heading_rad, traj.velocity, traj.body_yaw_rate, traj.gimbal_yaw_rad,
                         traj.gimbal_pitch_rad]).ravel()
    u = np.column_stack([traj.force, traj.yaw_torque, traj.gimbal_rates]).ravel()
    ax = qp.A @ np.concatenate([x, u])
    rows = qp.row_group == qp.groups.index("dynamics")
    assert rows.sum() == qp.layout.stages * model.NX
    assert np.abs(ax[rows] - qp.l[rows]).max() < 1e-9
    assert qp.layout.n_vars == model.NX * (qp.layout.stages + 1) + model.NU * qp.layout.stages


def test_build_qp_with_given_times_and_stages():
    shot = planned("uneven_coast").shot
    times = shot.times * 1.1
    qp = build_qp(shot, times, stages=123)
    assert qp.layout.stages == 123
    assert qp.dt == pytest.approx(times[-1] / 123)
    assert [tg.t for tg in qp.targets] == pytest.approx(list(times))


def test_keyframe_weight_zero_lets_the_plan_ignore_it():
    base = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 0}
  - {position: [0, 10, 10], heading: 0, time: 4%s}
  - {position: [0, 20, 10], heading: 0, time: 8}
"""
    detour = base.replace("[0, 10, 10]", "[6, 10, 10]")
    ignored = plan_shot(load_shot("w.yaml", detour % ", weight: 0"))
    kept = plan_shot(load_shot("w.yaml", detour % ""))
    assert abs(ignored.trajectory.at_time(4.0).position[0]) < 0.05
    assert kept.trajectory.at_time(4.0).position[0] == pytest.approx(6, abs=0.05)


def test_version_1_scene_boxes_warn_but_never_constrain():
    base = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 0}
  - {position: [0, 40, 10], heading: 0, time: 10}
"""
    scene = "scene:\n  - {name: tower, box: {center: [0, 20, 10], size: [4, 4, 30]}}\n" \
            "  - {name: shed, box: {center: [30, 20, 2], size: [4, 4, 4]}}\n  - {point: [0, 20, 30]}\n"
    plain = plan_shot(load_shot("plain.yaml", base))
    boxed = plan_shot(load_shot("boxed.yaml", base + scene))
    assert np.allclose(plain.trajectory.position, boxed.trajectory.position, atol=1e-6)
    (tower,) = [w for w in boxed.warnings if "scene box" in w]
    assert tower.startswith("the path passes through scene box 'tower' between t = ")
    times, why = tower.split("t = ")[1].split(" s (")
    t0, t1 = (float(x) for x in times.split(" and "))
    assert why.startswith("version 1 scenes are for previews only: with `version: 2` the plan keeps 2 m clear")
    # inside |north - 20| <= 2: symmetric about the middle of the shot
    assert t0 < 5 < t1 and t0 + t1 == pytest.approx(10, abs=0.1)
    assert not [w for w in plain.warnings if "scene" in w]
