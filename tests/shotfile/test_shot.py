"""Shot loading: heading conventions (short way, exact half turn clockwise, turn: cw|ccw), look_at
geometry and nadir inheritance, the filling-in of missing times, and the shot's dict round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.conftest import BUNDLED
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.shotfile.load import load_shot, look_at_angles, parse_shot, unwrap_headings
from wyfiwyg_cli.shotfile.yamlmarks import Marks


def _shot(keyframes: str, head: str = "") -> str:
    return f"version: 1\n{head}keyframes:\n{keyframes}"


def _load(text: str, file: str = "s.yaml"):
    return load_shot(file, text)


def _headings_deg(text: str) -> list[float]:
    return [round(math.degrees(k.heading_rad), 9) for k in _load(text).keyframes]


# ------------------------------------------------------------------------------------------ headings


@pytest.mark.parametrize(("h0", "h1", "change"), [
    (350, 10, 20),  # the short way across north
    (10, 350, -20),
    (0, 180, 180),  # an exact half turn goes clockwise
    (90, 270, 180),
    (270, 90, 180),
    (-90, 90, 180),
    (0, 179, 179),
    (0, 181, -179),
    (720, 30, 30),  # any real number, read modulo 360
    (-30, 30, 60),
])
def test_heading_change_takes_the_short_way(h0, h1, change):
    text = _shot(f"  - {{position: [0, 0, 10], heading: {h0}}}\n"
                 f"  - {{position: [0, 10, 10], heading: {h1}}}\n")
    a, b = _headings_deg(text)
    assert 0 <= a < 360
    assert a == pytest.approx(h0 % 360)
    assert b - a == pytest.approx(change)


@pytest.mark.parametrize(("h0", "h1", "turn", "change"), [
    (0, 10, "ccw", -350),
    (10, 0, "cw", 350),
    (350, 10, "ccw", -340),
    (10, 350, "cw", 340),
    (0, 180, "ccw", -180),
    (0, 180, "cw", 180),
    (0, 90, "cw", 90),
])
def test_turn_forces_the_direction(h0, h1, turn, change):
    text = _shot(f"  - {{position: [0, 0, 10], heading: {h0}}}\n"
                 f"  - {{position: [0, 10, 10], heading: {h1}, turn: {turn}}}\n")
    a, b = _headings_deg(text)
    assert b - a == pytest.approx(change)


def test_headings_unwrap_along_a_whole_shot():
    """Four quarter turns clockwise make a full circle: the unwrapped heading keeps growing."""
    h = np.radians([0, 90, 180, 270, 0, 90])
    out = np.degrees(unwrap_headings(h, [None] * 6))
    assert out == pytest.approx([0, 90, 180, 270, 360, 450])


def test_orbit_look_at_headings_go_round_once():
    shot = load_shot(next(p for p in BUNDLED if p.stem == "orbit"))
    h = np.degrees([k.heading_rad for k in shot.keyframes])
    # from the south looking north (0), anticlockwise round the lighthouse, back south: -360
    assert h[0] == pytest.approx(0, abs=1e-9)
    assert np.all(np.diff(h) < 0)
    assert h[-1] == pytest.approx(-360, abs=0.1)
    pitch = np.degrees([k.pitch_rad for k in shot.keyframes])
    # 40 m out, 10 m above the target: atan(10 / 40)
    assert pitch[0] == pytest.approx(-math.degrees(math.atan2(10, 40)), abs=1e-9)


# ------------------------------------------------------------------------------------------ look_at


@pytest.mark.parametrize(("target", "heading", "pitch"), [
    ([10, 10, 0], 45, -math.degrees(math.atan2(10, math.hypot(10, 10)))),
    ([-10, 0, 10], 270, 0),
    ([0, -5, 15], 180, 45),
    ([3, 0, 6], 90, -math.degrees(math.atan2(4, 3))),
])
def test_look_at_gives_heading_and_pitch_of_the_geometry(target, heading, pitch):
    text = _shot(f"  - {{position: [0, 0, 10], look_at: {target}}}\n"
                 "  - {position: [0, 10, 10], heading: 0}\n")
    k = _load(text).keyframes[0]
    assert math.degrees(k.heading_rad) == pytest.approx(heading)
    assert math.degrees(k.pitch_rad) == pytest.approx(pitch)
    assert k.look_at.tolist() == target


def test_look_at_angles_function():
    h, p = look_at_angles(np.array([1.0, 1.0, 5.0]), np.array([1.0, 2.0, 5.0]))
    assert h == pytest.approx(0) and p == pytest.approx(0)
    assert look_at_angles(np.zeros(3), np.array([0.0, 0.0, -3.0])) == (None, pytest.approx(-math.pi / 2))


def test_nadir_look_at_inherits_the_previous_heading():
    text = _shot("  - {position: [0, 0, 10], heading: 40}\n"
                 "  - {position: [0, 10, 20], look_at: [0, 10, 0]}\n"
                 "  - {position: [0, 20, 20], heading: 100}\n")
    shot = _load(text)
    assert _headings_deg(text) == pytest.approx([40, 40, 100])
    assert math.degrees(shot.keyframes[1].pitch_rad) == pytest.approx(-90)


def test_nadir_look_at_first_keyframe_takes_the_next_heading():
    text = _shot("  - {position: [0, 0, 20], look_at: [0, 0, 0]}\n"
                 "  - {position: [0, 10, 20], look_at: [0.0001, 10, 0]}\n"  # within 0.5 deg of nadir too
                 "  - {position: [0, 20, 20], heading: 200}\n")
    assert _headings_deg(text) == pytest.approx([200, 200, 200])


def test_nadir_look_at_everywhere_gives_heading_zero():
    text = _shot("  - {position: [0, 0, 20], look_at: [0, 0, 0]}\n"
                 "  - {position: [5, 5, 30], look_at: [5, 5, 0]}\n")
    assert _headings_deg(text) == pytest.approx([0, 0])


def test_look_at_just_outside_the_nadir_tolerance_has_a_heading():
    # 1 deg from nadir, the target east of the camera: the heading is east
    d = 20 * math.tan(math.radians(1.0))
    text = _shot(f"  - {{position: [0, 0, 20], look_at: [{d}, 0, 0]}}\n"
                 "  - {position: [0, 10, 20], heading: 0}\n")
    assert _headings_deg(text)[0] == pytest.approx(90)


# ------------------------------------------------------------------------------------------ time filling


def test_cruise_pace_fills_missing_times():
    # default vehicle: cruise 4 m/s, 30 deg/s, a = half of g tan 30 = 2.83 m/s^2; minimum gap 0.2 s
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n"
                 # 8 m from rest: 2 s at 4 m/s, 0.71 s to speed up, 0.61 s to slow to the 0.28 m/s at
                 # which the next 1 cm leaves time to slow down to the corner after it
                 "  - {position: [0, 8, 10], heading: 0}\n"
                 "  - {position: [0, 8.01, 10], heading: 0}\n"  # 1 cm: the minimum gap
                 # a right angle on a 1 cm step (0.14 m/s), then 4 m: 1.8 s of travel, 3 s of turn
                 "  - {position: [4, 8.01, 10], heading: 90, pitch: -30}\n"
                 "  - {position: [4, 10.01, 10], heading: 90, pitch: 30}\n")  # 2 m to rest: 1.25 s, 2 s of tilt
    shot = _load(text)
    assert shot.times == pytest.approx([0, 3.3186, 3.5186, 6.5186, 8.5186], abs=1e-4)
    assert not any(k.time_given for k in shot.keyframes)


def test_cruise_pace_counts_the_forced_turn():
    # 10 -> 0 clockwise is a 350 deg turn: 350 / 30 deg/s
    text = _shot("  - {position: [0, 0, 10], heading: 10}\n"
                 "  - {position: [0, 1, 10], heading: 0, turn: cw}\n")
    assert _load(text).times == pytest.approx([0, 350 / 30])


def test_cruise_pace_uses_the_vehicle_profile():
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n  - {position: [0, 30, 10], heading: 0}\n",
                 head="vehicle: inspire3\n")
    # inspire3 cruises at 6 m/s: 5 s, and 6 / 3.43 m/s^2 (half of g tan 35) to speed up and slow down
    assert _load(text).times == pytest.approx([0, 5 + 6 / (0.5 * 9.80665 * math.tan(math.radians(35)))])


def test_untimed_keyframes_share_the_interval_between_timed_ones():
    # nominal 2 + 0.71 s (from rest) and 6 s between t=0 and t=16: the untimed keyframe gets 16 * 2.71/8.71 s
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n"
                 "  - {position: [0, 8, 10], heading: 0}\n"
                 "  - {position: [0, 32, 10], heading: 0, time: 16}\n"
                 "  - {position: [0, 40, 10], heading: 0}\n")  # after the last timed one: cruise pace
    shot = _load(text)
    assert shot.times == pytest.approx([0, 4.9737, 16, 18.7065], abs=1e-4)  # the last 8 m to rest: 2.71 s
    assert [k.time_given for k in shot.keyframes] == [False, False, True, False]


def test_shared_interval_keeps_the_minimum_gap():
    # 3 s for three segments of nominal 0.75, 5.3 and 5.3 s: the first would get 3 * 0.75 / 11.35 = 0.198 s
    text = _shot("  - {position: [0, 6, 10], heading: 0, time: 0}\n"
                 "  - {position: [0, 9, 10], heading: 0}\n"
                 "  - {position: [21, 12, 10], heading: 0}\n"
                 "  - {position: [0, 15, 10], heading: 0, time: 3}\n")
    shot = _load(text)
    assert np.all(np.diff(shot.times) >= shot.timing.min_gap - 1e-9), shot.times


def test_holds_add_to_times():
    text = _shot("  - {position: [0, 0, 10], heading: 0, hold: 1}\n"
                 "  - {position: [0, 8, 10], heading: 0, hold: 2.5}\n"
                 "  - {position: [0, 16, 10], heading: 0, hold: 0.5}\n")
    shot = _load(text)
    # 8 m between holds: 2 s at 4 m/s, 0.71 s to speed up, 0.71 s to stop
    assert shot.times == pytest.approx([0, 4.4130, 10.3259], abs=1e-4)
    assert shot.duration == pytest.approx(10.8259, abs=1e-4)  # the last hold counts too


def test_holds_are_taken_out_of_a_timed_interval():
    # 10 s between the anchors, 2 s of it a hold: the 8 s left are shared 3.41:7.41 (each from and to rest)
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n"
                 "  - {position: [0, 8, 10], heading: 0, hold: 2}\n"
                 "  - {position: [0, 32, 10], heading: 0, time: 10}\n")
    assert _load(text).times == pytest.approx([0, 2.5221, 10], abs=1e-4)


def test_explicit_times_are_kept():
    text = _shot("  - {position: [0, 0, 10], heading: 0, time: 0}\n"
                 "  - {position: [0, 100, 10], heading: 0, time: 1.5}\n"
                 "  - {position: [0, 100.1, 10], heading: 0, time: 30}\n")
    assert _load(text).times.tolist() == [0, 1.5, 30]


def _error(text: str, file: str = "s.yaml") -> list[str]:
    with pytest.raises(InputError) as info:
        load_shot(file, text)
    assert info.value.exit_code == 2
    return info.value.lines()


def test_times_closer_than_the_minimum_gap_are_an_error():
    text = _shot("  - {position: [0, 0, 10], heading: 0, time: 0}\n"
                 "  - {position: [0, 5, 10], heading: 0, time: 0.1}\n")
    (line,) = _error(text)
    assert line.startswith("s.yaml:4:46: keyframes[1] (k2).time: expected at least 0.2 s after "
                           "keyframes[0] (k1)")
    assert line.endswith("found 0.1")


def test_minimum_gap_grows_with_dt():
    # dt 0.1: the gap is 3 dt = 0.3 s, so 0.25 s is too close
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n"
                 "  - {position: [0, 5, 10], heading: 0, time: 0.25}\n", head="timing: {dt: 0.1}\n")
    (line,) = _error(text)
    assert "keyframes[1] (k2).time" in line and "minimum gap 0.3 s" in line


def test_untimed_keyframes_that_cannot_fit_between_anchors_are_an_error():
    # three segments need 3 x 0.2 s, only 0.5 s given
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n"
                 "  - {position: [0, 1, 10], heading: 0}\n"
                 "  - {position: [0, 2, 10], heading: 0}\n"
                 "  - {name: last, position: [0, 3, 10], heading: 0, time: 0.5}\n")
    (line,) = _error(text)
    assert line.startswith("s.yaml:6:58: keyframes[3] (last).time: expected at least 0.6 s after "
                           "keyframes[0] (k1)")


def test_first_keyframe_must_be_at_zero():
    text = _shot("  - {position: [0, 0, 10], heading: 0, time: 1}\n"
                 "  - {position: [0, 5, 10], heading: 0, time: 3}\n")
    (line,) = _error(text)
    assert line == ("s.yaml:3:46: keyframes[0] (k1).time: expected 0 (the first keyframe is the start), "
                    "found 1")


def test_times_that_go_backwards_are_an_error():
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n"
                 "  - {position: [0, 5, 10], heading: 0, time: 5}\n"
                 "  - {position: [0, 9, 10], heading: 0, time: 3}\n")
    (line,) = _error(text)
    assert line == "s.yaml:5:46: keyframes[2] (k3).time: expected strictly increasing times, found 3"


# ------------------------------------------------------------------------------------------ round trip


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_to_dict_is_a_valid_shot_that_parses_to_the_same_shot(path):
    shot = load_shot(path)
    again = parse_shot(shot.to_dict(), Marks(file=str(path)))
    assert again.name == shot.name
    assert again.vehicle.to_file_dict() == shot.vehicle.to_file_dict()
    assert again.limits.min_altitude == shot.limits.min_altitude
    assert again.limits.max_altitude == shot.limits.max_altitude
    assert again.limits.max_distance == shot.limits.max_distance
    assert (again.limits.fence is None) == (shot.limits.fence is None)
    if shot.limits.fence is not None:
        assert np.allclose(again.limits.fence, shot.limits.fence)
    assert again.timing == shot.timing and again.weights == shot.weights and again.camera == shot.camera
    assert again.origin == shot.origin
    assert np.allclose(again.times, shot.times)
    for a, b in zip(again.keyframes, shot.keyframes, strict=True):
        assert a.name == b.name
        assert np.allclose(a.position, b.position)
        assert a.heading_rad == pytest.approx(b.heading_rad, abs=1e-12)
        assert a.pitch_rad == pytest.approx(b.pitch_rad, abs=1e-12)
        assert (a.hold, a.weight) == (b.hold, b.weight)
    assert [o.kind for o in again.scene] == [o.kind for o in shot.scene]


def test_defaults():
    shot = _load(_shot("  - {position: [0, 0, 10], heading: 0}\n  - {position: [0, 5, 10], heading: 0}\n"))
    assert shot.name == "s"  # the file's stem
    assert shot.vehicle.name == "default"
    assert (shot.limits.min_altitude, shot.limits.max_altitude) == (0, 120)
    assert shot.limits.fence is None and shot.limits.max_distance is None
    assert (shot.timing.dt, shot.timing.start, shot.timing.end) == (0.05, "rest", "rest")
    assert [k.name for k in shot.keyframes] == ["k1", "k2"]
    assert shot.keyframes[1].pitch_rad == 0 and shot.keyframes[1].hold == 0 and shot.keyframes[1].weight == 1
    assert shot.origin is None


def test_clockwise_fence_is_accepted_and_stored_counter_clockwise():
    text = _shot("  - {position: [0, 0, 10], heading: 0}\n  - {position: [0, 5, 10], heading: 0}\n",
                 head="limits: {fence: [[-10, -10], [-10, 10], [10, 10], [10, -10]]}\n")
    fence = _load(text).limits.fence
    x, y = fence[:, 0], fence[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0


@pytest.mark.parametrize("fence", ["[[-60, -40], [60, -40], [60, 5], [-60, 5], [-60, -40]]",
                                   "[[-60, -40], [60, -40], [60, -40], [60, 5], [-60, 5]]"])
def test_fence_with_a_repeated_point_is_the_polygon_or_an_error(fence):
    import warnings

    text = _shot("  - {position: [0, 0, 10], heading: 0}\n  - {position: [0, -10, 10], heading: 90}\n",
                 head=f"limits: {{fence: {fence}}}\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            shot = _load(text)
        except InputError as exc:
            assert "limits.fence" in exc.message
            return
        g, h = shot.limits.halfplanes()
    assert np.all(np.isfinite(g)) and np.all(np.isfinite(h))


def test_exponent_numbers_are_numbers():
    text = _shot("  - {position: [0, 0, 1e1], heading: 0}\n  - {position: [0, 10, 10], heading: 1e2}\n")
    shot = _load(text)
    assert shot.keyframes[0].position[2] == 10
    assert math.degrees(shot.keyframes[1].heading_rad) == pytest.approx(100)


def test_nested_aliases_are_not_expanded_while_marking_positions():
    from wyfiwyg_cli.shotfile.yamlmarks import load_yaml

    lines = ["version: 1", "a0: &a0 [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 4)]
    text = "\n".join(lines) + "\nkeyframes: *a3\n"
    try:
        _, marks = load_yaml(text, "laughs.yaml")
    except InputError as exc:  # refusing aliases is a fine answer too
        assert exc.message.startswith("laughs.yaml:")
        return
    # a few dozen nodes in the file; expanded, the aliases make 23,457 paths
    assert len(marks.values) < 1000
