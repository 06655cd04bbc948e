"""A plan file is verified before anything flies or is exported from it: every edit of its samples,
summary or shot is exit 2 naming the sample (row and time) and the quantity; unedited plans of every
bundled shot, of --optimize-time and of an imported flight verify."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests import recording_files as rf
from tests.conftest import BUNDLED, planned, run_cli
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.optimiser import metrics, model, plan_check
from wyfiwyg_cli.optimiser.plan_check import UNITS, PlanDamage
from wyfiwyg_cli.optimiser.planfile import checked_plan_dict, load_plan
from wyfiwyg_cli.optimiser.trajectory import Trajectory
from wyfiwyg_cli.shotfile.load import parse_shot
from wyfiwyg_cli.shotfile.yamlmarks import Marks

HOP = """version: 1
name: short hop
origin: {lat: 47.3977, lon: 8.5456, alt: 488}
keyframes:
  - {name: start, position: [0, 0, 10], heading: 0, pitch: -10, time: 0}
  - {name: end, position: [6, 4, 12], heading: 30, pitch: -20, time: 5}
"""


@pytest.fixture(scope="module")
def hop(tmp_path_factory) -> tuple[dict, object]:
    """The plan file of a 5 s shot (100 stages, 101 rows) and the folder to write edits in."""
    d = tmp_path_factory.mktemp("hop")
    (d / "hop.yaml").write_text(HOP)
    r = run_cli("plan", d / "hop.yaml", "-o", d / "hop.plan.json")
    assert r.exit_code == 0, r.stderr
    return json.loads((d / "hop.plan.json").read_text()), d


def _write(d, data, name="edited.plan.json", allow_nan=True):
    path = d / name
    path.write_text(json.dumps(data, allow_nan=allow_nan))
    return path


def _edited(hop, edit):
    data, d = hop
    data = json.loads(json.dumps(data))
    edit(data)
    return _write(d, data)


# ---------------------------------------------------------------------------------------- unedited


@pytest.mark.parametrize("name", [p.stem for p in BUNDLED])
def test_every_bundled_plan_verifies_and_re_plans(name, tmp_path, monkeypatch):
    # hillside's 2 900 stages are beyond what a load re-plans; the comparison is what is tested here
    monkeypatch.setattr(plan_check, "REPLAN_MAX_STAGES", 4000)
    path = tmp_path / f"{name}.plan.json"
    path.write_text(json.dumps(checked_plan_dict(planned(name))))
    back = load_plan(path)
    assert back.notes == []  # re-planned and compared
    assert np.allclose(back.trajectory.position, planned(name).trajectory.position, atol=1e-8)


def test_plans_of_optimize_time_verify(tmp_path):
    """Both ways of re-timing write the plan of the re-timed shot, which the file carries."""
    (tmp_path / "hop.yaml").write_text(HOP.replace("  - {name: end", "  - {name: mid, position: [1, 3, 11], "
                                                   "heading: 10, pitch: -10}\n  - {name: end"))
    r = run_cli("plan", tmp_path / "hop.yaml", "--optimize-time", "-o", tmp_path / "o.plan.json")
    assert r.exit_code == 0, r.stderr
    r = run_cli("optimize-time", tmp_path / "hop.yaml", "-o", tmp_path / "re.yaml")
    assert r.exit_code == 0, r.stderr
    for plan in (tmp_path / "o.plan.json", tmp_path / "re.plan.json"):
        assert load_plan(plan).notes == []
        r = run_cli("export", plan, "-f", "csv", "-o", tmp_path / "o.csv")
        assert r.exit_code == 0, r.stderr


def test_a_plan_for_another_vehicle_verifies(tmp_path):
    """--vehicle replaces the shot's profile: the plan carries the profile it was planned for."""
    (tmp_path / "hop.yaml").write_text(HOP)
    r = run_cli("plan", tmp_path / "hop.yaml", "--vehicle", "mavic3", "-o", tmp_path / "m.plan.json")
    assert r.exit_code == 0, r.stderr
    back = load_plan(tmp_path / "m.plan.json")
    assert back.shot.vehicle.name == "mavic3" and back.notes == []


def test_a_plan_of_an_imported_flight_verifies(tmp_path):
    t = np.arange(0.0, 12.0, 0.1)
    pos = np.column_stack([2.0 * t, 5.0 + 0.5 * t, 10.0 + 0.2 * t])
    h = np.full_like(t, math.radians(60.0))
    log = rf.write_csv(tmp_path / "flown.csv", rf.Poses(t, pos, h, np.full_like(t, math.radians(-15.0)), h))
    assert run_cli("import-flight", log, "-o", tmp_path / "flown.yaml").exit_code == 0
    r = run_cli("plan", tmp_path / "flown.yaml", "-o", tmp_path / "flown.plan.json")
    assert r.exit_code == 0, r.stderr
    assert load_plan(tmp_path / "flown.plan.json").notes == []


def test_a_long_plan_is_not_re_planned_and_says_why(hop, monkeypatch):
    import wyfiwyg_cli.optimiser.plan_check as plan_check

    monkeypatch.setattr(plan_check, "REPLAN_MAX_STAGES", 50)
    data, d = hop
    notes = load_plan(d / "hop.plan.json").notes
    assert notes == ["100 stages, more than the 50 re-planned at every load (seconds of solving): not "
                     "re-planned to compare; checked against its dynamics and limits"]
    r = run_cli("export", d / "hop.plan.json", "-f", "csv", "-o", d / "hop.csv")
    assert r.exit_code == 0 and f"{d / 'hop.plan.json'}: note: 100 stages" in r.stderr


def test_a_plan_written_before_keys_were_added_verifies(hop):
    """An earlier version's plan lacks the vehicle keys and summary figures added since (drag, jerk
    bounds, the speeds per direction): what it lacks is taken at its default, what it has is checked."""
    data, d = hop
    data = json.loads(json.dumps(data))
    data["vehicle"].pop("drag")
    for key in ("max_horizontal_speed_mps", "speed_limits_mps"):
        data["summary"].pop(key)
    assert load_plan(_write(d, data)).trajectory.stages == 100
    data["vehicle"]["drag"] = 0.3
    with pytest.raises(PlanDamage, match="vehicle.drag"):
        load_plan(_write(d, data))


def test_a_plan_of_another_version_is_checked_but_not_re_planned(hop):
    def other_version(data):
        data["generator"]["version"] = "0.0.1"
        data["samples"]["east"][60] += 0.01  # would be caught by the dynamics whatever the version

    with pytest.raises(PlanDamage, match=r"samples\.east\[60\] at t = 3\.00 s"):
        load_plan(_edited(hop, other_version))
    data, d = hop
    data = json.loads(json.dumps(data))
    data["generator"]["version"] = "0.0.1"
    assert "planned by wyfiwyg 0.0.1" in load_plan(_write(d, data)).notes[0]


# ---------------------------------------------------------------------------------------- edited


def _consistent_detour(data):
    """Forces pushed east then back over 2 s, re-simulated: dynamics, limits and summary all agree,
    but it is not the plan of its shot."""
    s, veh = data["samples"], data["vehicle"]
    traj = Trajectory.from_samples(s, veh["mass"], veh["yaw_inertia"])
    u = np.column_stack([traj.force, traj.yaw_torque, traj.gimbal_rates])
    u[30:50, 0] += 0.3
    u[50:70, 0] -= 0.3
    x0 = np.concatenate([traj.position[0], [traj.body_heading_rad[0]], traj.velocity[0],
                         [traj.body_yaw_rate[0], traj.gimbal_yaw_rad[0], traj.gimbal_pitch_rad[0]]])
    x = model.simulate(x0, u, traj.dt, traj.mass, traj.yaw_inertia)
    traj.position, traj.velocity = x[:, model.R], x[:, model.V]
    traj.force = u[:, model.F]
    data["samples"] = traj.to_samples()
    shot = parse_shot(data["shot"], Marks(file="x"))
    data["summary"].update(metrics.summary_figures(Trajectory.from_samples(data["samples"], traj.mass,
                                                                            traj.yaw_inertia, shot.times), shot))


def _slower_vehicle(data):
    for block in (data["vehicle"], data["shot"]["vehicle"]):
        block["max_horizontal_speed"] = 1.0


EDITS = {
    "a position 5 km off": (lambda d: d["samples"]["east"].__setitem__(50, 5000.0),
                            r"samples\.east\[50\] at t = 2\.50 s: 5000 m, but rows 49 and 51 put it at [\d.]+ m "
                            r"\(the v_east column says [\d.]+ m/s at row 49\): off by 49\d\d(\.\d+)? m"),
    "a position of 1e308": (lambda d: d["samples"]["east"].__setitem__(5, 1e308),
                            r"samples\.east\[5\] at t = 0\.25 s: 1e\+308 m is out of range"),
    "a faster velocity column": (lambda d: d["samples"].__setitem__("v_east", [v * 1.05 for v in
                                                                              d["samples"]["v_east"]]),
                                 r"samples\.\w+_east\[\d+\] at t = [\d.]+ s: .* \(the model's dynamics"),
    "a force": (lambda d: d["samples"]["force_north"].__setitem__(40, d["samples"]["force_north"][40] + 0.5),
                r"samples\.force_north\[40\] at t = 2\.00 s: [\d.]+ N, but the stage from row 40 to row 41 "
                r"takes [\d.]+ N: off by 0\.5 N"),
    "an acceleration": (lambda d: d["samples"]["a_up"].__setitem__(20, 3.0),
                        r"samples\.a_up\[20\] at t = 1\.00 s: 3 m/s\^2, but force_up / mass \+ g is"),
    "a heading": (lambda d: d["samples"]["heading"].__setitem__(70, 90.0),
                  r"samples\.heading\[70\] at t = 3\.50 s: 90 deg, but body_heading \+ gimbal_yaw is"),
    "a limit broken": (_slower_vehicle, r"samples\.v_east\[\d+\], v_north\[\d+\] at t = [\d.]+ s: .* break the "
                                        r"horizontal speed limit by"),
    "a detour the shot does not plan": (_consistent_detour,
                                        r"samples\.east\[\d+\] at t = [\d.]+ s: .* m, but re-planning the plan's "
                                        r"shot gives"),
    "a null": (lambda d: d["samples"]["north"].__setitem__(3, None),
               r"samples\.north\[3\]: expected a number, found null"),
    "a text": (lambda d: d["samples"]["up"].__setitem__(4, "12"), r"samples\.up\[4\]: expected a number, found '12'"),
    "a NaN": (lambda d: d["samples"]["up"].__setitem__(7, float("nan")),
              r"samples\.up\[7\] at t = 0\.35 s: nan is not a finite number"),
    "a huge integer": (lambda d: d["samples"]["east"].__setitem__(9, 10**400),
                       r"samples\.east\[9\]: an integer of 401 digits is out of range"),
    "a short column": (lambda d: d["samples"].__setitem__("v_up", d["samples"]["v_up"][:-1]),
                       r"samples\.v_up: 100 rows, but samples\.t has 101"),
    "a missing column": (lambda d: d["samples"].pop("gimbal_pitch"), r"samples: lacks the column gimbal_pitch"),
    "summary.warnings 5": (lambda d: d["summary"].__setitem__("warnings", 5),
                           r"summary\.warnings: expected a list of text, found 5"),
    "a summary figure": (lambda d: d["summary"].__setitem__("max_speed_mps", 0.5),
                         r"summary\.max_speed_mps: 0\.5, but the samples give"),
    "the vehicle block": (lambda d: d["vehicle"].__setitem__("max_ascent_speed", 50),
                          r"vehicle\.max_ascent_speed: 50, but the plan's shot has 5\.0"),
    "a time": (lambda d: d["samples"]["t"].__setitem__(10, 0.52), r"samples\.t\[10\]: 0\.52 s, expected 10 x 0\.05"),
}
COMMANDS = {
    "fly-stream": lambda p, d: ["fly", p, "--dry-run", "--mode", "stream"],
    "fly-mission": lambda p, d: ["fly", p, "--dry-run", "--mode", "mission", "--accept-timing"],
    "export": lambda p, d: ["export", p, "-f", "qgc-plan", "-o", d / "out.plan", "--accept-timing"],
    "preview": lambda p, d: ["preview", p, "--out-dir", d / "preview"],
}


@pytest.mark.parametrize("edit", list(EDITS))
def test_an_edited_plan_is_exit_2_naming_the_sample(hop, edit):
    change, message = EDITS[edit]
    path = _edited(hop, change)
    d = hop[1]
    for name, command in COMMANDS.items():
        r = run_cli(*command(path, d))
        assert r.exit_code == 2, (name, r.stderr)
        assert re.fullmatch(f"error: {re.escape(str(path))}: {message}.*", r.stderr.splitlines()[-1]), \
            (name, r.stderr)
    assert not (d / "out.plan").exists() and not (d / "preview").exists()


def test_an_edited_plan_is_never_sent_to_a_vehicle(hop):
    from tests.mav_peer import Peer

    path = _edited(hop, EDITS["a position 5 km off"][0])
    with Peer() as peer:
        r = run_cli("fly", path, "--connect", peer.url, "--mode", "mission", "--accept-timing")
    assert r.exit_code == 2 and "samples.east[50] at t = 2.50 s" in r.stderr
    assert not peer.missions[0] and not peer.setpoints


def test_the_unedited_plan_passes_the_same_commands(hop):
    data, d = hop
    path = _write(d, data, "same.plan.json")
    for name in ("fly-stream", "export"):
        r = run_cli(*COMMANDS[name](path, d / "same"))
        assert r.exit_code == 0, (name, r.stderr)


def test_compare_verifies_its_plan_too(hop, tmp_path):
    path = _edited(hop, EDITS["a position 5 km off"][0])
    t = np.arange(0.0, 5.0, 0.1)
    poses = rf.Poses(t, np.column_stack([t, t, 10 + t]), np.zeros_like(t), np.zeros_like(t), np.zeros_like(t))
    r = run_cli("compare", path, rf.write_csv(tmp_path / "log.csv", poses))
    assert r.exit_code == 2 and "samples.east[50] at t = 2.50 s" in r.stderr


# Single values changed by more than every tolerance (the inputs' smallest: a gimbal rate's 1e-6 rad
# over a 0.05 s stage is 1.1e-3 deg/s), or replaced by what is no number at all.
_EDIT_VALUES = st.one_of(
    st.floats(0.01, 1e6).flatmap(lambda x: st.sampled_from([x, -x])).map(lambda x: ("add", x)),
    st.sampled_from([None, "1", True, float("nan"), float("inf"), [1.0]]).map(lambda x: ("set", x)),
)


@settings(max_examples=200, deadline=None)
@given(col=st.sampled_from(sorted(UNITS)), row=st.integers(0, 100), edit=_EDIT_VALUES)
def test_any_single_edit_beyond_tolerance_is_caught(hop, col, row, edit):
    data, d = hop
    data = json.loads(json.dumps(data))
    how, value = edit
    column = data["samples"][col]
    column[row] = column[row] + value if how == "add" else value
    path = _write(d, data, "random.plan.json")
    with pytest.raises(InputError) as info:
        load_plan(path)
    assert info.value.exit_code == 2
    assert f"samples.{col}[{row}]" in info.value.message


# ---------------------------------------------------------------------------------------- writing


def test_a_shot_whose_plan_cannot_be_read_back_is_exit_2_and_nothing_is_written(tmp_path):
    (tmp_path / "far.yaml").write_text(HOP.replace("[0, 0, 10]", "[1e300, 0, 10]").replace("[6, 4, 12]",
                                                                                           "[1e300, 4, 12]"))
    r = run_cli("plan", tmp_path / "far.yaml", "-o", tmp_path / "far.plan.json")
    assert r.exit_code == 2, r.stderr
    assert not (tmp_path / "far.plan.json").exists()
    r = run_cli("export", tmp_path / "far.yaml", "-f", "qgc-plan", "-o", tmp_path / "far.plan")
    assert r.exit_code == 2 and not (tmp_path / "far.plan").exists()


def test_a_plan_the_planner_got_wrong_is_exit_1_and_not_written(tmp_path, monkeypatch):
    import wyfiwyg_cli.optimiser.planfile as planfile

    real = planfile.plan_to_dict

    def damaged(result):
        data = real(result)
        data["samples"]["v_up"][30] += 1.0
        return data

    monkeypatch.setattr(planfile, "plan_to_dict", damaged)
    (tmp_path / "hop.yaml").write_text(HOP)
    r = run_cli("plan", tmp_path / "hop.yaml", "-o", tmp_path / "hop.plan.json")
    assert r.exit_code == 1
    assert "its plan fails its own verification (a planner fault, not the input's): samples.v_up[30]" in r.stderr
    assert not (tmp_path / "hop.plan.json").exists()


# ---------------------------------------------------------------------------------------- exports


@pytest.mark.parametrize("fmt", ["csv", "kml", "qgc-plan", "litchi", "geojson"])
def test_no_export_format_writes_a_coordinate_that_is_not_a_number(fmt):
    from wyfiwyg_cli.export.formats import export_trajectory, get_format

    result = planned("reveal")
    traj = result.trajectory
    bad = Trajectory(**{**vars(traj), "position": traj.position.copy()})
    bad.position[120, 1] = math.nan
    with pytest.raises(InputError, match=r"church reveal: the trajectory at t = 6\.00 s is not finite \(.*nan"):
        export_trajectory(bad, get_format(fmt), result.shot.origin, result.shot.name, result.shot.limits)
