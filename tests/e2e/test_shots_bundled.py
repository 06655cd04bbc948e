"""Every shot in shots/ is planned: no keyframe missed, reachable keyframes hit within 5 cm and 0.5 deg,
every limit kept on the written (forward-simulated) trajectory."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import BUNDLED, assert_within_bounds, keyframe_errors, planned

NAMES = [p.stem for p in BUNDLED]


def test_the_bundled_shots_are_there():
    assert len(NAMES) >= 8
    assert {"orbit", "reveal", "uneven_coast", "uneven_city", "valley"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_bundled_shot_plans_with_every_keyframe_hit(name):
    result = planned(name)
    assert not [w for w in result.warnings if "missed" in w], result.warnings
    pos, head, pitch = keyframe_errors(result.trajectory, result.shot)
    assert pos.max() <= 0.05, pos
    assert head.max() <= 0.5, head
    assert pitch.max() <= 0.5, pitch
    # the summary reports the same errors the trajectory has
    s = result.summary
    assert s["max_position_error_m"] == pytest.approx(pos.max(), abs=1e-9)
    assert s["max_heading_error_deg"] == pytest.approx(head.max(), abs=1e-7)
    assert s["max_pitch_error_deg"] == pytest.approx(pitch.max(), abs=1e-7)


@pytest.mark.parametrize("name", NAMES)
def test_bundled_shot_keeps_every_limit(name):
    result = planned(name)
    assert_within_bounds(result.trajectory, result.shot)


@pytest.mark.parametrize("name", NAMES)
def test_bundled_shot_discretisation_follows_the_contract(name):
    result = planned(name)
    s, traj, shot = result.summary, result.trajectory, result.shot
    T = shot.duration
    n = max(2, round(T / shot.timing.dt))
    assert s["stages"] == n == traj.stages
    assert s["duration_s"] == pytest.approx(T, abs=1e-9)
    assert s["dt_s"] == pytest.approx(T / n, rel=1e-12)
    assert np.allclose(np.diff(traj.t), T / n)
    assert s["keyframe_times_s"] == pytest.approx(list(shot.times))
    assert s["max_speed_mps"] == pytest.approx(float(traj.speed.max()))
