"""The nearest feasible timing (optimize-time --feasible, plan --fit-timing): the timing found really
reaches every keyframe, is never farther from the asked one than a uniform stretch (strictly nearer
where one segment is too short), names what each segment needs and why; misses no time can fix are
exit 2; and the stop-to-stop bound that plan's warning quotes is enough."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import run_cli
from wyfiwyg_cli.optimiser.fit_timing import fit_timing, times_for
from wyfiwyg_cli.optimiser.planner import missed_keyframes, plan_shot
from wyfiwyg_cli.optimiser.reach import segment_bounds
from wyfiwyg_cli.shotfile.load import load_shot

# The impossible shot: 200 m in 5 s.
FAR = """version: 1
name: far
keyframes:
  # the start
  - {name: quay, position: [0, 0, 20], heading: 0, time: 0}
  - {name: lighthouse, position: [200, 0, 20], heading: 0, time: 5}  # 200 m away
"""
# Only b -> c (60 m in 4 s, over the 12 m/s limit) is too short.
ONE_SHORT = """version: 1
keyframes:
  - {name: a, position: [0, 0, 20], heading: 0, time: 0}
  - {name: b, position: [10, 0, 20], heading: 0, time: 4}
  - {name: c, position: [70, 0, 20], heading: 10, time: 8}
  - {name: d, position: [80, 0, 20], heading: 10, time: 12}
  - {name: e, position: [90, 0, 20], heading: 10, time: 16}
"""
TOLERANCE = (0.5, 3.0)


def _durations(shot):
    return np.diff(shot.times) - shot.holds[:-1]


def _reaches(shot, durations) -> bool:
    return not missed_keyframes(plan_shot(shot.with_times(times_for(shot, durations))), *TOLERANCE)


@pytest.fixture(scope="module")
def one_short():
    shot = load_shot("one.yaml", ONE_SHORT)
    return shot, fit_timing(shot)


@pytest.fixture(scope="module")
def far_cli(tmp_path_factory):
    folder = tmp_path_factory.mktemp("far")
    src = folder / "far.yaml"
    src.write_text(FAR)
    out = folder / "far.fit.yaml"
    result = run_cli("optimize-time", src, "--feasible", "-o", out, "--json")
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout), src, out


def test_the_asked_timing_misses_and_the_one_found_reaches(far_cli, one_short):
    report, _, out = far_cli
    assert report["before"]["max_position_error_m"] > 50
    again = plan_shot(load_shot(out))  # planned afresh from the written file
    assert not missed_keyframes(again, *TOLERANCE)
    assert again.summary["keyframe_times_s"] == report["keyframe_times_s"] == report["after"]["keyframe_times_s"]
    shot, result = one_short
    assert missed_keyframes(result.before, *TOLERANCE)
    assert not missed_keyframes(result.after, *TOLERANCE)  # the plan fit_timing made of the times it found


def test_only_the_short_segment_is_lengthened_and_strictly_nearer_than_any_uniform_stretch(one_short):
    shot, result = one_short
    d0, d = _durations(shot), _durations(result.shot)
    assert result.method == "per segment"
    assert d[1] > d0[1] and np.array_equal(np.delete(d, 1), np.delete(d0, 1)), d
    # every uniform stretch as near as the answer misses (more stretch is farther still)
    as_near = 1 + result.distance_s / np.linalg.norm(d0)
    assert not _reaches(shot, d0 * as_near)
    # and the answer is (nearly) the least time that segment needs
    shorter = d.copy()
    shorter[1] -= max(0.02, 0.01 * d[1])
    assert not _reaches(shot, shorter)
    rows = {(s.first, s.last): s for s in result.segments}
    assert rows["b", "c"].asked_s == 4 and rows["b", "c"].needed_s == pytest.approx(d[1])
    assert "horizontal speed" in rows["b", "c"].why
    assert rows["a", "b"].needed_s == rows["a", "b"].asked_s == 4 and rows["a", "b"].why == ""


def test_never_farther_than_the_uniform_stretch(far_cli):
    """One segment: the answer is the uniform stretch, and a stretch 1% nearer misses."""
    report, src, _ = far_cli
    shot = load_shot(src)
    d0 = _durations(shot)
    assert report["distance_s"] <= report["uniform_distance_s"] + 1e-9
    factor = 1 + report["distance_s"] / np.linalg.norm(d0)
    assert not _reaches(shot, d0 * (1 + 0.99 * (factor - 1)))


def test_the_written_shot_keeps_the_comments_and_changes_only_the_time(far_cli):
    report, src, out = far_cli
    original, written = src.read_text().splitlines(), out.read_text().splitlines()
    assert len(original) == len(written)
    changed = [(a, b) for a, b in zip(original, written, strict=True) if a != b]
    assert len(changed) == 1 and "lighthouse" in changed[0][1] and "# 200 m away" in changed[0][1]
    assert f"time: {report['keyframe_times_s'][1]:g}" in changed[0][1]
    assert (out.parent / "far.fit.plan.json").is_file()
    (segment,) = report["segments"]
    assert segment["from"] == "quay" and segment["to"] == "lighthouse" and segment["asked_s"] == 5
    assert segment["needed_s"] > 15 and "horizontal speed" in segment["why"]


def test_the_table_says_asked_needed_and_why(tmp_path):
    src = tmp_path / "one.yaml"
    src.write_text(ONE_SHORT)
    result = run_cli("optimize-time", src, "--feasible", "-o", tmp_path / "fit.yaml")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["segment", "asked", "s", "needed", "s", "why"]
    b_c = next(line for line in lines if line.startswith("b -> c"))
    assert b_c.split()[3] == "4.000" and float(b_c.split()[4]) > 4.5 and "horizontal speed" in b_c
    assert "1 of 4 segments lengthened (per segment)" in lines[-1]


def test_a_shot_that_reaches_everything_is_unchanged(tmp_path):
    src = tmp_path / "ok.yaml"
    src.write_text(ONE_SHORT.replace("[70, 0, 20]", "[30, 0, 20]").replace("[80, 0, 20]", "[40, 0, 20]")
                   .replace("[90, 0, 20]", "[50, 0, 20]"))
    out = tmp_path / "ok.fit.yaml"
    result = run_cli("optimize-time", src, "--feasible", "-o", out, "--json")
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["changed"] is False and report["method"] == "unchanged" and report["solves"] == 1
    assert out.read_text() == src.read_text()


def test_a_pitch_beyond_the_gimbal_is_exit_2_naming_keyframe_and_limit(tmp_path):
    src = tmp_path / "up.yaml"
    src.write_text(FAR.replace("heading: 0, time: 5", "heading: 0, pitch: 60, time: 5"))
    for args in (["optimize-time", src, "--feasible", "-o", tmp_path / "x.yaml"],
                 ["plan", src, "--fit-timing", "-o", tmp_path / "x.plan.json"]):
        result = run_cli(*args)
        assert result.exit_code == 2, result.stderr
        assert "keyframes[1] (lighthouse): pitch 60 deg is beyond the gimbal's range" in result.stderr
        assert "vehicle.gimbal_pitch_range -90..30 deg" in result.stderr
        assert "Traceback" not in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["up.yaml"]


def test_plan_fit_timing_plans_at_the_timing_found_and_leaves_the_file(tmp_path):
    src = tmp_path / "one.yaml"
    src.write_text(ONE_SHORT)
    result = run_cli("plan", src, "--fit-timing", "--strict", "-o", tmp_path / "one.plan.json", "--json")
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["keyframe_times_s"][1] == 4 and summary["keyframe_times_s"][2] > 8.5
    assert summary["max_position_error_m"] <= 0.5
    assert f"{src}: note: --fit-timing: b -> c 4.000 -> " in result.stderr
    assert src.read_text() == ONE_SHORT


def test_plan_fit_timing_and_optimize_time_together_are_exit_2(tmp_path):
    result = run_cli("plan", "x.yaml", "--fit-timing", "--optimize-time", "-o", tmp_path / "p.json")
    assert result.exit_code == 2 and "give one or the other" in result.stderr


def test_feasible_and_keep_duration_together_are_exit_2(tmp_path):
    result = run_cli("optimize-time", "x.yaml", "--feasible", "--keep-duration", "-o", tmp_path / "p.yaml")
    assert result.exit_code == 2 and "give one or the other" in result.stderr


@pytest.mark.parametrize("text", [FAR, ONE_SHORT])
def test_the_stop_to_stop_bound_reaches_the_missed_keyframes(text):
    """What plan's warning quotes: the segments beside a missed keyframe at their stop-to-stop bound
    reach it, the rest of the shot as asked."""
    shot = load_shot("s.yaml", text)
    missed = {m.index for m in missed_keyframes(plan_shot(shot), *TOLERANCE)}
    d = _durations(shot)
    for i, (bound, _) in enumerate(segment_bounds(shot)):
        if {i, i + 1} & missed:
            d[i] = max(d[i], bound)
    assert _reaches(shot, d)


def test_plans_warning_quotes_a_segment_time_that_reaches_and_the_command(monkeypatch):
    """From the bound alone: a plain plan stays one solve."""
    import re

    from wyfiwyg_cli.optimiser import planner

    calls = []
    real = planner.solve_checked
    monkeypatch.setattr(planner, "solve_checked", lambda *a, **k: calls.append(1) or real(*a, **k))
    shot = load_shot("far.yaml", FAR)
    result = plan_shot(shot)
    assert len(calls) == 1
    missed = [w for w in result.warnings if "missed by" in w]
    assert len(missed) == 2
    for w in missed:
        assert w.endswith("`wyfiwyg plan far.yaml --fit-timing` plans at the nearest timing that does"), w
    quoted = float(re.search(r"quay -> lighthouse in ([\d.]+) s \(asked 5\.0 s\) would reach it", missed[1])[1])
    assert quoted > 15
    assert _reaches(shot, np.array([quoted]))
