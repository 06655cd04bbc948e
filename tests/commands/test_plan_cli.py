"""The CLI contract of validate / plan / profiles / schema through typer's CliRunner: exit codes, the
exact FILE:LINE:COL and key path of every bad input the issue lists, output collisions and atomic
writes, several shots, the --json summary and the plan file, and plan files read back as SHOT|PLAN."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import SHOTS_DIR, run_cli
from wyfiwyg_cli.base.errors import InputError, SolverError

REVEAL = str(SHOTS_DIR / "reveal.yaml")
COAST = str(SHOTS_DIR / "uneven_coast.yaml")

SUMMARY_KEYS = {  # shared/spec/cli.md, "Summary of a plan"
    "name", "file", "duration_s", "dt_s", "stages", "keyframe_times_s", "max_position_error_m",
    "max_heading_error_deg", "max_pitch_error_deg", "mean_jerk_mps3", "mean_angular_jerk_dps3",
    "max_speed_mps", "max_force_use", "min_clearance_m", "clearance_object", "solve_time_s", "solver", "warnings",
}
SAMPLE_COLUMNS = {"t", "east", "north", "up", "v_east", "v_north", "v_up", "heading", "pitch", "body_heading",
                  "gimbal_yaw", "gimbal_pitch"}

GOOD = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [0, 10, 10], heading: 90}
"""
MISSED = """version: 1
vehicle: {max_horizontal_force: 60, max_horizontal_speed: 5}
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 0}
  - {name: far, position: [0, 60, 10], heading: 0, time: 6}
"""


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path.name


def _strict_json(text: str):
    def reject(token):
        raise ValueError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=reject)


# ------------------------------------------------------------------------------------------ bad inputs

_BODY = GOOD.split("\n", 1)[1]
BAD_INPUTS = {
    "non-number": (GOOD.replace("heading: 90", "heading: east"),
                   "bad.yaml:4:38: keyframes[1] (k2).heading: expected a number, found the text 'east'"),
    "position of two numbers": (
        GOOD.replace("[0, 10, 10]", "[0, 10]"),
        "bad.yaml:4:16: keyframes[1] (k2).position: expected [east, north, up] in metres (3 numbers), "
        "found a list of 2 numbers"),
    "times backwards": (
        "version: 1\nkeyframes:\n  - {position: [0, 0, 10], heading: 0}\n"
        "  - {position: [0, 10, 10], heading: 0, time: 5}\n"
        "  - {position: [0, 20, 10], heading: 0, time: 4}\n",
        "bad.yaml:5:47: keyframes[2] (k3).time: expected strictly increasing times, found 4"),
    "unknown keyframe key": (GOOD.replace("heading: 90}", "heading: 90, pitchh: 3}"),
                             "bad.yaml:4:42: keyframes[1] (k2).pitchh: unknown key 'pitchh' "
                             "(did you mean 'pitch'?)"),
    "unknown top key": ("version: 1\nlimit: {max_altitude: 50}\n" + _BODY,
                        "bad.yaml:2:1: limit: unknown key 'limit' (did you mean 'limits'?)"),
    "nan": (GOOD.replace("heading: 90", "heading: .nan"),
            "bad.yaml:4:38: keyframes[1] (k2).heading: expected a finite number, found nan"),
    "inf": (GOOD.replace("[0, 10, 10]", "[0, .inf, 10]"),
            "bad.yaml:4:20: keyframes[1] (k2).position[1]: expected a finite number, found inf"),
    "-inf": (GOOD.replace("heading: 0}", "heading: 0, hold: -.inf}"),
             "bad.yaml:3:46: keyframes[0] (k1).hold: expected a finite number, found -inf"),
    "wrong version": (GOOD.replace("version: 1", "version: 3"),
                      "bad.yaml:1:10: version: expected the integer 1 or 2 (the versions this tool reads), "
                      "found 3"),
    "unknown profile": ("version: 1\nvehicle: mavic\n" + _BODY,
                        "bad.yaml:2:10: vehicle: expected a profile name (default, bebop2, mavic3, "
                        "inspire3, sitl-copter, px4-sih) or a profile file (NAME.yaml), found 'mavic' "
                        "(did you mean 'mavic3'?)"),
    "negative mass": ("version: 1\nvehicle: {mass: -1}\n" + _BODY,
                      "bad.yaml:2:17: vehicle.mass: expected a number > 0, found -1"),
    "keyframe outside limits": (
        "version: 1\nlimits: {max_altitude: 50}\n" + _BODY.replace("[0, 10, 10]", "[0, 10, 60]"),
        "bad.yaml:5:16: keyframes[1] (k2).position: keyframe is above limits.max_altitude (60 > 50 m)"),
    "keyframe outside the fence": (
        "version: 1\nlimits: {fence: [[-5, -5], [5, -5], [5, 5], [-5, 5]]}\n" + _BODY,
        "bad.yaml:5:16: keyframes[1] (k2).position: keyframe is outside limits.fence"),
    "empty file": ("", "bad.yaml:1:1: the file is empty: expected a shot mapping with version and keyframes"),
    "only a comment": ("# nothing\n", "bad.yaml:1:1: the file is empty: expected a shot mapping"),
    "python tag": (
        GOOD.replace("heading: 90", "heading: !!python/object/apply:os.system ['echo pwned']"),
        "bad.yaml:4:38: invalid YAML: could not determine a constructor for the tag "
        "'tag:yaml.org,2002:python/object/apply:os.system' (YAML tags that build objects are not allowed)"),
    "duplicate top key": (GOOD + "version: 1\n", "bad.yaml:5:1: version: duplicate key (first at line 1)"),
    "invalid syntax": (GOOD.replace("[0, 10, 10]", "[0, 10, 10"),
                       "bad.yaml:4:39: invalid YAML: expected ',' or ']', but got '}'"),
    "bad indentation": ("version: 1\nkeyframes:\n  - {position: [0, 0, 10], heading: 0}\n - bad\n",
                        "bad.yaml:4:2: invalid YAML: expected <block end>, "
                        "but found '<block sequence start>'"),
    "one keyframe": ("version: 1\nkeyframes:\n  - {position: [0, 0, 10], heading: 0}\n",
                     "bad.yaml:3:3: keyframes: expected a list of at least 2 keyframes, found a list of 1"),
    "heading and look_at": (
        GOOD.replace("heading: 90", "heading: 90, look_at: [0, 0, 0]"),
        "bad.yaml:4:51: keyframes[1] (k2).look_at: expected either look_at or heading/pitch, found both"),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
@pytest.mark.parametrize("command", ["validate", "plan"])
def test_bad_input_names_file_line_column_and_key(cwd, case, command):
    text, expected = BAD_INPUTS[case]
    name = _write(cwd / "bad.yaml", text)
    result = run_cli(command, name)
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert f"error: {expected}" in lines, result.stderr
    assert all(line.startswith("error: ") for line in lines), lines
    assert result.stdout == ""
    assert not list(cwd.glob("*.plan.json"))


def test_every_problem_is_reported_not_just_the_first(cwd):
    text = "version: 1\nvehicle: {mass: -1, max_thrust: x}\nkeyframes:\n" \
           "  - {position: [0, 0], heading: 0}\n  - {position: [0, 10, 10], heading: 0, hold: -2}\n"
    result = run_cli("validate", _write(cwd / "bad.yaml", text))
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "error: bad.yaml:2:17: vehicle.mass: expected a number > 0, found -1",
        "error: bad.yaml:2:33: vehicle.max_thrust: expected a number, found the text 'x'",
        "error: bad.yaml:4:16: keyframes[0] (k1).position: expected [east, north, up] in metres (3 numbers), "
        "found a list of 2 numbers",
        "error: bad.yaml:5:47: keyframes[1] (k2).hold: expected a number >= 0, found -2",
    ]


def test_duplicate_keyframe_key_names_the_keyframe(cwd):
    name = _write(cwd / "bad.yaml", GOOD.replace("heading: 90", "heading: 90, heading: 80"))
    result = run_cli("validate", name)
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "error: bad.yaml:4:42: keyframes[1] (k2).heading: duplicate key (first at line 4)"]


def test_forbidden_character_names_its_line_and_column(cwd):
    name = _write(cwd / "bad.yaml", GOOD.replace("version: 1\n", "version: 1\nname: a\x00b\n"))
    result = run_cli("validate", name)
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith("error: bad.yaml:2:8: invalid YAML: ")


def test_deeply_nested_yaml_is_exit_2(cwd):
    name = _write(cwd / "deep.yaml", "version: 1\nkeyframes: " + "[" * 3000 + "]" * 3000 + "\n")
    result = run_cli("validate", name)
    assert result.exit_code == 2
    assert result.stderr.startswith("error: deep.yaml:")


def test_python_tag_is_never_executed(cwd):
    marker = cwd / "pwned"
    text = GOOD.replace("heading: 90", f"heading: !!python/object/apply:os.system ['touch {marker}']")
    assert run_cli("plan", _write(cwd / "bad.yaml", text)).exit_code == 2
    assert not marker.exists()


@pytest.mark.parametrize("command", ["validate", "plan"])
def test_missing_file(cwd, command):
    result = run_cli(command, "nope.yaml")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == ["error: nope.yaml: no such file"]


def test_undecodable_file(cwd):
    (cwd / "bin.yaml").write_bytes(b"version: 1\nname: \xff\xfe\n")
    result = run_cli("validate", "bin.yaml")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: bin.yaml:2:7: expected UTF-8 text, found the byte 0xff")


def test_min_thrust_above_hover_is_exit_2_naming_the_limits(cwd):
    name = _write(cwd / "thrust.yaml", "version: 1\nvehicle: {min_thrust: 20}\n" + _BODY)
    for command in ("validate", "plan"):  # validate runs plan's pre-checks: a valid shot is one plan takes
        result = run_cli(command, name)
        assert result.exit_code == 2
        assert result.stderr.splitlines() == [
            "error: thrust.yaml: limits leave no feasible trajectory: vehicle.min_thrust 20 N and "
            "vehicle.max_thrust 29.42 N do not include the hover thrust m g = 14.7 N needed to be at rest"]
    assert not (cwd / "thrust.plan.json").exists()


def test_an_absurdly_long_shot_is_exit_2_before_building_the_qp(cwd, monkeypatch):
    import wyfiwyg_cli.optimiser.planner as planner

    def refuse(shot, times=None, stages=None):
        raise AssertionError(f"a QP for a {shot.duration:.0f} s shot was built")

    monkeypatch.setattr(planner, "build_qp", refuse)
    name = _write(cwd / "far.yaml", GOOD.replace("[0, 10, 10]", "[90000.0, 0, 10]"))
    result = run_cli("plan", name, "--jobs", "1")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: far.yaml: keyframes: the shot lasts")


def test_limits_the_solver_finds_infeasible_are_exit_2_naming_them(cwd):
    # too weak to hover and never at rest: it must fall faster and faster, through the descent limit
    name = _write(cwd / "fall.yaml", "version: 1\nvehicle: {min_thrust: 0, max_thrust: 10}\n"
                  "timing: {start: free, end: free}\nkeyframes:\n"
                  "  - {position: [0, 0, 50], heading: 0, time: 0}\n"
                  "  - {position: [0, 0, 50], heading: 0, time: 20}\n")
    result = run_cli("plan", name)
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith("error: fall.yaml: the limits leave no feasible trajectory")
    assert "vehicle thrust 0..10 N" in line
    assert not (cwd / "fall.plan.json").exists()


# ------------------------------------------------------------------------------------------ exit codes


def test_exit_0_writes_the_default_plan_file(cwd):
    result = run_cli("plan", REVEAL)
    assert result.exit_code == 0, result.stderr
    assert (cwd / "reveal.plan.json").is_file()
    assert result.stderr.splitlines()[-1] == "wrote reveal.plan.json"  # as the user gave it: relative
    header = result.stdout.splitlines()[0].split()
    assert header[0] == "shot" and "stages" in header
    assert "church reveal" in result.stdout


def _fail_solvers(monkeypatch):
    from wyfiwyg_cli.optimiser import solver

    def boom(self, *args, **kwargs):
        raise SolverError("the QP solver failed: maximum iterations reached after 1000 iterations")

    monkeypatch.setattr(solver.Solver, "solve", boom)
    monkeypatch.setattr(solver.PiqpSolver, "solve", boom)


def test_exit_1_on_solver_failure_leaves_the_old_plan(cwd, monkeypatch):
    old = cwd / "out.plan.json"
    old.write_text('{"format": "wyfiwyg-plan", "good": true}\n')
    _fail_solvers(monkeypatch)
    result = run_cli("plan", REVEAL, "-o", "out.plan.json")
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        "error: the QP solver failed: maximum iterations reached after 1000 iterations"]
    assert old.read_text() == '{"format": "wyfiwyg-plan", "good": true}\n'
    assert sorted(p.name for p in cwd.iterdir()) == ["out.plan.json"]  # no temporary file left


def test_exit_2_when_the_out_dir_is_a_file(cwd):
    (cwd / "taken").write_text("a file, not a folder\n")
    result = run_cli("plan", COAST, "--out-dir", "taken")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == ["error: --out-dir taken: exists and is not a folder"]
    assert (cwd / "taken").read_text() == "a file, not a folder\n"


def test_exit_2_on_bad_input_leaves_the_old_plan(cwd):
    old = cwd / "bad.plan.json"
    old.write_text("precious\n")
    result = run_cli("plan", _write(cwd / "bad.yaml", GOOD.replace("90", "ninety")))
    assert result.exit_code == 2
    assert old.read_text() == "precious\n"
    assert sorted(p.name for p in cwd.iterdir()) == ["bad.plan.json", "bad.yaml"]


def test_exit_3_with_strict_when_a_keyframe_is_missed(cwd):
    name = _write(cwd / "fast.yaml", MISSED)
    relaxed = run_cli("plan", name)
    assert relaxed.exit_code == 0
    assert any("fast.yaml: warning: keyframes[1] (far) missed by" in line and "horizontal speed limit" in line
               for line in relaxed.stderr.splitlines())
    strict = run_cli("plan", name, "--strict")
    assert strict.exit_code == 3
    assert ("error: fast.yaml: --strict: keyframes[0] (k1), keyframes[1] (far) missed beyond the tolerance "
            "(0.5 m, 3 deg); plan written to fast.plan.json") in strict.stderr.splitlines()
    assert (cwd / "fast.plan.json").is_file()
    # a looser tolerance makes the same plan pass
    assert run_cli("plan", name, "--strict", "--tolerance-m", "30").exit_code == 0


def test_strict_passes_on_a_reachable_shot(cwd):
    assert run_cli("plan", COAST, "--strict").exit_code == 0


# ------------------------------------------------------------------------------------------ several shots


def test_out_with_several_shots_is_exit_2_before_solving(cwd, monkeypatch):
    import wyfiwyg_cli.optimiser.planner as planner

    calls = []
    monkeypatch.setattr(planner, "plan_shot", lambda *a, **k: calls.append(a))
    result = run_cli("plan", REVEAL, COAST, "-o", "x.plan.json")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "error: -o/--out names one file but 2 shots were given: use --out-dir DIR"]
    assert calls == [] and list(cwd.iterdir()) == []


def test_colliding_outputs_are_exit_2_before_solving(cwd, monkeypatch):
    import wyfiwyg_cli.optimiser.planner as planner

    for d in ("a", "b"):
        (cwd / d).mkdir()
        _write(cwd / d / "shot.yaml", GOOD)
    calls = []
    monkeypatch.setattr(planner, "plan_shot", lambda *a, **k: calls.append(a))
    result = run_cli("plan", "a/shot.yaml", "b/shot.yaml", "--out-dir", "out", "--jobs", "1")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "error: the plan of a/shot.yaml and the plan of b/shot.yaml would both be written to out/shot.plan.json: "
        "plan them into different --out-dir folders or rename one"]
    assert calls == [] and not (cwd / "out").exists()


def test_plan_never_overwrites_its_input(cwd):
    name = _write(cwd / "same.json", GOOD)
    result = run_cli("plan", name, "-o", name)
    assert result.exit_code == 2
    assert (cwd / name).read_text() == GOOD


def test_several_shots_one_failing_the_others_are_written(cwd):
    good = _write(cwd / "good.yaml", GOOD)
    bad = _write(cwd / "bad.yaml", GOOD.replace("version: 1", "version: 3"))
    fast = _write(cwd / "fast.yaml", MISSED)
    result = run_cli("plan", good, bad, fast, "--out-dir", "out", "--json", "--jobs", "1", "--strict")
    assert result.exit_code == 2  # worst of 0, 2, 3
    listing = _strict_json(result.stdout)
    assert [e.get("file") for e in listing] == ["good.yaml", "bad.yaml", "fast.yaml"]
    assert listing[1].pop("diagnostics")[0]["code"] == "unsupported-version"
    assert listing[1] == {"file": "bad.yaml", "exit_code": 2,
                          "error": "bad.yaml:1:10: version: expected the integer 1 or 2 (the versions this "
                                   "tool reads), found 3"}
    assert set(listing[0]) >= SUMMARY_KEYS and set(listing[2]) >= SUMMARY_KEYS
    assert sorted(p.name for p in (cwd / "out").iterdir()) == ["fast.plan.json", "good.plan.json"]
    assert run_cli("plan", good, fast, "--out-dir", "out", "--jobs", "1", "--strict").exit_code == 3


def test_several_shots_solver_failure_is_the_worst(cwd, monkeypatch):
    import wyfiwyg_cli.optimiser.planner as planner

    real = planner.plan_shot

    def flaky(shot, *args, **kwargs):
        if shot.name == "doomed":
            raise SolverError("the QP solver failed: solver ran out of luck")
        return real(shot, *args, **kwargs)

    monkeypatch.setattr(planner, "plan_shot", flaky)
    names = [_write(cwd / "good.yaml", GOOD), _write(cwd / "doomed.yaml", GOOD),
             _write(cwd / "bad.yaml", GOOD.replace("90", "[]")), _write(cwd / "fast.yaml", MISSED)]
    result = run_cli("plan", *names, "--out-dir", "out", "--jobs", "1", "--strict")
    assert result.exit_code == 1
    assert "error: the QP solver failed: solver ran out of luck" in result.stderr.splitlines()
    assert sorted(p.name for p in (cwd / "out").iterdir()) == ["fast.plan.json", "good.plan.json"]


def test_parallel_jobs_give_the_same_summaries_in_order(cwd):
    result = run_cli("plan", REVEAL, COAST, "--out-dir", "out", "--json", "--jobs", "2")
    assert result.exit_code == 0, result.stderr
    listing = _strict_json(result.stdout)
    assert [s["name"] for s in listing] == ["church reveal", "uneven coast"]
    assert [s["file"] for s in listing] == [REVEAL, COAST]


# ------------------------------------------------------------------------------------------ --json, plan file


@pytest.fixture(scope="module")
def reveal_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "reveal.plan.json"
    result = run_cli("plan", REVEAL, "-o", out, "--json")
    assert result.exit_code == 0, result.stderr
    return _strict_json(result.stdout), out


def test_json_summary_has_the_contract_keys(reveal_plan):
    summary, _ = reveal_plan
    assert isinstance(summary, dict)
    assert set(summary) >= SUMMARY_KEYS, SUMMARY_KEYS - set(summary)
    assert set(summary["solver"]) == {"name", "status", "iterations"}
    assert summary["name"] == "church reveal" and summary["file"] == REVEAL
    assert summary["duration_s"] == pytest.approx(20.0)
    assert summary["stages"] == 400 and summary["dt_s"] == pytest.approx(0.05)
    assert len(summary["keyframe_times_s"]) == 5 and summary["keyframe_times_s"][-1] == pytest.approx(20)
    # Over its wall the plan leans on the wall's clearance, climbing as fast as it may.
    assert all(w.startswith("limit touched: ") for w in summary["warnings"])
    assert [w for w in summary["warnings"] if w.startswith("limit touched: keep-out 'wall' at t = 2.")]
    assert summary["clearance_object"] == "wall" and summary["min_clearance_m"] == pytest.approx(2.0, abs=0.03)
    for key in SUMMARY_KEYS - {"name", "file", "keyframe_times_s", "solver", "warnings", "stages", "clearance_object"}:
        assert isinstance(summary[key], float) and summary[key] >= 0, key
    assert 0 < summary["max_force_use"] <= 1 + 1e-3


def test_plan_file_format(reveal_plan):
    summary, path = reveal_plan
    plan = _strict_json(path.read_text())
    parts = {"format", "version", "generator", "shot", "vehicle", "summary", "keyframes", "samples"}
    assert set(plan) >= parts
    assert plan["format"] == "wyfiwyg-plan" and plan["version"] == 1
    assert plan["generator"]["tool"] == "wyfiwyg" and "solver_settings" in plan["generator"]
    assert {k: v for k, v in plan["summary"].items() if k != "solve_time_s"} == \
        {k: v for k, v in summary.items() if k not in ("solve_time_s", "output", "diagnostics")}
    # the shot as parsed: times filled in, look_at resolved
    assert [k["time"] for k in plan["shot"]["keyframes"]] == pytest.approx(summary["keyframe_times_s"])
    assert all("look_at" not in k for k in plan["shot"]["keyframes"])
    assert plan["vehicle"]["name"] == "default" and plan["vehicle"]["mass"] == 1.5
    assert [k["name"] for k in plan["keyframes"]] == ["behind wall", "rising", "over the wall",
                                                     "hold on dome", "drift right"]
    for k in plan["keyframes"]:
        gap = np.linalg.norm(np.subtract(k["pose"]["position"], k["target"]["position"]))
        assert gap < 0.05 and abs(k["pose"]["heading"] - k["target"]["heading"]) < 0.5
    samples = plan["samples"]
    assert set(samples) >= SAMPLE_COLUMNS
    assert {len(v) for v in samples.values()} == {summary["stages"] + 1}
    assert np.allclose(np.diff(samples["t"]), summary["dt_s"])
    assert np.allclose(samples["heading"], np.add(samples["body_heading"], samples["gimbal_yaw"]))
    assert np.allclose(samples["pitch"], samples["gimbal_pitch"])
    speed = np.linalg.norm(np.column_stack([samples["v_east"], samples["v_north"], samples["v_up"]]), axis=1)
    assert speed.max() == pytest.approx(summary["max_speed_mps"], rel=1e-6)
    # degrees: the last keyframe's heading is -30 deg, reached through the short way from 0
    assert samples["heading"][-1] == pytest.approx(-30, abs=0.5)


def test_plan_file_read_back_is_the_same_trajectory(reveal_plan):
    from wyfiwyg_cli.optimiser.planfile import is_plan_file, load_shot_or_plan
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.shotfile.load import load_shot

    _, path = reveal_plan
    assert is_plan_file(path) and not is_plan_file(REVEAL)
    back = load_shot_or_plan(path)
    fresh = plan_shot(load_shot(REVEAL))
    assert back.shot.file == REVEAL and back.shot.name == "church reveal"
    assert back.shot.vehicle.name == "default"
    assert np.allclose(back.shot.times, fresh.shot.times)
    t = np.linspace(0, 20, 1501)
    a, b = back.trajectory.at_time(t), fresh.trajectory.at_time(t)
    assert np.abs(a.position - b.position).max() < 1e-6
    assert np.abs(a.heading_rad - b.heading_rad).max() < 1e-8
    assert np.abs(a.pitch_rad - b.pitch_rad).max() < 1e-8
    figure = "max_position_error_m"
    assert back.summary[figure] == pytest.approx(fresh.summary[figure], abs=1e-6)
    # and a shot path goes through the planner
    assert load_shot_or_plan(COAST).summary["name"] == "uneven coast"


def test_a_plan_file_of_another_version_is_exit_2(tmp_path, reveal_plan):
    from wyfiwyg_cli.optimiser.planfile import load_shot_or_plan

    _, path = reveal_plan
    plan = json.loads(path.read_text())
    plan["version"] = 2
    other = tmp_path / "v2.plan.json"
    other.write_text(json.dumps(plan))
    with pytest.raises(InputError) as info:
        load_shot_or_plan(other)
    assert info.value.exit_code == 2
    assert info.value.message == f"{other}: version: expected 1, found 2"


def _cut_column(plan):
    plan["samples"]["east"] = plan["samples"]["east"][:-5]


def _text_value(plan):
    plan["samples"]["east"][3] = "x"


def _samples_list(plan):
    plan["samples"] = []


def _one_sample(plan):
    plan["samples"] = {k: v[:1] for k, v in plan["samples"].items()}


def _summary_null(plan):
    plan["summary"] = None


def _no_samples(plan):
    del plan["samples"]


def _bad_shot(plan):
    plan["shot"]["keyframes"][1]["position"] = [0, 0]


@pytest.mark.parametrize("damage", [
    _no_samples, _bad_shot, _cut_column, _text_value, _samples_list, _one_sample, _summary_null,
])
def test_a_damaged_plan_file_is_an_input_error(tmp_path, reveal_plan, damage):
    from wyfiwyg_cli.optimiser.planfile import load_shot_or_plan

    _, path = reveal_plan
    plan = json.loads(path.read_text())
    damage(plan)
    bad = tmp_path / "damaged.plan.json"
    bad.write_text(json.dumps(plan))
    with pytest.raises(InputError) as info:
        load_shot_or_plan(bad)
    assert info.value.message.startswith(f"{bad}: ")


def test_summary_figures_are_recomputed_from_the_samples(reveal_plan):
    """mean_jerk_mps3 = (1/T) sum |(a[i+1] - a[i]) / dt| dt with a = F / m + g, from the written forces."""
    summary, path = reveal_plan
    s = json.loads(path.read_text())["samples"]
    force = np.column_stack([s["force_east"], s["force_north"], s["force_up"]])[:-1]
    acc = force / 1.5 + [0, 0, -9.80665]
    dt, T = summary["dt_s"], summary["duration_s"]
    jerk = np.linalg.norm(np.diff(acc, axis=0) / dt, axis=1).sum() * dt / T
    assert summary["mean_jerk_mps3"] == pytest.approx(jerk, rel=1e-6)
    veh = json.loads(path.read_text())["vehicle"]
    mid, half = (veh["max_thrust"] + veh["min_thrust"]) / 2, (veh["max_thrust"] - veh["min_thrust"]) / 2
    use = np.column_stack([np.linalg.norm(force[:, :2], axis=1) / veh["max_horizontal_force"],
                           np.abs(force[:, 2] - mid) / half,
                           np.abs(s["yaw_torque"][:-1]) / veh["max_yaw_torque"]])
    assert summary["max_force_use"] == pytest.approx(use.max(), rel=1e-6)
    ang = np.column_stack([s["heading"], s["pitch"]])
    ang_jerk = np.linalg.norm(np.diff(ang, n=3, axis=0) / dt**3, axis=1).sum() * dt / T
    assert summary["mean_angular_jerk_dps3"] == pytest.approx(ang_jerk, rel=1e-4)


# ------------------------------------------------------------------------------------------ other commands


def test_validate_good_shots(cwd):
    result = run_cli("validate", REVEAL, COAST)
    assert result.exit_code == 0
    assert result.stdout.splitlines()[0].startswith(f"{REVEAL}: ok: 'church reveal', 5 keyframes, 20.00 s")
    assert result.stderr.splitlines() == ["2 of 2 shots valid"]
    js = _strict_json(run_cli("validate", COAST, "--json").stdout)
    assert js["valid"] is True and js["keyframe_times_s"] == [0, 4, 8, 12, 16, 20]


def test_validate_mixed_exit_code_and_json(cwd):
    bad = _write(cwd / "bad.yaml", GOOD.replace("heading: 0", "heading: zero"))
    result = run_cli("validate", REVEAL, bad, "--json")
    assert result.exit_code == 2
    listing = _strict_json(result.stdout)
    assert [e["valid"] for e in listing] == [True, False]
    assert listing[1]["problems"] == ["bad.yaml:3:37: keyframes[0] (k1).heading: expected a number, "
                                      "found the text 'zero'"]


def test_profiles():
    from wyfiwyg_cli.shotfile.vehicle import PROFILES

    text = run_cli("profiles")
    assert text.exit_code == 0
    for name in PROFILES:
        assert any(line.startswith(f"{name}: ") for line in text.stdout.splitlines())
    js = _strict_json(run_cli("profiles", "--json").stdout)
    assert set(js) == set(PROFILES)
    assert js["mavic3"]["gimbal_yaw_range"] == [0, 0]
    assert js["default"]["mass"] == 1.5 and js["default"]["max_yaw_rate"] == pytest.approx(90)
    for name, p in PROFILES.items():
        assert js[name]["max_thrust"] == pytest.approx(p.max_thrust)


def test_schema_command():
    from wyfiwyg_cli.shotfile.schema import shot_schema

    result = run_cli("schema")
    assert result.exit_code == 0
    assert _strict_json(result.stdout) == shot_schema()


def test_help_lists_every_command():
    from wyfiwyg_cli.cli import COMMANDS

    result = run_cli("--help")
    assert result.exit_code == 0
    for name in COMMANDS:
        assert name in result.stdout


def test_vehicle_option_plans_for_another_profile(tmp_path):
    out = tmp_path / "reveal.plan.json"
    r = run_cli("plan", SHOTS_DIR / "reveal.yaml", "--vehicle", "sitl-copter", "-o", out, "--json")
    assert r.exit_code in (0, 3), r.stderr
    plan = json.loads(out.read_text())
    assert plan["vehicle"]["name"] == "sitl-copter"
    speed = np.hypot(plan["samples"]["v_east"], plan["samples"]["v_north"])
    assert speed.max() <= 10.0 * 1.001  # WPNAV_SPEED, not the default profile's 12 m/s
    r = run_cli("plan", SHOTS_DIR / "reveal.yaml", "--vehicle", "sitl", "-o", out)
    assert r.exit_code == 2 and "did you mean 'sitl-copter'" in r.stderr
    r = run_cli("fly", out, "--vehicle", "sitl-copter", "--dry-run")
    assert r.exit_code == 2 and "a plan file is planned already" in r.stderr
