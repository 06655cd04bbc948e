"""validate (and plan) report every problem of a shot file at once, in file order: a failed key hides
no other key's checks, and a check that needs a value that failed is left out rather than guessed."""

from __future__ import annotations

import json

import pytest

from tests.conftest import run_cli


def _problems(cwd, text: str, *args: str) -> list[str]:
    (cwd / "bad.yaml").write_text(text, encoding="utf-8")
    result = run_cli(*args, "bad.yaml")
    assert result.exit_code == 2, result.output
    return [line.removeprefix("error: ") for line in result.stderr.splitlines()]


def _lines(problems: list[str]) -> list[int]:
    return [int(p.split(":")[1]) for p in problems]


BAD_PITCH_AND_FIRST_TIME = """version: 1
keyframes:
  - position: [0, 0, 10]
    heading: 0
    pitch: -100
    time: 5
  - {position: [10, 0, 10], heading: 90}
"""


def test_a_bad_pitch_does_not_hide_the_first_keyframes_time(cwd):
    assert _problems(cwd, BAD_PITCH_AND_FIRST_TIME, "validate") == [
        "bad.yaml:5:12: keyframes[0] (k1).pitch: expected a number >= -90, found -100",
        "bad.yaml:6:11: keyframes[0] (k1).time: expected 0 (the first keyframe is the start), found 5",
    ]


def test_look_at_with_heading_does_not_hide_the_keyframes_bad_pitch(cwd):
    text = """version: 1
keyframes:
  - position: [0, 0, 10]
    look_at: [5, 5, 0]
    heading: 30
    pitch: -100
  - {position: [10, 0, 10], heading: 90}
"""
    assert _problems(cwd, text, "validate") == [
        "bad.yaml:4:14: keyframes[0] (k1).look_at: expected either look_at or heading/pitch, found both",
        "bad.yaml:6:12: keyframes[0] (k1).pitch: expected a number >= -90, found -100",
    ]


# Found in the order weights (line 9), keyframes[1].heading_rad (6), the first keyframe's time (4).
FOUND_9_6_4 = """version: 1
keyframes:
  - heading: 0
    time: 3
    position: [0, 0, 10]
  - heading: north
    position: [10, 0, 10]
weights:
  smoothness: 0
"""


@pytest.mark.parametrize("command", ["validate", "plan"])
def test_problems_are_listed_in_file_order(cwd, command):
    problems = _problems(cwd, FOUND_9_6_4, command)
    assert _lines(problems) == [4, 6, 9]
    assert problems[1] == "bad.yaml:6:14: keyframes[1] (k2).heading: expected a number, found the text 'north'"


def test_json_lists_the_problems_in_file_order(cwd):
    (cwd / "bad.yaml").write_text(FOUND_9_6_4, encoding="utf-8")
    result = run_cli("validate", "--json", "bad.yaml")
    assert result.exit_code == 2
    report = json.loads(result.stdout)
    assert _lines(report["problems"]) == [4, 6, 9]
    assert report["problems"] == [line.removeprefix("error: ") for line in result.stderr.splitlines()]


def test_problems_on_one_line_are_in_column_order(cwd):
    text = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 2, pitch: 95}
  - {position: [10, 0, 10], heading: 90}
"""
    problems = _problems(cwd, text, "validate")
    assert [p.split(": ")[1] for p in problems] == ["keyframes[0] (k1).time", "keyframes[0] (k1).pitch"]


def test_a_duplicate_key_hides_nothing_else(cwd):
    text = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0, pitch: 95}
  - {position: [10, 0, 10], heading: 90}
name: a
name: b
"""
    assert _problems(cwd, text, "validate") == [
        "bad.yaml:3:47: keyframes[0] (k1).pitch: expected a number <= 90, found 95",
        "bad.yaml:6:1: name: duplicate key (first at line 5)",
    ]


def test_one_bad_limit_hides_no_other_limit_and_no_keyframe_outside_the_limits(cwd):
    text = """version: 1
limits: {min_altitude: 50, max_altitude: 10, max_distance: -1, fence: [[0, 0]]}
keyframes:
  - {position: [0, 0, 10], heading: 0, pitch: 95}
  - {position: [10, 0, 10], heading: 90}
"""
    keys = [p.split(": ")[1] for p in _problems(cwd, text, "validate")]
    assert keys == ["limits", "limits.max_distance", "limits.fence", "keyframes[0] (k1).pitch"]
    # The limits that parsed still bound the keyframes, beside another keyframe's problem.
    text = text.replace("min_altitude: 50, max_altitude: 10, max_distance: -1, fence: [[0, 0]]", "max_altitude: 5")
    keys = [p.split(": ")[1] for p in _problems(cwd, text, "validate")]
    assert keys == ["keyframes[0] (k1).position", "keyframes[0] (k1).pitch", "keyframes[1] (k2).position"]


def test_camera_is_checked_when_the_vehicle_is_not_valid(cwd):
    text = """version: 1
vehicle: {mass: -1}
camera: {hfov: 200}
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [10, 0, 10], heading: 90}
"""
    keys = [p.split(": ")[1] for p in _problems(cwd, text, "validate")]
    assert keys == ["vehicle.mass", "camera.hfov"]


def test_a_keyframe_without_position_still_has_its_other_keys_checked(cwd):
    text = """version: 1
keyframes:
  - {heading: 0, hold: -1}
  - {position: [10, 0, 10], heading: 90}
"""
    keys = [p.split(": ")[1] for p in _problems(cwd, text, "validate")]
    assert keys == ["keyframes[0] (k1)", "keyframes[0] (k1).hold"]


@pytest.mark.parametrize("bad", ["timing: {dt: 7}", "keyframes_0_hold"])
def test_time_gaps_that_need_a_failed_value_are_not_checked(cwd, bad):
    text = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [10, 0, 10], heading: 90, time: 0.01}
"""
    if bad == "keyframes_0_hold":
        text = text.replace("heading: 0}", "heading: 0, hold: x}")
    else:
        text += bad + "\n"
    problems = _problems(cwd, text, "validate")
    assert len(problems) == 1 and "time" not in problems[0].split(": ")[1]
    # With the value valid, the gap is a problem.
    ok = text.replace("hold: x", "hold: 0").replace("dt: 7", "dt: 0.05")
    assert [p.split(": ")[1] for p in _problems(cwd, ok, "validate")] == ["keyframes[1] (k2).time"]


def test_a_failed_time_still_leaves_the_time_needed_over_both_intervals(cwd):
    text = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [5, 0, 10], heading: 0, time: soon}
  - {position: [10, 0, 10], heading: 90, time: 0.3}
"""
    assert [p.split(": ", 2)[1:] for p in _problems(cwd, text, "validate")] == [
        ["keyframes[1] (k2).time", "expected a number, found the text 'soon'"],
        ["keyframes[2] (k3).time", "expected at least 0.4 s after keyframes[0] (k1) at 0 s (minimum gap 0.2 s "
         "per segment, holds 0 s), found 0.3"],
    ]
