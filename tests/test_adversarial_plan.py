"""Valid shots that a hostile or careless user writes and the planner once got wrong (issue 21, items 2
to 6): a false "no route" where the ground is under an object, a ceiling whose centimetre decided
between a plan and none, fine time steps failing their own verification, searches for a timing that
none can give running for ever, and far objects costing what near ones do."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tests.conftest import run_cli
from wyfiwyg_cli import scene
from wyfiwyg_cli.planner import plan_shot
from wyfiwyg_cli.shot import load_shot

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
