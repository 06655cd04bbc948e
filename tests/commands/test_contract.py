"""What you ask is what you get, or you are told before anything flies (issue 23, items 1-4, 6-8): a plan
that misses keyframes is refused by fly and named by export, preview and the pictures; export keeps the
tolerance asked and the plan's timing, or says so; validate names what no plan can reach; a plan file
given as a shot, an --origin that would lose, angles in radians, and a plan imported as a flight."""

from __future__ import annotations

import json

import pytest

from tests.conftest import SHOTS_DIR, run_cli

# The road chase: 53 m/s asked of a 12 m/s vehicle.
CHASE = """version: 2
name: road chase
origin: {lat: 51.5007, lon: -0.1246, alt: 10}
vehicle: default
limits: {min_altitude: 2, max_altitude: 50}
keyframes:
  - {name: start, position: [0, 0, 4], heading: 90, pitch: -10, time: 0}
  - {name: bend, position: [100, 0, 4], heading: 90, pitch: -10, time: 4}
  - {name: over trees, position: [140, 15, 12], heading: 70, pitch: -20, time: 9}
  - {name: straight, position: [300, 25, 6], heading: 90, pitch: -8, time: 12}
  - {name: pull up, position: [330, 25, 20], heading: 120, pitch: -25, time: 20}
scene:
  - {name: oak, cylinder: {center: [120, 8, 6], radius: 4, height: 12}}
"""
CHASE_KEYFRAMES = ["keyframes[0] (start)", "keyframes[1] (bend)", "keyframes[2] (over trees)",
                   "keyframes[3] (straight)", "keyframes[4] (pull up)"]


@pytest.fixture(scope="module")
def chase(tmp_path_factory):
    folder = tmp_path_factory.mktemp("chase")
    shot = folder / "chase.yaml"
    shot.write_text(CHASE)
    plan = folder / "chase.plan.json"
    r = run_cli("plan", shot, "-o", plan)
    assert r.exit_code == 0, r.stderr  # plan's documented contract: a warning, exit 3 only with --strict
    return {"shot": shot, "plan": plan, "dir": folder}


@pytest.fixture(scope="module")
def reveal(tmp_path_factory):
    plan = tmp_path_factory.mktemp("reveal") / "reveal.plan.json"
    assert run_cli("plan", SHOTS_DIR / "reveal.yaml", "-o", plan).exit_code == 0
    return plan


# ---------------------------------------------------------------------- 1. missed keyframes


def test_the_plan_records_the_tolerance_it_was_made_with(chase, tmp_path):
    summary = json.loads(chase["plan"].read_text())["summary"]
    assert (summary["keyframe_tolerance_m"], summary["keyframe_tolerance_deg"]) == (0.5, 3.0)
    loose = tmp_path / "loose.plan.json"
    assert run_cli("plan", chase["shot"], "-o", loose, "--tolerance-m", "200", "--tolerance-deg", "90").exit_code == 0
    summary = json.loads(loose.read_text())["summary"]
    assert (summary["keyframe_tolerance_m"], summary["keyframe_tolerance_deg"]) == (200.0, 90.0)


def test_missed_keyframes_are_judged_by_the_plans_own_tolerance(chase):
    from wyfiwyg_cli.optimiser.planfile import load_plan
    from wyfiwyg_cli.optimiser.planner import missed_keyframes

    result = load_plan(chase["plan"])
    missed = missed_keyframes(result)
    assert [m.label for m in missed] == CHASE_KEYFRAMES
    assert missed[0].position_m == pytest.approx(result.summary["max_position_error_m"], abs=60)
    assert max(m.position_m for m in missed) == pytest.approx(result.summary["max_position_error_m"])
    assert missed_keyframes(result, tolerance_m=1000, tolerance_deg=360) == []
    result.summary["keyframe_tolerance_m"], result.summary["keyframe_tolerance_deg"] = 1000, 360
    assert missed_keyframes(result) == []


def test_fly_refuses_a_plan_that_misses_keyframes_naming_each(chase):
    r = run_cli("fly", chase["plan"], "--dry-run", "--mode", "stream", "--json")
    assert r.exit_code == 3, r.stderr
    check = next(c for c in json.loads(r.stdout)["checks"] if c["name"] == "keyframes")
    assert check["status"] == "fail"
    for label in CHASE_KEYFRAMES:
        assert f"{label} missed by" in check["detail"]
    assert "0.5 m, 3 deg" in check["detail"] and "--accept-missed" in check["detail"]
    r = run_cli("fly", chase["plan"], "--dry-run", "--mode", "stream", "--json", "--accept-missed")
    check = next(c for c in json.loads(r.stdout)["checks"] if c["name"] == "keyframes")
    assert check["status"] == "pass" and "accepted (--accept-missed)" in check["detail"]
    assert r.exit_code == 0, r.stdout


def test_fly_judges_by_the_plans_tolerance_not_its_own_tolerance_m(chase, tmp_path):
    loose = tmp_path / "loose.plan.json"
    assert run_cli("plan", chase["shot"], "-o", loose, "--tolerance-m", "200", "--tolerance-deg", "90").exit_code == 0
    r = run_cli("fly", loose, "--dry-run", "--mode", "stream", "--json")
    check = next(c for c in json.loads(r.stdout)["checks"] if c["name"] == "keyframes")
    assert check["status"] == "pass" and "200 m, 90 deg" in check["detail"]
    r = run_cli("fly", chase["plan"], "--dry-run", "--mode", "stream", "--tolerance-m", "500")
    assert r.exit_code == 3


def test_a_plan_that_reaches_its_keyframes_passes_the_check(reveal):
    r = run_cli("fly", reveal, "--dry-run", "--mode", "stream", "--json")
    check = next(c for c in json.loads(r.stdout)["checks"] if c["name"] == "keyframes")
    assert check["status"] == "pass" and r.exit_code == 0


def test_export_and_preview_of_a_plan_that_misses_warn_on_stderr(chase):
    r = run_cli("export", chase["plan"], "--format", "csv", "-o", chase["dir"] / "chase.csv")
    assert r.exit_code == 0
    for label in CHASE_KEYFRAMES:
        assert f"chase.plan.json: warning: {label} missed by" in r.stderr
    r = run_cli("preview", chase["plan"], "--out-dir", chase["dir"] / "pictures")
    assert r.exit_code == 0
    assert all(f"warning: {label} missed by" in r.stderr for label in CHASE_KEYFRAMES)


def test_the_pictures_mark_a_missed_keyframe_as_missed(chase, reveal):
    from matplotlib.colors import same_color

    from wyfiwyg_cli.optimiser.planfile import load_plan
    from wyfiwyg_cli.preview import contact, plots

    def texts(fig):
        return [t for ax in fig.axes for t in [ax.title, *ax.texts]] + list(fig.texts)

    for figure in (contact.contact_sheet(load_plan(chase["plan"]), width=96, dpi=30),
                   plots.shot_sheet([load_plan(chase["plan"])], dpi=30)):
        missed = [t for t in texts(figure) if "missed by" in t.get_text()]
        assert len(missed) == len(CHASE_KEYFRAMES)
        assert all(same_color(t.get_color(), plots.MISSED_COLOUR) for t in missed)
    good = contact.contact_sheet(load_plan(reveal), width=96, dpi=30)
    assert not [t for t in texts(good) if "missed by" in t.get_text()]
    assert [t for t in texts(good) if "off by" in t.get_text()]


def test_a_damaged_plan_tolerance_is_exit_2(chase, tmp_path):
    data = json.loads(chase["plan"].read_text())
    data["summary"]["keyframe_tolerance_m"] = "lots"
    bad = tmp_path / "bad.plan.json"
    bad.write_text(json.dumps(data))
    r = run_cli("fly", bad, "--dry-run")
    assert r.exit_code == 2 and "summary.keyframe_tolerance_m: expected a number" in r.stderr


# ------------------------------------------------------------- 2. and 3. export's tolerance and timing


def test_export_keeps_the_tolerance_asked(reveal, tmp_path):
    r = run_cli("export", reveal, "--format", "qgc-plan", "-o", tmp_path / "r.plan", "--tolerance-m", "1",
                "--tolerance-deg", "3", "--accept-timing", "--json")
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert (summary["tolerance_m"], summary["tolerance_deg"]) == (1.0, 3.0)
    assert summary["max_deviation_m"] <= 1.0 and summary["max_deviation_deg"] <= 3.0 + 1e-9


def test_widen_tolerance_is_the_wider_search_and_says_what_it_kept(reveal, tmp_path):
    r = run_cli("export", reveal, "--format", "qgc-plan", "-o", tmp_path / "r.plan", "--widen-tolerance",
                "--accept-timing", "--json")
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["tolerance_m"] > 1.0
    assert f"--widen-tolerance: the waypoints kept are those of {summary['tolerance_m']:g} m" in r.stderr


def test_a_tolerance_the_cap_cannot_meet_names_the_wider_search(tmp_path):
    shot = tmp_path / "curve.yaml"
    shot.write_text("version: 2\nname: curve\norigin: {lat: 41.9, lon: 12.45, alt: 30}\nkeyframes:\n"
                    "  - {position: [0, 0, 5], heading: 0, pitch: 0}\n"
                    "  - {position: [20, 30, 15], heading: 60, pitch: -20}\n"
                    "  - {position: [50, 20, 10], heading: 120, pitch: -10}\n")
    target = tmp_path / "r.plan"
    r = run_cli("export", shot, "--format", "qgc-plan", "-o", target, "--max-waypoints", "3", "--accept-timing")
    assert r.exit_code == 3 and not target.exists()
    assert "beyond the tolerance of 1 m and 3 deg" in r.stderr and "--widen-tolerance" in r.stderr


def test_a_waypoint_mission_that_misses_the_plans_timing_is_exit_3_unless_accepted(reveal, tmp_path):
    target = tmp_path / "reveal.plan"
    r = run_cli("export", reveal, "--format", "qgc-plan", "-o", target, "--json")
    assert r.exit_code == 3 and not target.exists()
    assert json.loads(r.stdout)["written"] is False
    assert "ArduCopter's waypoint engine does not keep the plan's timing" in r.stderr
    assert "--format ardupilot-onboard" in r.stderr and "--accept-timing" in r.stderr
    r = run_cli("export", reveal, "--format", "wpl", "-o", tmp_path / "reveal.waypoints", "--accept-timing")
    assert r.exit_code == 0 and (tmp_path / "reveal.waypoints").exists()
    assert "warning: ArduCopter's engine flies the shot in" in r.stderr and "(--accept-timing)" in r.stderr


# (PX4's qgc-plan is judged by PX4's engine: tests/mission/test_px4_engine.py)
@pytest.mark.parametrize("args", [["--format", "ardupilot-onboard"], ["--format", "litchi"]])
def test_formats_without_ardupilots_engine_are_not_judged_by_it(reveal, tmp_path, args):
    r = run_cli("export", reveal, *args, "-o", tmp_path / "out")
    assert r.exit_code == 0, r.stderr
    assert "does not keep the plan's timing" not in r.stderr


# ----------------------------------------------------------------------- 4. validate's reachability


def test_validate_names_a_pitch_beyond_the_gimbal(tmp_path):
    shot = tmp_path / "up.yaml"
    shot.write_text("version: 2\nname: up\nvehicle: mavic3\nkeyframes:\n"
                    "  - {position: [0, 0, 10], heading: 0, pitch: 0}\n"
                    "  - {position: [0, 20, 10], heading: 0, pitch: 40}\n")
    r = run_cli("validate", shot)
    assert r.exit_code == 0
    assert "keyframes[1] (k2): pitch 40 deg is beyond the gimbal's range" in r.stderr
    assert run_cli("validate", shot, "--strict").exit_code == 3
    r = run_cli("validate", shot, "--json")
    assert any("beyond the gimbal's range" in w for w in json.loads(r.stdout)["warnings"])


def test_validate_names_each_segment_asked_faster_than_the_vehicle_flies(chase):
    r = run_cli("validate", chase["shot"])
    assert r.exit_code == 0, r.stderr
    assert "keyframes[0] (start) -> bend is asked in 4.00 s but needs at least 8.25 s at the vehicle's horizontal " \
           "speed" in r.stderr
    assert "keyframes[2] (over trees) -> straight is asked in 3.00 s" in r.stderr
    assert "stop to stop would reach it" in r.stderr and "--fit-timing" in r.stderr
    assert run_cli("validate", chase["shot"], "--strict").exit_code == 3


def test_validate_warns_of_no_bundled_shot():
    r = run_cli("validate", *sorted(SHOTS_DIR.glob("*.yaml")), "--strict")
    assert r.exit_code == 0, r.stderr
    assert "no timing reaches" not in r.stderr and "needs at least" not in r.stderr


# ------------------------------------------------------------------------- 6. what a file is, --origin


@pytest.mark.parametrize("command", ["plan", "validate", "optimize-time"])
def test_a_plan_file_given_as_a_shot_says_so(chase, command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_cli(command, chase["plan"])
    assert r.exit_code == 2
    assert "a plan file (\"format\": \"wyfiwyg-plan\"), not a shot" in r.stderr
    assert "preview, export, fly and compare take a plan file" in r.stderr and "chase.yaml" in r.stderr
    assert "unknown key" not in r.stderr and r.stderr.count("error:") == 1


@pytest.mark.parametrize("source", ["shot", "plan"])
def test_origin_given_with_a_file_that_has_one_is_refused(chase, source):
    r = run_cli("export", chase[source], "--format", "csv", "-o", chase["dir"] / "o.csv", "--origin", "1,2,3")
    assert r.exit_code == 2 and not (chase["dir"] / "o.csv").exists()
    assert "--origin: the" in r.stderr and "has its own origin (51.5007000, -0.1246000, 10 m)" in r.stderr


# ----------------------------------------------------------------------------- 7. a plan as a flight

V2 = """version: 2
name: facade pass
origin: {lat: 52.3731, lon: 4.8926, alt: 2}
vehicle: inspire3
keyframes:
  - {position: [-10, -6, 8], heading: 0, pitch: -5, time: 0}
  - {position: [10, -6, 10], heading: 10, pitch: -10, time: 6}
scene:
  - {name: facade, box: {center: [0, 8, 10], size: [40, 10, 20]}, clearance: 3}
"""


def test_import_flight_of_a_version_2_plan_keeps_its_version_vehicle_and_scene(tmp_path):
    from wyfiwyg_cli.shotfile.load import load_shot

    (tmp_path / "pass.yaml").write_text(V2)
    plan = tmp_path / "pass.plan.json"
    assert run_cli("plan", tmp_path / "pass.yaml", "-o", plan).exit_code == 0
    out = tmp_path / "imported.yaml"
    r = run_cli("import-flight", plan, "-o", out)
    assert r.exit_code == 0, r.stderr
    shot = load_shot(out)
    assert shot.version == 2 and shot.vehicle.name == "inspire3" and shot.name == "facade pass"
    assert [(o.name, o.kind, o.clearance) for o in shot.scene] == [("facade", "box", 3.0)]
    assert run_cli("import-flight", plan, "-o", out, "--vehicle", "mavic3").exit_code == 0
    assert load_shot(out).vehicle.name == "mavic3"


def test_import_flight_of_a_plan_keeps_a_vehicle_of_its_own(tmp_path):
    from wyfiwyg_cli.shotfile.load import load_shot

    own = V2.replace("vehicle: inspire3", "vehicle: {base: mavic3, max_horizontal_speed: 8}")
    (tmp_path / "own.yaml").write_text(own)
    plan = tmp_path / "own.plan.json"
    assert run_cli("plan", tmp_path / "own.yaml", "-o", plan).exit_code == 0
    out = tmp_path / "imported.yaml"
    assert run_cli("import-flight", plan, "-o", out).exit_code == 0
    assert load_shot(out).vehicle.to_file_dict() == load_shot(tmp_path / "own.yaml").vehicle.to_file_dict()


# --------------------------------------------------------------------------------- 8. radians


def test_angles_that_look_like_radians_are_a_note(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shot = tmp_path / "rad.yaml"
    shot.write_text("version: 2\nname: rad\nkeyframes:\n"
                    "  - {position: [0, 0, 10], heading: 1.57, pitch: -0.35}\n"
                    "  - {position: [20, 0, 10], heading: 1.57, pitch: -0.35}\n")
    r = run_cli("validate", shot)
    assert r.exit_code == 0
    assert "rad.yaml:4:37: note: keyframes: every heading and pitch given is within +-6.28" in r.stderr
    assert "look like radians" in r.stderr and "1.57 rad would be 90 deg" in r.stderr
    r = run_cli("plan", shot)
    assert r.exit_code == 0 and "note: keyframes: every heading and pitch" in r.stderr


@pytest.mark.parametrize("angles", ["heading: 90, pitch: -20", "heading: 0, pitch: -5", "heading: 0.5, pitch: -30"])
def test_angles_in_degrees_have_no_note(tmp_path, angles):
    shot = tmp_path / "deg.yaml"
    shot.write_text(f"version: 2\nname: deg\nkeyframes:\n  - {{position: [0, 0, 10], {angles}}}\n"
                    f"  - {{position: [20, 0, 10], {angles}}}\n")
    r = run_cli("validate", shot)
    assert r.exit_code == 0 and "radians" not in r.stderr
