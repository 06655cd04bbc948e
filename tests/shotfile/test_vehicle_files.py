"""Vehicles as files: `vehicle: ./my.yaml` beside the shot, `--vehicle my.yaml`, the user's own profiles in
$XDG_CONFIG_HOME/wyfiwyg/vehicles/, each checked as a shot is; `profiles --show` prints a template."""

from __future__ import annotations

import json
import os

import pytest

from tests.conftest import run_cli

SHOT = """version: 2
vehicle: {vehicle}
keyframes:
  - {{position: [0, 0, 10], heading: 0}}
  - {{position: [30, 0, 10], heading: 0}}
"""
SLOW = "description: a slow one\nbase: mavic3\nmax_horizontal_speed: 3\ncruise_speed: 2\n"


def _own(name: str, text: str):
    folder = os.path.join(os.environ["XDG_CONFIG_HOME"], "wyfiwyg", "vehicles")
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "w", encoding="utf-8") as fh:
        fh.write(text)
    return os.path.join(folder, name)


def test_a_profile_file_beside_the_shot_is_read_relative_to_the_shot(cwd):
    from wyfiwyg_cli.shotfile.load import load_shot

    (cwd / "sub").mkdir()
    (cwd / "sub" / "slow.yaml").write_text(SLOW)
    (cwd / "sub" / "shot.yaml").write_text(SHOT.format(vehicle="./slow.yaml"))
    shot = load_shot("sub/shot.yaml")
    assert shot.vehicle.name == "slow" and shot.vehicle.max_horizontal_speed == 3
    assert shot.vehicle.mass == pytest.approx(0.895)  # the rest from base: mavic3
    assert 15.0 < shot.times[-1] < 16.5  # 30 m at its own cruise speed, with the speeding up and the stop


def test_a_plan_records_the_vehicle_it_was_made_with(cwd):
    (cwd / "slow.yaml").write_text(SLOW)
    (cwd / "shot.yaml").write_text(SHOT.format(vehicle="./slow.yaml"))
    assert run_cli("plan", "shot.yaml").exit_code == 0
    (cwd / "slow.yaml").unlink()  # the plan holds the limits itself
    plan = json.loads((cwd / "shot.plan.json").read_text())
    assert plan["vehicle"]["name"] == "slow" and plan["vehicle"]["max_horizontal_speed"] == 3
    assert run_cli("export", "shot.plan.json", "--format", "csv", "-o", "out.csv").exit_code == 0


def test_a_bad_profile_file_is_reported_in_its_own_lines_with_the_shots(cwd):
    (cwd / "bad.yaml").write_text("base: mavic3\nmass: -1\nmax_speed: 3\n")
    (cwd / "shot.yaml").write_text(SHOT.format(vehicle="./bad.yaml") + "  - {position: [1, 0]}\n")
    result = run_cli("validate", "shot.yaml", "--json")
    assert result.exit_code == 2
    problems = json.loads(result.stdout)["problems"]
    assert "bad.yaml:2:7: mass: expected a number > 0, found -1" in problems
    assert any(p.startswith("bad.yaml:3:1: max_speed: unknown key 'max_speed' (did you mean") for p in problems)
    assert any(p.startswith("shot.yaml:6:") for p in problems)  # the shot's own problem too
    (cwd / "shot.yaml").write_text(SHOT.format(vehicle="./none.yaml"))
    missing = run_cli("validate", "shot.yaml")
    assert missing.exit_code == 2 and "shot.yaml:2:10: vehicle: none.yaml: no such file" in missing.stderr
    assert run_cli("plan", "shot.yaml", "--vehicle", "nowhere.yaml").exit_code == 2


def test_the_users_profiles_are_listed_and_named_by_shots_and_vehicle(cwd):
    path = _own("slow.yaml", SLOW)
    _own("mavic3.yaml", "mass: 1\n")  # a built-in's name: not a profile, and said so
    listed = run_cli("profiles")
    assert f"slow: a slow one ({path})" in listed.stdout
    assert "not a profile: 'mavic3' is a built-in profile's name" in listed.stderr
    data = json.loads(run_cli("profiles", "--json").stdout)
    assert list(data)[-1] == "slow" and data["slow"]["file"] == path and data["mavic3"]["mass"] == 0.895
    (cwd / "shot.yaml").write_text(SHOT.format(vehicle="slow"))
    assert run_cli("validate", "shot.yaml").exit_code == 0
    (cwd / "other.yaml").write_text(SHOT.format(vehicle="default"))
    assert run_cli("plan", "other.yaml", "--vehicle", "slow").exit_code == 0
    assert json.loads((cwd / "other.plan.json").read_text())["vehicle"]["name"] == "slow"
    _own("broken.yaml", "mass: [1]\n")
    listed = run_cli("profiles")
    assert listed.exit_code == 2 and "slow: a slow one" in listed.stdout
    assert f"error: {os.path.dirname(path)}/broken.yaml:1:7: mass: expected a number" in listed.stderr
    wrong = run_cli("plan", "other.yaml", "--vehicle", "slwo")
    assert wrong.exit_code == 2 and "sitl-copter, px4-sih, broken, slow) or a profile file" in wrong.stderr
    assert "(did you mean 'slow'?)" in wrong.stderr


@pytest.mark.parametrize("name", ["default", "mavic3", "sitl-copter"])
def test_profiles_show_prints_a_template_that_reads_back_as_the_profile(cwd, name):
    from wyfiwyg_cli.shotfile.vehicle import PROFILES
    from wyfiwyg_cli.shotfile.vehicle_files import read_profile

    result = run_cli("profiles", "--show", name)
    assert result.exit_code == 0 and result.stdout.startswith("# A wyfiwyg vehicle profile")
    (cwd / "mine.yaml").write_text(result.stdout)
    mine, base = read_profile(cwd / "mine.yaml"), PROFILES[name]
    assert mine.name == "mine" and mine.description == base.description
    for field in ("mass", "max_horizontal_force", "max_thrust", "gimbal_pitch_range", "max_yaw_rate", "drag"):
        assert getattr(mine, field) == pytest.approx(getattr(base, field), rel=1e-10), field
    assert run_cli("profiles", "--show", "nope").exit_code == 2


def test_the_profile_folder_follows_xdg(monkeypatch, tmp_path):
    from wyfiwyg_cli.shotfile.vehicle_files import folder

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    assert folder() == tmp_path / "wyfiwyg" / "vehicles"
    monkeypatch.setenv("XDG_CONFIG_HOME", "relative/not/allowed")  # the spec: ignored unless absolute
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert folder() == tmp_path / "home" / ".config" / "wyfiwyg" / "vehicles"
