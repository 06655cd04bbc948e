"""`fly --mode mission` on an ArduPilot that runs Lua scripts: the mission that plays the plan on board
(export/ardupilot_script.py). What it sends is checked here against the simulated peer; ArduCopter SITL
flies it (tests/sitl), and the script itself runs in Lua in tests/mavlink/test_onboard_script.py."""

from __future__ import annotations

import json
import math

import pytest

from tests.mav_peer import Peer
from tests.mavlink.test_fly import run, shot_file  # noqa: F401 - the fixture
from wyfiwyg_cli.export.ardupilot_script import TIMEOUT_MARGIN_S, check_s, script_item, tag_words
from wyfiwyg_cli.export.mavlink_items import NAV_SCRIPT_TIME, NAV_WAYPOINT
from wyfiwyg_cli.mavlink.flight import FlyOptions, prepare
from wyfiwyg_cli.mavlink.link import connect
from wyfiwyg_cli.mavlink.state import survey
from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.shotfile.load import load_shot

pytestmark = [pytest.mark.usefixtures("fast_clock"), pytest.mark.timeout(60)]
SCRIPTING = {"SCR_ENABLE": 1.0}


def prepared_for(shot_file, params, **options):  # noqa: F811
    result = plan_shot(load_shot(shot_file))
    with Peer(params=params) as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, result.shot.origin, timeout=3)
        link.close()
    return result, prepare(result, FlyOptions(accept_timing=True, **options), "ardupilot", info)


def test_a_vehicle_that_runs_scripts_gets_the_plan_played_on_board(shot_file):  # noqa: F811
    result, p = prepared_for(shot_file, SCRIPTING)
    commands = [it.command for it in p.items]
    # Home, take-off, the first pose (a stop), then the one item that flies the whole shot.
    assert commands.count(NAV_SCRIPT_TIME) == 1 and commands.count(NAV_WAYPOINT) == 2
    script = p.items[commands.index(NAV_SCRIPT_TIME)]
    assert commands.index(NAV_SCRIPT_TIME) > max(i for i, c in enumerate(commands) if c == NAV_WAYPOINT)
    assert script.params[1] == math.ceil(result.trajectory.duration + TIMEOUT_MARGIN_S
                                         + check_s(len(p.onboard.setpoints.t)))
    # It carries the setpoint file's tag, which the script checks before it flies anything.
    assert (script.x, script.y) == tag_words(p.onboard.tag)
    assert p.onboard is not None and p.onboard.setpoints.duration == pytest.approx(result.trajectory.duration, abs=0.06)
    assert p.prediction.onboard and p.prediction.duration_error == 0.0
    assert not any(name.startswith("WPNAV") for name in p.params)  # no waypoint engine to tune
    checks = {c.name: c for c in p.checks}
    assert "on board" in checks["mission timing"].detail and "mission tolerance" not in checks


def test_waypoints_are_still_there_for_the_asking_and_for_vehicles_without_scripts(shot_file):  # noqa: F811
    for params, options in ((SCRIPTING, {"onboard": False}), ({"SCR_ENABLE": 0.0}, {}), ({}, {})):
        _, p = prepared_for(shot_file, params, **options)
        assert p.onboard is None and NAV_SCRIPT_TIME not in [it.command for it in p.items]
        assert not p.prediction.onboard


def test_long_shots_get_no_timeout_the_byte_cannot_hold():
    assert script_item(200.0, "d9b3c8d7").params[1] == 210.0
    assert script_item(250.0, "d9b3c8d7").params[1] == 0.0  # AP_Mission stores it in a uint8: 0 is "none"


def test_a_vehicle_without_a_scripts_folder_fails_before_anything_is_uploaded(shot_file):  # noqa: F811
    with Peer(params=SCRIPTING) as peer:  # it answers no MAVLink FTP
        r = run(shot_file, "--connect", peer.url, "--json")
    assert r.exit_code == 1 and "Traceback" not in r.stderr
    assert "no scripts folder" in r.stderr and "SCR_ENABLE" in r.stderr
    assert peer.missions[0] == []  # nothing uploaded


def test_without_scripts_fly_flies_waypoints_as_before(shot_file):  # noqa: F811
    with Peer(params=SCRIPTING) as peer:
        r = run(shot_file, "--connect", peer.url, "--json", "--waypoints")
    assert r.exit_code == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["verified"] and not report["predicted"]["onboard"]
    assert NAV_SCRIPT_TIME not in [it.command for it in peer.missions[0]]


def test_a_vehicle_that_does_not_run_scripts_is_set_to_and_rebooted_first(shot_file, tmp_path,  # noqa: F811
                                                                           monkeypatch):
    from wyfiwyg_cli.mavlink import onboard
    from wyfiwyg_cli.mavlink.params import ParamRecord

    monkeypatch.setattr(onboard, "REBOOT_QUIET_S", 0.1)
    record = tmp_path / "params.json"
    with Peer(params={"SCR_ENABLE": 0.0}) as peer:
        r = run(shot_file, "--connect", peer.url, "--json", "--param-record", record)
        ids = peer.command_ids()
        enabled = peer.params["SCR_ENABLE"]
    assert "rebooting the autopilot" in r.stderr and "--waypoints" in r.stderr
    assert 246 in ids and enabled == 1.0
    # The original is in the record before anything changed, for the end of the flight or the next fly.
    assert ParamRecord.load(record).vehicles["1"]["SCR_ENABLE"] == {"original": 0.0, "set": 1.0}
    # This peer has no MAVLink FTP: after the reboot the flight stops there, and says why.
    assert r.exit_code == 1 and "no scripts folder" in r.stderr and peer.missions[0] == []


def test_an_armed_vehicle_is_never_rebooted(shot_file):  # noqa: F811
    with Peer(params={"SCR_ENABLE": 0.0}, armed=True) as peer:
        run(shot_file, "--connect", peer.url, "--json")
        assert 246 not in peer.command_ids() and peer.params["SCR_ENABLE"] == 0.0


def test_export_writes_the_sd_cards_files_and_the_mission(tmp_path):
    import zipfile

    from tests.conftest import SHOTS_DIR, run_cli
    from wyfiwyg_cli.export.ardupilot_script import DATA_NAME, SCRIPT_NAME, script_text

    out = tmp_path / "orbit.zip"
    r = run_cli("export", str(SHOTS_DIR / "orbit.yaml"), "--format", "ardupilot-onboard", "-o", str(out), "--json")
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["predicted"]["onboard"] and summary["waypoints"] == 1
    with zipfile.ZipFile(out) as z:
        assert sorted(z.namelist()) == sorted(["mission.waypoints", f"APM/scripts/{SCRIPT_NAME}",
                                               f"APM/scripts/{DATA_NAME}", "README.txt"])
        assert z.read(f"APM/scripts/{SCRIPT_NAME}").decode() == script_text()
        rows = z.read(f"APM/scripts/{DATA_NAME}").decode().splitlines()
        mission = [line.split("\t") for line in z.read("mission.waypoints").decode().splitlines()[1:]]
    duration = float(rows[0].split()[4])
    assert rows[0].startswith("wyfiwyg-setpoints 2 ") and len(rows) == int(rows[0].split()[3]) + 1
    script = [m for m in mission if m[3] == str(NAV_SCRIPT_TIME)]
    # The item's timeout: the shot, the script's check of its rows as the item starts, and the margin.
    assert len(script) == 1 and float(script[0][5]) == math.ceil(duration + TIMEOUT_MARGIN_S + check_s(len(rows) - 1))
    assert tuple(round(float(v)) for v in script[0][8:10]) == tag_words(rows[0].split()[2])
    # The same shot gives the same bytes (no time stamps in the zip).
    again = tmp_path / "again.zip"
    run_cli("export", str(SHOTS_DIR / "orbit.yaml"), "--format", "ardupilot-onboard", "-o", str(again))
    assert again.read_bytes() == out.read_bytes()
    r = run_cli("export", str(SHOTS_DIR / "orbit.yaml"), "--format", "ardupilot-onboard", "--firmware", "px4",
                "-o", str(tmp_path / "px4.zip"))
    assert r.exit_code == 2 and "ArduPilot" in r.stderr and not (tmp_path / "px4.zip").exists()


def test_played_on_board_a_mission_keeps_the_plans_own_clearance(tmp_path):
    from tests.conftest import SHOTS_DIR, planned, run_cli

    r = run_cli("export", str(SHOTS_DIR / "reveal.yaml"), "--format", "ardupilot-onboard", "-o",
                str(tmp_path / "reveal.zip"), "--json")
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    # Its path is the plan's (not the take-off's legs to the first pose, 9 m from the wall).
    assert summary["clearance_object"] == "wall"
    assert summary["min_clearance_m"] == pytest.approx(planned("reveal").summary["min_clearance_m"], abs=0.02)
