"""Valid shots that a hostile or careless user writes and the planner once got wrong (issue 21, items 2
to 6): a false "no route" where the ground is under an object, a ceiling whose centimetre decided
between a plan and none, fine time steps failing their own verification, searches for a timing that
none can give running for ever, and far objects costing what near ones do."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from tests.conftest import run_cli
from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.shotfile import scene
from wyfiwyg_cli.shotfile.load import load_shot

MEASURE = 0.05  # m inside a clearance the finely sampled plan may come (the keep-out measure)


def _text(keyframes, objects=(), **top) -> str:
    return yaml.safe_dump({"version": 2, **top, "keyframes": keyframes, "scene": list(objects)}, sort_keys=False)


def _plan(text: str):
    return plan_shot(load_shot("adversarial.yaml", text))


def _closest(result) -> float:
    """The finely sampled plan's smallest distance beyond each object's clearance (negative: inside)."""
    traj = result.trajectory
    objects = scene.keep_out(result.shot.scene)
    p = traj.at_time(np.linspace(0, traj.duration, 10 * traj.stages + 1)).position
    return float((scene.signed_distance(p, objects, grown=False) - scene.clearances(objects)).min())


# -- item 2: the ground under an object ------------------------------------------------------------

LEVEL = [{"position": [0, -2, 2], "heading": 0}, {"position": [0, 2, 2], "heading": 0, "time": 2}]


@pytest.mark.parametrize("shape", [{"box": {"center": [0, 0, 2.5], "size": [1, 1, 1]}},
                                   {"cylinder": {"center": [0, 0, 2.5], "radius": 0.5, "height": 1}}])
@pytest.mark.parametrize("duration", [2, 5])
def test_an_object_whose_grown_bottom_is_the_ground_is_passed_on_a_side_that_is_there(shape, duration):
    # The keyframes are level with its bottom face: under it (2 m of clearance) is the ground itself.
    keyframes = [LEVEL[0], {**LEVEL[1], "time": duration}]
    result = _plan(_text(keyframes, [{"name": "o", **shape}]))
    assert _closest(result) >= -MEASURE
    assert result.trajectory.position[:, 2].min() >= -1e-3  # not under the ground


def test_the_issue_shot_plans_from_the_command_line(cwd):
    (cwd / "o.yaml").write_text(_text(LEVEL, [{"name": "o", "box": {"center": [0, 0, 2.5], "size": [1, 1, 1]}}]))
    result = run_cli("plan", "o.yaml")
    assert result.exit_code == 0, result.stderr
    assert "the only route passes through it" not in result.stderr


# -- item 3: a ceiling just above (or below) a wall's grown top ------------------------------------

ACROSS = [{"position": [0, -30, 10], "heading": 0}, {"position": [0, 30, 10], "heading": 0}]
WALL = [{"name": "wall", "box": {"center": [0, 0, 5], "size": [1000, 2, 10]}}]  # grown top 12 m


@pytest.mark.parametrize("ceiling", [11.99, 12, 12.001, 12.005, 12.0099, 12.01, 12.02])
def test_a_higher_ceiling_never_makes_a_wall_unplannable(ceiling):
    result = _plan(_text(ACROSS, WALL, limits={"max_altitude": ceiling}))
    assert _closest(result) >= -MEASURE
    assert result.trajectory.position[:, 2].max() <= ceiling + 1e-3
    over = np.abs(result.trajectory.position[:, 0]).max() < 1.0
    missed = [w for w in result.warnings if " missed by " in w]
    if over:
        assert ceiling >= 12.0 and not missed
    else:
        # Round the 1 km wall: the keyframes are missed, and the warning says it is for the wall.
        assert missed and all("held back by the keep-out 'wall' limit" in w for w in missed), missed
        assert all("passing over scene box 'wall' needs limits.max_altitude 12.01 m" in w for w in missed), missed


def test_a_fenced_wall_under_a_ceiling_too_low_is_exit_2_naming_the_ceiling_it_needs(cwd):
    fence = [[-100, -40], [100, -40], [100, 40], [-100, 40]]  # no way round
    for ceiling, code in ((11.99, 2), (12.005, 2), (12.01, 0)):
        (cwd / "wall.yaml").write_text(_text(ACROSS, WALL, limits={"max_altitude": ceiling, "fence": fence}))
        result = run_cli("plan", "wall.yaml")
        assert result.exit_code == code, result.stderr
        if code:
            assert "scene[0] (wall): no trajectory within the limits keeps the 2 m clearance" in result.stderr
            assert (f"passing over scene box 'wall' needs limits.max_altitude 12.01 m, 1 cm above its top and its "
                    f"2 m clearance, not {ceiling:g} m") in result.stderr


# -- item 4: fine time steps and their own verification --------------------------------------------


def _hop(dt: float, east: float) -> str:
    """A 2 s move east, level, the camera's angles constant."""
    return _text([{"position": [0, 0, 10], "heading": 0}, {"position": [east, 0, 10], "heading": 0, "time": 2}],
                 timing={"dt": dt})


@pytest.mark.parametrize("dt, east", [(0.005, 8), (0.0075, 5), (0.0075, 8), (0.01, 5)])
def test_a_fine_time_step_passes_its_own_verification(dt, east):
    from wyfiwyg_cli.optimiser.planfile import checked_plan_dict

    checked_plan_dict(_plan(_hop(dt, east)))  # (a planner fault, exit 1, before)


@pytest.mark.parametrize("dt, off", [(0.005, 0.3), (0.05, 0.001)])
def test_a_summary_jerk_off_by_more_than_the_rounding_explains_is_still_refused(tmp_path, dt, off):
    import json

    from wyfiwyg_cli.optimiser.plan_check import PlanDamage
    from wyfiwyg_cli.optimiser.planfile import load_plan, plan_to_dict

    data = plan_to_dict(_plan(_hop(dt, 8)))
    for figure in (None, "mean_angular_jerk_dps3", "mean_jerk_mps3"):
        path = tmp_path / f"{figure}.plan.json"
        edited = {**data, "summary": {**data["summary"]}}
        if figure is None:  # as written: it verifies
            path.write_text(json.dumps(edited))
            load_plan(path)
            continue
        edited["summary"][figure] += off
        path.write_text(json.dumps(edited))
        with pytest.raises(PlanDamage, match=rf"summary\.{figure}: .*, but the samples give"):
            load_plan(path)


# -- item 5: searches for a timing that none gives -------------------------------------------------

BESIDE = _text([{"position": [-10, 0, 10], "heading": 0}, {"position": [0, 0, 10], "heading": 0, "time": 4},
                {"position": [10, 0, 10], "heading": 0, "time": 8}],
               [{"name": "o", "box": {"center": [1.5, 0, 10], "size": [1, 1, 1]}}])  # 1 m from the middle one
FAR = _text([{"position": [0, 0, 20], "heading": 0}, {"position": [100, 0, 20], "heading": 0, "time": 2}])


@pytest.mark.parametrize("command", [["optimize-time", "--feasible"], ["plan", "--fit-timing"]])
def test_a_keyframe_no_timing_takes_out_of_a_clearance_is_exit_2_before_any_search(cwd, command):
    (cwd / "beside.yaml").write_text(BESIDE)
    result = run_cli(command[0], "beside.yaml", *command[1:])
    assert result.exit_code == 2, result.stderr
    assert ("beside.yaml: no timing reaches every keyframe: keyframes[1] (k2): 1.00 m from scene box 'o' "
            "(scene[0]), 1.00 m inside its 2 m clearance, which every plan keeps: more than the 0.5 m tolerance"
            ) in result.stderr
    assert sorted(p.name for p in cwd.iterdir() if p.suffix) == ["beside.yaml"]  # nothing written


def test_plan_does_not_suggest_fit_timing_for_a_keyframe_no_timing_reaches(cwd):
    (cwd / "beside.yaml").write_text(BESIDE)
    result = run_cli("plan", "beside.yaml")
    assert result.exit_code == 0, result.stderr
    (missed,) = [line for line in result.stderr.splitlines() if " missed by " in line]
    assert "held back by the keep-out 'o' limit" in missed and "--fit-timing" not in missed


@pytest.fixture
def slow_clock(monkeypatch):
    """Each look at the search's clock is 100 s later: the sixth plan of a search passes 10 min."""
    from wyfiwyg_cli.optimiser import budget

    ticks = iter(range(0, 10**6, 100))
    monkeypatch.setattr(budget, "_clock", lambda: float(next(ticks)))


@pytest.mark.parametrize("command, what", [(["optimize-time", "--feasible"], "fitting the timing of"),
                                           (["plan", "--fit-timing"], "fitting the timing of"),
                                           (["optimize-time"], "re-timing")])
def test_a_search_past_plans_time_budget_is_exit_2_saying_how_far_it_got(cwd, slow_clock, command, what):
    (cwd / "far.yaml").write_text(FAR if "re-timing" not in what else FAR.replace("time: 2", "time: 12"))
    result = run_cli(command[0], "far.yaml", *command[1:])
    assert result.exit_code == 2, result.stderr
    assert f"error: {what} far.yaml: 5 plans in 10 min; the next, planning far.yaml (" in result.stderr
    assert "would take it to more than 10 min" in result.stderr and "--force-large" in result.stderr
    assert sorted(p.name for p in cwd.iterdir() if p.suffix) == ["far.yaml"]  # nothing written


def test_a_search_whose_next_plan_passes_the_memory_budget_is_exit_2(cwd, monkeypatch):
    from wyfiwyg_cli.optimiser import budget

    # The 2 s shot's own plan (40 stages) fits; its segment grown to the 12 s it needs (240) does not.
    monkeypatch.setattr(budget, "REFUSE_BYTES", budget.plan_estimate("x", 100, 2).bytes)
    (cwd / "far.yaml").write_text(FAR)
    result = run_cli("optimize-time", "far.yaml", "--feasible")
    assert result.exit_code == 2, result.stderr
    assert "fitting the timing of far.yaml: 0 plans in 0 s; the next, planning far.yaml (" in result.stderr
    assert "more than 0.1 GB of memory" in result.stderr
    result = run_cli("optimize-time", "far.yaml", "--feasible", "--force-large")
    assert result.exit_code == 0, result.stderr


# -- item 6: far objects, and the memory estimate --------------------------------------------------

PATH = [{"position": [0, 0, 20], "heading": 0}, {"position": [150, 50, 25], "heading": 90, "time": 30},
        {"position": [300, 0, 20], "heading": 180, "time": 60}]


def _boxes(n: int, low: float, high: float, seed: int = 1) -> list[dict]:
    """n boxes 4 m wide, 20 m tall, between `low` and `high` m from the middle keyframe's east and north."""
    rng = np.random.default_rng(seed)
    where = zip(rng.uniform(0, 2 * np.pi, n).tolist(), rng.uniform(low, high, n).tolist(), strict=True)
    return [{"name": f"b{i}", "box": {"center": [round(150 + r * math.cos(a), 2), round(25 + r * math.sin(a), 2), 10],
                                      "size": [4, 4, 20]}} for i, (a, r) in enumerate(where)]


def test_objects_far_from_the_path_cost_nothing(monkeypatch):
    objects = _boxes(3000, 700, 2000)  # 500 m or more from the path
    free = _plan(_text(PATH))
    shot = load_shot("far.yaml", _text(PATH, objects))
    evaluated = []
    for kind, nearest in list(scene._NEAREST.items()):
        monkeypatch.setitem(scene._NEAREST, kind, lambda p, o, f=nearest: evaluated.append(p[..., 0].size) or f(p, o))
    result = plan_shot(shot)
    samples = 10 * result.trajectory.stages + 1
    assert sum(evaluated) < 0.01 * samples * len(objects)  # (all of them, at every sample, before)
    assert np.array_equal(result.trajectory.position, free.trajectory.position)
    monkeypatch.undo()
    # The summary's closest approach is still that of every object.
    d = scene.signed_distance(result.trajectory.position, shot.scene, grown=False) - 2.0
    assert result.summary["clearance_object"] == shot.scene[int(np.argmin(d.min(axis=0)))].name
    assert result.summary["min_clearance_m"] == pytest.approx(d.min() + 2.0, abs=0.5)


def test_a_plan_that_strays_towards_objects_left_out_is_planned_again_with_them():
    # Round the 1 km wall (a ceiling too low to pass over): 500 m from the keyframes, past a post
    # beside either end, which a plan between the keyframes could never reach.
    posts = [{"name": f"post{s}", "cylinder": {"center": [s * 502, -4, 10], "radius": 1, "height": 20}}
             for s in (1, -1)]
    result = _plan(_text(ACROSS, WALL + posts, limits={"max_altitude": 11.99}))
    assert np.abs(result.trajectory.position[:, 0]).max() > 450
    assert _closest(result) >= -MEASURE


def test_the_estimate_counts_the_objects_a_plan_can_reach(cwd, monkeypatch):
    from wyfiwyg_cli.optimiser import budget

    near = _boxes(200, 30, 90, seed=2)  # about the path: every stage near some
    alone = budget.shot_estimate(load_shot("alone.yaml", _text(PATH)))
    far = budget.shot_estimate(load_shot("far.yaml", _text(PATH, _boxes(3000, 700, 2000))))
    crowded = budget.shot_estimate(load_shot("near.yaml", _text(PATH, near)))
    assert far.bytes == alone.bytes and far.seconds == alone.seconds
    assert crowded.bytes > alone.bytes + 100e6 and crowded.seconds > alone.seconds + 1
    monkeypatch.setattr(budget, "REFUSE_BYTES", (alone.bytes + crowded.bytes) / 2)
    (cwd / "near.yaml").write_text(_text(PATH, near))
    result = run_cli("plan", "near.yaml")
    assert result.exit_code == 2, result.stderr
    assert "planning near.yaml (1200 stages, 3 keyframes, " in result.stderr
    assert "keep-out objects within reach): an expected" in result.stderr
    assert "fewer keep-out objects near the path" in result.stderr and not (cwd / "near.plan.json").exists()
