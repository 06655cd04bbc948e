"""Keep-out volumes in the optimiser (format version 2): the planned trajectory, sampled at 10 times the
stage rate (its exact ZOH evaluation, not the stages alone), never comes closer to a box or cylinder
than its clearance minus 5 cm; keyframes inside a clearance are pulled out with a warning, inside an
object they are exit 2; a shot whose only route is through an object is exit 2 naming it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from tests.conftest import BUNDLED, assert_within_bounds, run_cli
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.shotfile import scene
from wyfiwyg_cli.shotfile.load import load_shot

MEASURE = 0.05  # m inside a clearance the finely sampled plan may come (the measure)


def fine_distances(traj, objects) -> np.ndarray:
    """(M, K) distances to each object's surface at 10 samples per stage, both ends included."""
    t = np.linspace(0, traj.duration, 10 * traj.stages + 1)
    return scene.signed_distance(traj.at_time(t).position, objects, grown=False)


def assert_keeps_clear(result) -> None:
    objects = scene.keep_out(result.shot.scene)
    d = fine_distances(result.trajectory, objects)
    short = d - scene.clearances(objects) + MEASURE
    j = int(np.argmin(short.min(axis=0)))
    assert short.min() >= 0, f"{objects[j].name}: {d[:, j].min():.3f} m, clearance {objects[j].clearance:g} m"


def shot_text(keyframes, objects, head: str = "version: 2\n") -> str:
    return head + yaml.safe_dump({"keyframes": keyframes, "scene": objects}, sort_keys=False)


TWO_TOWERS = [{"name": "west", "cylinder": {"center": [-4, 0, 15], "radius": 2, "height": 30}},
              {"name": "east", "cylinder": {"center": [8, 0, 15], "radius": 2, "height": 30}}]
STRAIGHT = [{"position": [0, -30, 10], "heading": 0}, {"position": [0, 30, 10], "heading": 0}]


def test_a_path_through_a_tower_goes_round_it_and_the_summary_says_how_close():
    mast = [{"name": "mast", "cylinder": {"center": [0, 0, 20], "radius": 1.5, "height": 40}}]
    result = plan_shot(load_shot("mast.yaml", shot_text(STRAIGHT, mast)))
    assert_keeps_clear(result)
    assert_within_bounds(result.trajectory, result.shot)
    assert result.summary["clearance_object"] == "mast"
    assert result.summary["min_clearance_m"] == pytest.approx(2.0, abs=0.03)  # it leans on the clearance
    mid = result.trajectory.at_time(result.trajectory.duration / 2).position
    assert math.hypot(mid[0], mid[1]) >= 3.5 - MEASURE  # beside the mast, not over it (40 m up)
    assert [w for w in result.warnings if w.startswith("limit touched: keep-out 'mast'")]


def test_keep_out_false_and_version_1_leave_the_path_alone_and_say_so():
    mast = [{"name": "mast", "cylinder": {"center": [0, 0, 20], "radius": 1.5, "height": 40}, "keep_out": False}]
    free = plan_shot(load_shot("free.yaml", shot_text(STRAIGHT, mast)))
    assert np.abs(free.trajectory.position[:, 0]).max() < 1e-3  # straight through
    assert free.summary["min_clearance_m"] is None and free.summary["clearance_object"] is None
    (crossing,) = [w for w in free.warnings if "passes through" in w]
    assert crossing.startswith("the path passes through scene cylinder 'mast' between t = ")
    assert crossing.endswith("(keep_out: false)")
    box = [{"name": "block", "box": {"center": [0, 0, 6], "size": [4, 4, 12]}}]
    old = plan_shot(load_shot("old.yaml", shot_text(STRAIGHT, box, "version: 1\n")))
    (crossing,) = [w for w in old.warnings if "passes through" in w]
    assert "with `version: 2` the plan keeps 2 m clear of every box and cylinder" in crossing


def test_between_two_towers_with_a_shot_wide_clearance():
    text = shot_text(STRAIGHT, TWO_TOWERS, "version: 2\nlimits: {clearance: 3}\n")
    result = plan_shot(load_shot("gap.yaml", text))
    assert_keeps_clear(result)
    d = fine_distances(result.trajectory, scene.keep_out(result.shot.scene))
    assert d.min() >= 3 - MEASURE
    # The gap is 8 m, 2 m more than both clearances: through it, nudged east of the middle's west tower.
    mid = result.trajectory.at_time(result.trajectory.duration / 2).position
    assert -1 <= mid[0] <= 5 and mid[2] < 15


def test_a_keyframe_inside_a_clearance_is_pulled_out_with_a_warning_naming_both():
    kfs = [{"name": "close", "position": [0, -1.5, 5], "heading": 0}, {"position": [30, -10, 10], "heading": 90}]
    wall = [{"name": "wall", "box": {"center": [0, 0, 5], "size": [40, 1, 10]}}]
    result = plan_shot(load_shot("close.yaml", shot_text(kfs, wall)))
    assert_keeps_clear(result)
    (pulled,) = [w for w in result.warnings if "inside its" in w]
    assert pulled.startswith("keyframes[0] (close) is 1.00 m from scene box 'wall', inside its 2 m clearance: "
                             "the plan keeps the clearance and passes ")
    assert result.summary["max_position_error_m"] == pytest.approx(1.0, abs=0.05)


def test_a_keyframe_inside_an_object_is_exit_2_naming_it(cwd):
    kfs = [{"position": [0, 0, 5], "heading": 0}, {"position": [30, -10, 10], "heading": 90}]
    wall = [{"name": "wall", "box": {"center": [0, 0, 5], "size": [40, 1, 10]}}]
    (cwd / "in.yaml").write_text(shot_text(kfs, wall))
    for command in ("validate", "plan"):
        result = run_cli(command, "in.yaml")
        assert result.exit_code == 2
        assert "in.yaml:4:3: " in result.stderr  # (yaml.safe_dump writes the position on its own lines)
        assert "keyframes[0] (k1).position: keyframe is inside scene box 'wall' (0.5 m deep), a keep-out volume" \
            in result.stderr


def test_a_shot_whose_only_route_is_through_an_object_is_exit_2_naming_it(cwd):
    # Wider than the fence, and its top 2 m clearance above the ceiling.
    dam = [{"name": "dam", "box": {"center": [0, 0, 10], "size": [60, 4, 20]}}]
    (cwd / "dam.yaml").write_text(shot_text(
        STRAIGHT, dam, "version: 2\nlimits: {max_altitude: 21, fence: [[-20, -40], [20, -40], [20, 40], [-20, 40]]}\n"))
    result = run_cli("plan", "dam.yaml")
    assert result.exit_code == 2
    assert "dam.yaml: scene[0] (dam): no trajectory within the limits keeps the 2 m clearance of scene box " \
           "'dam'" in result.stderr
    assert "the only route passes through it" in result.stderr and "limits.max_altitude 21 m" in result.stderr
    assert not (cwd / "dam.plan.json").exists()
    # A ceiling high enough to climb over it: planned, over the top.
    (cwd / "over.yaml").write_text((cwd / "dam.yaml").read_text().replace("max_altitude: 21", "max_altitude: 40"))
    result = run_cli("plan", "over.yaml", "--json")
    assert result.exit_code == 0
    summary = json.loads(result.stdout)
    assert summary["clearance_object"] == "dam" and summary["min_clearance_m"] >= 2 - MEASURE


def test_the_json_summary_has_the_clearance_keys(cwd):
    (cwd / "gap.yaml").write_text(shot_text(STRAIGHT, TWO_TOWERS))
    result = run_cli("plan", "gap.yaml", "--json")
    summary = json.loads(result.stdout)
    assert summary["clearance_object"] in ("west", "east")
    assert summary["min_clearance_m"] >= 2 - MEASURE


@pytest.mark.parametrize("path", [p for p in BUNDLED if scene.keep_out(load_shot(p).scene)], ids=lambda p: p.stem)
def test_bundled_shots_with_scenes_plan_with_their_objects_kept_out(path):
    from tests.conftest import planned

    result = planned(path.stem)
    assert result.shot.version == 2
    assert_keeps_clear(result)
    assert result.summary["clearance_object"] in [o.name for o in scene.keep_out(result.shot.scene)]


@pytest.mark.parametrize("backend", ["osqp", "piqp"])
def test_either_solver_keeps_the_objects_out(backend):
    from tests.conftest import planned

    auto = planned("reveal")
    result = plan_shot(auto.shot, backend=backend)
    assert_keeps_clear(result)
    # Each round's planes follow the solution before it, so the two end at nearby, not equal, problems.
    assert result.summary["objective"] == pytest.approx(auto.summary["objective"], rel=0.05)


# --------------------------------------------------------------------------------------------------
# Random boxes and cylinders near random paths


@st.composite
def scenes_near_paths(draw):
    n = draw(st.integers(2, 3))
    coord = st.floats(-25, 25)
    kfs = [[draw(coord), draw(coord), draw(st.floats(4, 20))] for _ in range(n)]
    objects = []
    for j in range(draw(st.integers(1, 3))):
        seg = draw(st.integers(0, n - 2))
        s = draw(st.floats(0.2, 0.8))
        near = [float(a + s * (b - a)) for a, b in zip(kfs[seg], kfs[seg + 1], strict=True)]
        offset = [draw(st.floats(-4, 4)) for _ in range(2)]
        clearance = draw(st.sampled_from([0.5, 1.0, 2.0, 3.0]))
        if draw(st.booleans()):
            size = [draw(st.floats(1, 8)), draw(st.floats(1, 8)), draw(st.floats(2, 25))]
            body = {"center": [near[0] + offset[0], near[1] + offset[1], size[2] / 2], "size": size,
                    "heading": draw(st.floats(0, 90))}
            objects.append({"name": f"box{j}", "box": body, "clearance": clearance})
        else:
            height = draw(st.floats(2, 25))
            body = {"center": [near[0] + offset[0], near[1] + offset[1], height / 2],
                    "radius": draw(st.floats(0.3, 4)), "height": height}
            objects.append({"name": f"cylinder{j}", "cylinder": body, "clearance": clearance})
    keyframes = [{"position": p, "heading": draw(st.floats(0, 360))} for p in kfs]
    return shot_text(keyframes, objects, "version: 2\ntiming: {dt: 0.1}\n")


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(scenes_near_paths())
def test_random_objects_near_random_paths_keep_their_clearance_at_every_time(text):
    try:
        shot = load_shot("random.yaml", text)
    except InputError:  # a keyframe inside an object
        event("a keyframe inside an object")
        return
    result = plan_shot(shot)
    event("planned")
    assert_keeps_clear(result)
    assert_within_bounds(result.trajectory, result.shot)


def test_the_sheet_draws_the_grown_volumes_and_marks_the_closest_approach():
    from matplotlib.patches import Polygon

    from wyfiwyg_cli.preview import plots

    text = shot_text(STRAIGHT, [{"name": "mast", "cylinder": {"center": [0, 0, 20], "radius": 1.5, "height": 40}},
                                {"name": "sign", "box": {"center": [-20, 0, 2], "size": [4, 1, 4], "heading": 30},
                                 "keep_out": False}], "version: 2\nlimits: {clearance: 3}\n")
    result = plan_shot(load_shot("mast.yaml", text))
    fig = plots.shot_sheet([result])
    ax_map = fig.axes[0]
    dashed = [p for p in ax_map.patches if isinstance(p, Polygon) and p.get_linestyle() == "--"]
    (grown,) = dashed  # the mast's, not the sign's (previews only)
    radius = np.linalg.norm(grown.get_xy()[:-1], axis=1)
    assert radius.min() >= 4.5 - 1e-9 and radius.max() <= 4.5 / math.cos(math.pi / 32) + 1e-9
    (closest,) = [t.get_text() for t in ax_map.texts if t.get_text().startswith("closest")]
    assert closest.startswith(f"closest {result.summary['min_clearance_m']:.2f} m (mast, ")
