"""What the summaries and messages say is true and reads cleanly: speeds against their own limits,
each episode of a touched limit, angles wrapped and rounded, no -0.0, the gimbal the model has."""

from __future__ import annotations

import json
import re
from types import SimpleNamespace

import numpy as np

from tests.conftest import planned, run_cli

HOLD = """version: 1
vehicle: {max_horizontal_speed: 5}
keyframes:
  - {position: [0, 0, 10], heading: 90}
  - {position: [60, 0, 10], heading: 90, time: 14, hold: 3}
  - {position: [120, 0, 10], heading: 90, time: 31}
"""
EDGE = """version: 1
origin: {lat: 45, lon: 7, alt: 100}
limits: {fence: [[-50, -50], [50, -50], [50, 50], [-50, 50]]}
keyframes:
  - {position: [0, 0, 10], heading: -0.000004}
  - {position: [0, 30, 10], heading: 0}
  - {position: [0, 50, 10], heading: 359.9999}
"""


def test_speeds_stand_beside_their_own_limits():
    from wyfiwyg_cli.commands.plan import format_table

    s = planned("flythrough").summary
    limits = s["speed_limits_mps"]
    assert s["max_horizontal_speed_mps"] <= limits["horizontal"] * (1 + 1e-3)
    assert s["max_horizontal_speed_mps"] <= s["max_speed_mps"]
    assert 0 < s["max_ascent_speed_mps"] <= limits["ascent"] * (1 + 1e-3)
    assert 0 <= s["max_descent_speed_mps"] <= limits["descent"] * (1 + 1e-3)
    header, row = format_table([s]).splitlines()
    assert "v max" not in header and "h speed" in header
    assert f"{s['max_horizontal_speed_mps']:.1f}/{limits['horizontal']:g}" in row.split()


def test_a_limit_touched_twice_is_two_episodes(cwd):
    (cwd / "hold.yaml").write_text(HOLD, encoding="utf-8")
    r = run_cli("plan", "hold.yaml", "--json")
    touched = [w for w in json.loads(r.stdout)["warnings"] if w.startswith("limit touched: horizontal speed")]
    assert len(touched) == 1
    spans = [tuple(map(float, m)) for m in re.findall(r"(\d+\.\d+)-(\d+\.\d+)", touched[0])]
    assert len(spans) == 2, touched
    assert spans[0][1] < 14 and spans[1][0] > 17  # not while it holds


def test_episodes_split_at_gaps_of_more_than_a_stage():
    from wyfiwyg_cli.optimiser.planner import episodes

    t = np.r_[np.arange(0, 1.01, 0.05), np.arange(3, 3.21, 0.05), [5.0]]
    np.testing.assert_allclose(episodes(t, 0.05), [(0, 1), (3, 3.2), (5, 5)], atol=1e-9)


def test_mission_headings_are_wrapped_and_rounded(cwd):
    from wyfiwyg_cli.base.geo import wrap_deg_360

    assert float(wrap_deg_360(-1e-14)) == 0.0
    (cwd / "edge.yaml").write_text(EDGE, encoding="utf-8")
    assert run_cli("export", "edge.yaml", "--format", "qgc-plan", "-o", "edge.plan", "--accept-timing").exit_code == 0
    items = json.loads((cwd / "edge.plan").read_text())["mission"]["items"]
    headings = [it["params"][3] for it in items if it["command"] in (16, 22)]  # NAV_WAYPOINT, NAV_TAKEOFF
    headings += [it["params"][0] for it in items if it["command"] == 115]  # CONDITION_YAW
    assert headings and all(0 <= h < 360 and round(h, 3) == h for h in headings), headings


def test_a_path_on_the_fence_has_no_negative_room():
    from wyfiwyg_cli.mavlink.preflight import _fence
    from wyfiwyg_cli.shotfile.load import load_shot

    shot = load_shot("edge.yaml", EDGE)
    on_edge = SimpleNamespace(position=np.array([[0.0, 50.0 + 1e-4, 10.0]]), t=np.zeros(1))
    check = _fence(shot, on_edge)
    assert check.detail == "inside the fence with 0.0 m to spare"


def test_the_default_profile_has_the_gimbal_the_model_has():
    text = run_cli("profiles").stdout
    assert "3-axis" not in text and "2-axis (pitch, yaw) gimbal" in text


def test_a_keyframe_without_direction_is_told_that_pitch_is_optional(cwd):
    (cwd / "bare.yaml").write_text("version: 1\nkeyframes:\n  - {position: [0, 0, 10], heading: 0}\n"
                                   "  - {position: [10, 0, 10]}\n", encoding="utf-8")
    r = run_cli("validate", "bare.yaml")
    assert r.exit_code == 2
    assert ("error: bare.yaml:4:5: keyframes[1] (k2): expected a heading (pitch is optional, 0 by default) "
            "or a look_at point, found neither") in r.stderr.splitlines()


def test_validate_notes_a_heading_beyond_a_full_turn_and_accepts_it(cwd):
    (cwd / "turn.yaml").write_text("version: 1\nkeyframes:\n  - {position: [0, 0, 10], heading: 0}\n"
                                   "  - {position: [10, 0, 10], heading: 720}\n"
                                   "  - {position: [20, 0, 10], heading: -360}\n", encoding="utf-8")
    r = run_cli("validate", "turn.yaml")
    assert r.exit_code == 0
    assert r.stderr.splitlines() == [
        "turn.yaml:4:38: note: keyframes[1] (k2).heading: 720 is more than a full turn, read as 0 (modulo 360): "
        "a typo?"]
