"""PX4's mission engine model against missions PX4 SITL flew, and the timing judgement it gives fly
and export (tests/data/px4_mission_*_sitl.json say where the figures come from)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.conftest import TESTS
from wyfiwyg_cli.mission.px4_engine import Leg, Px4Params, fly


def _sitl(name: str) -> dict:
    return json.loads((TESTS / "data" / f"px4_mission_{name}_sitl.json").read_text())


SITL = _sitl("dolly")


def _legs(sitl):
    return [Leg(w["position"], w["speed"], w["hold_s"], math.radians(w["heading_deg"])) for w in sitl["waypoints"][1:]]


def _sitl_flight(sitl=SITL):
    params = Px4Params.from_params(sitl["params"], sitl["sih_drag_per_s"])
    return fly(sitl["flown"]["start"], _legs(sitl), params, math.radians(sitl["waypoints"][0]["heading_deg"]), dt=0.1)


def test_the_sitls_parameters_are_the_models_defaults():
    """The model's defaults are what PX4 SITL's multicopter reported (NAV_ACC_RAD 2, not the 10 of
    navigator_params.yaml: rc.mc_defaults sets it)."""
    from wyfiwyg_cli.mission.px4_engine.params import _PARAMS

    defaults, sitl = Px4Params(), Px4Params.from_params(SITL["params"])
    for name in SITL["params"]:
        field = _PARAMS[name][0]
        assert getattr(sitl, field) == pytest.approx(getattr(defaults, field), rel=1e-6), name


# (flight, position rms and max from the flown at equal time, duration's relative error, heading rms)
# Measured: dolly 0.51 / 1.14 m, 27.9 s of 28.1 s flown, heading 0.8 deg rms; topdown 3.55 / 5.06 m, 26.8
# s of 27.8 s, heading 5.4 deg rms (the model is ahead from the first leg, where SIH accelerated slower
# than modelled, so it turns to each waypoint's yaw about a second early).
FIDELITY = [("dolly", 0.8, 2.0, 0.03, 2.0), ("topdown", 4.0, 6.0, 0.05, 6.5)]


@pytest.mark.parametrize("name,rms_m,max_m,duration,heading_deg", FIDELITY)
def test_the_model_flies_the_mission_as_px4_sitl_did(name, rms_m, max_m, duration, heading_deg):
    sitl = _sitl(name)
    flight = _sitl_flight(sitl)
    flown_t = np.array(sitl["flown"]["t_s"])
    flown = np.array(sitl["flown"]["position_enu_m"])
    model = np.column_stack([np.interp(flown_t, flight.t, flight.position[:, k]) for k in range(3)])
    err = np.linalg.norm(model - flown, axis=1)
    assert math.sqrt(np.mean(err ** 2)) < rms_m and err.max() < max_m
    assert flight.hold_end[-1] == pytest.approx(sitl["flown"]["hold_end_s"][-1], rel=duration)
    heading = np.degrees(np.interp(flown_t, flight.t, flight.heading))
    d_head = (heading - np.array(sitl["flown"]["heading_deg"]) + 180) % 360 - 180
    assert math.sqrt(np.mean(d_head ** 2)) < heading_deg


def test_without_the_airframes_drag_the_model_is_faster():
    """SIH's drag (1/s) holds the vehicle back against its setpoints, and PX4 slows the setpoints with
    it (MPC_XY_ERR_MAX): without it the model finishes the same mission sooner."""
    wps = SITL["waypoints"]
    no_drag = fly(wps[0]["position"], _legs(SITL), Px4Params(), math.radians(wps[0]["heading_deg"]))
    assert no_drag.hold_end[-1] < _sitl_flight().hold_end[-1] - 0.5


def test_a_corner_slows_the_leg_and_a_straight_waypoint_does_not():
    params = Px4Params()
    straight = fly([0, 0, 10], [Leg([30, 0, 10], 5.0), Leg([60, 0, 10], 5.0)], params)
    corner = fly([0, 0, 10], [Leg([30, 0, 10], 5.0), Leg([30, 30, 10], 5.0)], params)

    def speed_at(flight, x):
        k = int(np.argmin(np.linalg.norm(flight.position[:, :2] - x, axis=1)))
        return float(np.linalg.norm(flight.velocity[k, :2]))

    assert speed_at(straight, [30, 0]) > 4.5
    assert speed_at(corner, [30, 0]) < 3.0
    # a waypoint with a hold is a stop, and its yaw is reached before it counts
    stop = fly([0, 0, 10], [Leg([20, 0, 10], 5.0, 2.0, math.radians(90)), Leg([40, 0, 10], 5.0)], params)
    k = np.searchsorted(stop.t, stop.hold_end[0] - 0.05)
    assert np.linalg.norm(stop.velocity[k, :2]) < 0.5 and np.linalg.norm(stop.position[k, :2] - [20, 0]) < 1.0
    assert abs(math.degrees(stop.heading[k]) - 90) < math.degrees(params.yaw_error)


def _tight_shot(tmp_path):
    """test_fly's tiny shot without a jerk bound: faster than PX4's engine can follow."""
    from tests.mavlink.test_fly import shot_text

    path = tmp_path / "tight.yaml"
    path.write_text(shot_text(time_b=2.5).replace("{base: default, max_horizontal_jerk: 5, max_vertical_jerk: 5}",
                                                   "default"))
    return path


def test_a_px4_mission_that_cannot_keep_the_plans_timing_fails_preflight(tmp_path):
    """As on ArduPilot: exit 3 naming PX4's engine and the stream, unless --accept-timing."""
    from tests.mav_peer import PX4, Peer
    from tests.mavlink.test_fly import run

    shot_file = _tight_shot(tmp_path)
    r = run(shot_file, "--dry-run", "--json", "--firmware", "px4", timing=True)
    assert r.exit_code == 3, r.stdout
    check = {c["name"]: c for c in json.loads(r.stdout)["checks"]}["mission timing"]
    assert check["status"] == "fail" and "PX4's mission engine" in check["detail"]
    assert "fly --mode stream" in check["detail"] and "--accept-timing" in check["detail"]
    assert json.loads(r.stdout)["predicted"]["engine"] == "PX4's mission engine"
    with Peer(PX4) as peer:
        r = run(shot_file, "--connect", peer.url, "--json", timing=True)
        assert r.exit_code == 3 and not peer.missions[0]
        r = run(shot_file, "--connect", peer.url, "--json")
    assert r.exit_code == 0, r.stderr
    assert "accepted (--accept-timing)" in r.stdout and peer.missions[0]


def test_a_px4_qgc_plan_export_gets_the_same_judgement(tmp_path):
    from typer.testing import CliRunner

    from wyfiwyg_cli.cli import app

    shot_file = _tight_shot(tmp_path)
    out = tmp_path / "tight.plan"
    args = ["export", str(shot_file), "--format", "qgc-plan", "--firmware", "px4", "-o", str(out)]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 3 and "PX4's mission engine does not keep the plan's timing" in r.stderr
    assert "ardupilot-onboard" not in r.stderr and not out.exists()
    r = CliRunner().invoke(app, [*args, "--accept-timing", "--json"])
    assert r.exit_code == 0 and out.exists()
    assert json.loads(r.stdout)["predicted"]["engine"] == "PX4's mission engine"


def test_a_qgroundcontrol_px4_parameter_file_feeds_the_export_prediction(tmp_path):
    """`export --params` reads PX4's parameters as QGroundControl saves them; a vehicle with twice
    MPC_JERK_AUTO and MPC_ACC_HOR is predicted to keep the pace better."""
    from typer.testing import CliRunner

    from wyfiwyg_cli.cli import app
    from wyfiwyg_cli.export.param_file import read_param_file

    params = tmp_path / "px4.params"
    params.write_text("# Onboard parameters for Vehicle 1\n1\t1\tMPC_JERK_AUTO\t8.000000000000000000\t9\n"
                      "1\t1\tMPC_ACC_HOR\t6.0\t9\n1\t1\tNAV_ACC_RAD\t2.0\t9\n")
    assert read_param_file(params) == {"MPC_JERK_AUTO": 8.0, "MPC_ACC_HOR": 6.0, "NAV_ACC_RAD": 2.0}
    shot_file = _tight_shot(tmp_path)
    predicted = {}
    for name, extra in (("defaults", []), ("brisk", ["--params", str(params)])):
        out = tmp_path / f"{name}.plan"
        r = CliRunner().invoke(app, ["export", str(shot_file), "--format", "qgc-plan", "--firmware", "px4", "-o",
                                     str(out), "--accept-timing", "--json", *extra])
        assert r.exit_code == 0, r.stderr
        predicted[name] = json.loads(r.stdout)["predicted"]
    assert predicted["brisk"]["position_rms_m"] < predicted["defaults"]["position_rms_m"]


def test_a_waypoint_the_model_never_reaches_is_an_error_in_words():
    """Past a waypoint at speed while turning, PositionSmoothing's L1 point runs on along the leg: the
    model gives up on it (StuckError), and a fit meeting one says so (exit 3), not a traceback."""
    from wyfiwyg_cli.base.errors import ResultError
    from wyfiwyg_cli.export.px4_mission import engine_for
    from wyfiwyg_cli.export.waypoints import Waypoint, WaypointPlan
    from wyfiwyg_cli.mission.px4_engine import StuckError
    from wyfiwyg_cli.mission.px4_engine import flight as engine_flight

    legs = [Leg([20, 0, 10], 5.0), Leg([40, 0, 10], 5.0)]
    real = engine_flight.STUCK_S
    try:
        engine_flight.STUCK_S = -10.0  # no time at all for the first waypoint
        with pytest.raises(StuckError):
            fly([0, 0, 10], legs, Px4Params())
        wps = [Waypoint(0.0, np.array([0.0, 0, 10]), 0.0, 0.0, 0.0),
               Waypoint(4.0, np.array([20.0, 0, 10]), 5.0, 0.0, 0.0)]
        with pytest.raises(ResultError, match="never reaches waypoint 1 .*fly --mode stream"):
            engine_for().fly_plan(WaypointPlan(wps, 0.0, 0.0, True), [5.0], [0.0], 0.1)
    finally:
        engine_flight.STUCK_S = real
