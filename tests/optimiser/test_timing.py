"""Global time optimisation: the envelope gradient against finite differences of re-solved QPs, jerk
reduction with --keep-duration, the duration against --time-weight, the re-timed shot file, and
`plan --optimize-time` keeping explicit times."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import SHOTS_DIR, run_cli
from wyfiwyg_cli.optimiser.planner import plan_shot, solve_checked
from wyfiwyg_cli.optimiser.timing import Blend, _Objective, _Param, optimize_times, optimize_untimed
from wyfiwyg_cli.shotfile.load import load_shot

COAST = SHOTS_DIR / "uneven_coast.yaml"
CITY = SHOTS_DIR / "uneven_city.yaml"
UNEVEN = ["uneven_coast", "uneven_city", "uneven_river"]  # even times, uneven distances

SHORT = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [3, 0, 10], heading: 0, time: 3}
  - {position: [20, 2, 12], heading: 20, time: 6}
  - {position: [24, 2, 12], heading: 30, time: 9}
"""


# ------------------------------------------------------------------------------------------ gradient


def _gradients(shot, h=1e-5, blend=Blend()):
    """The envelope gradient of f over every keyframe time but the first (the last one free: the
    duration too), and central differences of f re-solved with PIQP on the same stages (and, for a
    shot with keep-out objects, the same keep-out rows: f is that convex problem's). The step stays
    inside a stage: f jumps where a hold covers one more stage, and dolly_facade's filled-in hold
    starts 8e-5 s from a stage boundary."""
    m = len(shot.keyframes)
    anchored = np.zeros(m, bool)
    anchored[0] = True
    obj = _Objective(shot, _Param(shot, anchored), 0.0, "envelope", "piqp")
    obj.blend = blend
    times = shot.times.copy()
    solved = obj.solve(times)
    grad = obj.grad_times(times, solved)
    fd = np.zeros(m)
    for j in range(1, m):
        values = []
        for sign in (1, -1):
            tt = times.copy()
            tt[j] += sign * h
            again = solve_checked(shot, tt, obj.stages, backend="piqp", previous=solved)
            values.append(blend.objective(again.qp, again.solution.x))
        fd[j] = (values[0] - values[1]) / (2 * h)
    return grad, fd


def _off_grid(name):
    """The bundled shot with its inner keyframe times moved off the stage grid."""
    shot = load_shot(SHOTS_DIR / f"{name}.yaml")
    t = shot.times.copy()
    t[1:-1] += 0.013
    return shot.with_times(t)


def _assert_close(grad, fd):
    assert grad[0] == 0 and np.count_nonzero(np.abs(fd) > 0.1) >= 3  # the comparison means something
    # (a keyframe inside a hold's symmetric surroundings can have a zero derivative)
    assert np.all(np.abs(grad - fd) <= 1e-3 * np.abs(fd) + 1e-7 * np.abs(fd).max()), (grad, fd)


@pytest.mark.parametrize("name", ["reveal", "dolly_facade"])
def test_envelope_gradient_matches_finite_differences(name):
    _assert_close(*_gradients(load_shot(SHOTS_DIR / f"{name}.yaml")))


@pytest.mark.parametrize("name", ["uneven_coast", "flythrough"])
def test_envelope_gradient_matches_finite_differences_off_the_stage_grid(name):
    _assert_close(*_gradients(_off_grid(name)))


@pytest.mark.parametrize("name", ["uneven_coast", "flythrough"])
def test_envelope_gradient_of_the_duration_with_keyframes_on_stage_boundaries(name):
    _assert_close(*_gradients(load_shot(SHOTS_DIR / f"{name}.yaml")))


def test_envelope_gradient_of_a_blended_objective_matches_finite_differences():
    """The camera and position blocks priced apart (as the time optimisation does by default): the
    keyframe terms and the duration's Lagrangian each scaled by their block's price."""
    _assert_close(*_gradients(_off_grid("uneven_coast"), blend=Blend(position=2.0, camera=0.3)))


def test_the_blocks_are_the_plans_objective():
    result = plan_shot(load_shot(COAST))
    f_pos, f_cam = Blend().parts(result.qp, result.solution.x)
    assert f_pos > 0 and f_cam > 0
    assert f_pos + f_cam == pytest.approx(result.solution.objective, rel=1e-9)
    blend = Blend.normalised((f_pos, f_cam), 0.5)
    assert blend.objective(result.qp, result.solution.x) == pytest.approx(f_pos + f_cam, rel=1e-9)
    assert blend.camera * f_cam == pytest.approx(0.5 * blend.position * f_pos, rel=1e-9)


# ------------------------------------------------------------------------------------------ optimisation


@pytest.mark.parametrize("name", UNEVEN)
def test_keep_duration_smooths_the_position_without_sacrificing_the_camera(name):
    """The issue's goal, measured on a fresh plan of the times found: position jerk down >= 40% and
    angular jerk up <= 10% (down, on these shots, where the turns are uneven too)."""
    shot = load_shot(SHOTS_DIR / f"{name}.yaml")
    result = optimize_times(shot, keep_duration=True)
    # result.after is that fresh plan (optimize_times plans the times found at the default tolerances).
    before, after = result.before.summary, result.after.summary
    assert after["mean_jerk_mps3"] <= 0.6 * before["mean_jerk_mps3"]
    assert after["mean_angular_jerk_dps3"] <= 1.1 * before["mean_angular_jerk_dps3"]
    assert after["duration_s"] == pytest.approx(before["duration_s"], abs=1e-9)
    assert result.shot.times[0] == 0 and result.shot.times[-1] == pytest.approx(shot.duration)
    assert np.all(np.diff(result.shot.times) >= shot.timing.min_gap - 1e-9)
    assert after["max_position_error_m"] <= 0.05
    assert result.objective_after < result.objective_before


def test_the_search_s_trial_points_stay_near_its_path(monkeypatch):
    """L-BFGS-B steps first by the whole gradient when every variable has both bounds: uneven_coast's
    first trial points then squeezed 4 s segments to 0.2 s (far out of reach, PIQP's), and the search
    took 28 solves. With a first step of unit length no trial squeezes a segment to less than half of
    what the result gives it, and the search ends within 20 solves."""
    from wyfiwyg_cli.optimiser import timing

    trials = []
    real = timing._Objective.solve
    monkeypatch.setattr(timing._Objective, "solve", lambda self, times: trials.append(times) or real(self, times))
    shot = load_shot(COAST)
    result = optimize_times(shot, keep_duration=True)
    start = np.diff(shot.times)
    least = min(float((np.diff(t) / start).min()) for t in trials)
    assert least >= 0.5 * (np.diff(result.shot.times) / start).min()
    assert result.evaluations == len(trials) <= 20
    assert result.after.summary["mean_jerk_mps3"] <= 0.6 * result.before.summary["mean_jerk_mps3"]


def test_the_camera_weight_leans_either_way():
    shot = load_shot(SHOTS_DIR / "uneven_river.yaml")
    position, camera = (optimize_times(shot, keep_duration=True, camera_weight=c).after.summary for c in (0.1, 3.0))
    assert position["mean_jerk_mps3"] < camera["mean_jerk_mps3"]
    assert camera["mean_angular_jerk_dps3"] < position["mean_angular_jerk_dps3"]


def test_camera_weight_must_not_be_negative(tmp_path):
    result = run_cli("optimize-time", COAST, "--camera-weight", "-1", "-o", tmp_path / "x.yaml")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --camera-weight: expected a number >= 0")
    assert list(tmp_path.iterdir()) == []


def test_duration_falls_as_the_time_weight_rises():
    shot = load_shot("short.yaml", SHORT)
    durations = []
    for weight in (0.1, 1.0, 10.0):
        result = optimize_times(shot, time_weight=weight)
        durations.append(result.shot.duration)
        assert result.after.summary["max_position_error_m"] <= 0.05
        assert result.objective_after <= result.objective_before + 1e-9
    assert durations[0] > durations[1] > durations[2]
    assert durations[0] > 9 > durations[2]  # from the 9 s given: longer when time is cheap, shorter when dear


@pytest.mark.parametrize("weight", ["0", "-1", "nan"])
def test_time_weight_must_be_positive(tmp_path, weight):
    result = run_cli("optimize-time", COAST, "--time-weight", weight, "-o", tmp_path / "x.yaml")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --time-weight: expected a number > 0")
    assert list(tmp_path.iterdir()) == []


def test_time_weight_zero_in_the_library_is_an_input_error():
    from wyfiwyg_cli.base.errors import InputError

    with pytest.raises(InputError):
        optimize_times(load_shot("short.yaml", SHORT), time_weight=0.0)


def test_keep_duration_and_time_weight_together_are_exit_2(tmp_path):
    result = run_cli("optimize-time", COAST, "--keep-duration", "--time-weight", "1",
                     "-o", tmp_path / "x.yaml")
    assert result.exit_code == 2 and list(tmp_path.iterdir()) == []


def test_weights_time_zero_in_the_file_is_exit_2(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text(SHORT.replace("version: 1\n", "version: 1\nweights: {time: 0}\n"))
    result = run_cli("validate", path)
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [f"error: {path}:2:17: weights.time: expected a number > 0, found 0"]


@pytest.fixture(scope="module")
def retimed_coast(tmp_path_factory):
    out = tmp_path_factory.mktemp("retime") / "coast.yaml"
    result = run_cli("optimize-time", COAST, "--keep-duration", "-o", out, "--json")
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout), out


def test_keep_duration_smooths_uneven_coast(retimed_coast):
    report, out = retimed_coast
    before, after = report["before"], report["after"]
    assert after["mean_jerk_mps3"] <= 0.75 * before["mean_jerk_mps3"]
    assert after["duration_s"] == pytest.approx(20)
    assert after["max_position_error_m"] <= 0.05
    assert set(report) >= {"before", "after", "iterations", "time_s", "stop_reason", "keyframe_times_s"}
    assert report["keyframe_times_s"] == after["keyframe_times_s"]
    assert report["keyframe_times_s"][0] == 0 and report["keyframe_times_s"][-1] == 20
    # the long legs got more time than the short ones (4, 25, 6, 25, 4 m at 4 s each before; the
    # last short one turns the camera by 10 deg in heading and pitch into a stop, and keeps its time)
    legs = np.diff(report["keyframe_times_s"])
    assert legs[1] > legs[0] and legs[3] > legs[2]


def test_retimed_shot_keeps_the_comments_and_validates(retimed_coast):
    _, out = retimed_coast
    original = COAST.read_text().splitlines()
    written = out.read_text().splitlines()
    comments = [line for line in original if line.lstrip().startswith("#")]
    assert comments and [line for line in written if line.lstrip().startswith("#")] == comments
    assert len(written) == len(original)
    # only the times changed
    strip = [line.split("time:")[0] for line in written]
    assert strip == [line.split("time:")[0] for line in original]
    assert run_cli("validate", out).exit_code == 0
    assert (out.parent / "coast.plan.json").is_file()


def test_planning_the_retimed_shot_reproduces_after(retimed_coast):
    report, out = retimed_coast
    again = plan_shot(load_shot(out)).summary
    after = report["after"]
    assert again["keyframe_times_s"] == pytest.approx(after["keyframe_times_s"], abs=1e-12)
    assert again["duration_s"] == pytest.approx(after["duration_s"], rel=1e-6)
    assert again["mean_jerk_mps3"] == pytest.approx(after["mean_jerk_mps3"], rel=1e-6)
    plan = json.loads((out.parent / "coast.plan.json").read_text())
    assert plan["summary"]["mean_jerk_mps3"] == pytest.approx(after["mean_jerk_mps3"], rel=1e-9)


def test_plan_optimize_time_keeps_explicit_times(tmp_path):
    reveal = SHOTS_DIR / "reveal.yaml"
    result = run_cli("plan", reveal, SHOTS_DIR / "flythrough.yaml", "--optimize-time", "--json",
                 "--out-dir", tmp_path, "--jobs", "1")
    assert result.exit_code == 0, result.stderr
    optimised, fly = json.loads(result.stdout)
    filled = load_shot(reveal).times
    times = optimised["keyframe_times_s"]
    assert times[0] == 0 and times[-1] == 20  # the file's only explicit time
    assert np.abs(np.subtract(times, filled)).max() > 0.1  # the others were chosen
    assert np.all(np.diff(times) > 0)
    assert optimised["max_position_error_m"] <= 0.05
    assert fly["keyframe_times_s"] == [0, 6, 11, 16, 23]  # every time explicit: nothing moves


def test_optimize_untimed_lowers_the_objective():
    shot = load_shot(SHOTS_DIR / "reveal.yaml")
    result = optimize_untimed(shot)
    assert result.shot.times[-1] == 20
    assert result.objective_after < result.objective_before
    assert [k.time_given for k in result.shot.keyframes] == [True] * 5


# Found by fuzzing plan --optimize-time with the random shots of test_properties.py: far-apart keyframes
# that the limits cannot reach, so the objective is large and rough in the times.
UNREACHABLE_SOLVE = """version: 1
limits: {fence: [[-60, -60], [60, -60], [60, 60], [-60, 60]]}
keyframes:
  - {position: [0, 0, 24.18], heading: 9.7, pitch: -33.2, hold: 1}
  - {position: [13.6, -50.0, 9.67], heading: 6.2, pitch: 0, time: 9.44}
  - {position: [-1.9, 24.86, 51.19], look_at: [21.64, 0.0, 22.5]}
  - {position: [0, 0, 2.0], look_at: [0.0, 25.69, 13.6]}
  - {position: [-0.64, 0, 25.48], heading: 556.8, pitch: 0}
"""
UNREACHABLE_WORSE = """version: 1
limits: {fence: [[-60, -60], [60, -60], [60, 60], [-60, 60]]}
keyframes:
  - {position: [1.1, 47.17, 43.29], heading: 0, pitch: 0, hold: 0.5}
  - {position: [-14.6, 24.93, 4.0], heading: 65.5, pitch: -37.8, time: 10.23, hold: 0.5}
  - {position: [0, 14.03, 35.65], heading: -254.6, pitch: -12.3}
  - {position: [-50.0, 27.71, 27.94], look_at: [-42.15, -49.57, 0], turn: cw}
"""


def test_a_failed_trial_solve_does_not_end_the_time_optimisation():
    shot = load_shot("unreachable.yaml", UNREACHABLE_SOLVE)
    plan_shot(shot)  # the shot itself plans
    result = optimize_untimed(shot)
    assert result.objective_after <= result.objective_before * (1 + 1e-9)


def test_time_optimisation_never_returns_worse_times():
    shot = load_shot("worse.yaml", UNREACHABLE_WORSE)
    result = optimize_untimed(shot)
    assert result.objective_after <= result.objective_before * (1 + 1e-9), result.stop_reason


def test_optimize_untimed_keeps_explicit_times_to_the_last_digit():
    text = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [3, 0, 10], heading: 0, time: 3.0004}
  - {position: [20, 2, 12], heading: 20}
  - {position: [24, 2, 12], heading: 30, time: 9.12345}
"""
    shot = load_shot("digits.yaml", text)
    assert [k.time_given for k in shot.keyframes] == [False, True, False, True]
    times = optimize_untimed(shot).shot.times
    assert times[1] == 3.0004 and times[3] == 9.12345, times


def test_keep_duration_keeps_a_filled_in_duration_to_the_millisecond():
    """A duration the file left to be filled in is written like every other chosen time, in
    milliseconds (the re-timed file says no more digits than it means)."""
    text = "version: 1\nkeyframes:\n" + "".join(
        f"  - {{position: {p}, heading: {h}}}\n"
        for p, h in (([0, 0, 10], 0), ([3, 0, 10], 0), ([20, 2, 12], 20), ([24, 2.1, 12], 30)))
    shot = load_shot("filled.yaml", text)
    assert not shot.keyframes[-1].time_given and shot.duration * 1000 % 1 > 0.1
    result = optimize_times(shot, keep_duration=True)
    assert result.shot.duration == pytest.approx(shot.duration, abs=5e-4)
    assert result.shot.duration == round(result.shot.duration, 3)


def test_a_search_retries_osqp_after_1_2_4_fallbacks_in_a_row(monkeypatch):
    """Where a limit binds for long, OSQP's attempt fails every time: after n fallbacks in a row it is
    tried again only when n is a power of two (the others go to PIQP at once)."""
    from wyfiwyg_cli.optimiser import solver as solver_mod

    text = (SHOTS_DIR / "uneven_city.yaml").read_text().replace(
        "vehicle: default", "vehicle: {base: default, max_horizontal_speed: 7}")
    shot = load_shot("slow.yaml", text)
    attempts = []
    real = solver_mod.Solver.solve
    monkeypatch.setattr(solver_mod.Solver, "solve", lambda self, *a, **k: attempts.append(1) or real(self, *a, **k))
    previous, streaks, tried = None, [], []
    for _ in range(6):
        before = len(attempts)
        previous = solve_checked(shot, previous=previous)
        streaks.append(previous.fallbacks)
        tried.append(len(attempts) > before)
    assert streaks == [1, 2, 3, 4, 5, 6], streaks  # OSQP never made one here
    assert tried == [True, True, True, False, True, False]  # after 0, 1, 2, 3, 4, 5 fallbacks
