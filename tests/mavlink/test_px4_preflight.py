"""Preflight against PX4's own parameters, as PX4 SITL (SIH) reports them (tests/mav_peer.py
DEFAULT_PARAMS[PX4]): each check's pass, and its failure naming the parameter; the px4-sih profile."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from tests.mav_peer import DEFAULT_PARAMS, PX4, Peer
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.mavlink import preflight
from wyfiwyg_cli.mavlink.link import connect
from wyfiwyg_cli.mavlink.state import CAPABILITY_PARAMS, VehicleInfo, read_params, survey
from wyfiwyg_cli.mission import legs
from wyfiwyg_cli.shotfile.vehicle import PROFILES, G

pytestmark = [pytest.mark.usefixtures("fast_clock"), pytest.mark.timeout(60)]

EKF = (47.397742, 8.545594, 488.0)
SHOT = """version: 1
name: tiny
origin: {lat: %(lat).8f, lon: %(lon).8f, alt: %(alt).3f}
vehicle: %(vehicle)s
limits: {max_altitude: 40, max_distance: 60}
keyframes:
  - {name: a, position: [0, 0, 10], heading: 0, pitch: -10, time: 0}
  - {name: b, position: [6, 4, 10], heading: 20, pitch: -20, time: 4.5}
"""


# A gimbal that does not level itself: PX4 stabilises its pitch (the stream then locks the pitch to the
# horizon; with the SITL's own MNT_DO_STAB 0 it sends a self-levelling gimbal's angles: test_px4_stream.py).
STAB = {"MNT_DO_STAB": 3}


@pytest.fixture(scope="module")
def shot_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("px4") / "tiny.yaml"
    path.write_text(SHOT % {"lat": EKF[0], "lon": EKF[1], "alt": EKF[2], "vehicle": "px4-sih"})
    return path


def fly(*args):
    return CliRunner().invoke(app, ["fly", *map(str, args)])


def checks_of(r) -> dict:
    return {c["name"]: c for c in json.loads(r.stdout)["checks"]}


def test_survey_reads_px4s_parameters_in_batches_and_skips_what_it_lacks():
    with Peer(PX4, params={"MNT_TAU": None}) as peer:
        link = connect(peer.url, timeout=5)
        info = survey(link, Origin(*EKF))
        reads = list(peer.param_reads)
    px4 = DEFAULT_PARAMS[PX4]
    assert info.capabilities["MPC_TILTMAX_AIR"] == pytest.approx(math.radians(45))
    assert info.capabilities["MNT_MIN_PITCH"] == pytest.approx(math.radians(-45))
    assert info.capabilities["MNT_MODE_IN"] == 4 and info.capabilities["COM_OBL_RC_ACT"] == 0  # INT32, bytewise
    assert {k: v for k, v in info.capabilities.items() if k in ("MPC_ACC_HOR", "MPC_JERK_AUTO", "COM_OF_LOSS_T")} \
        == {k: px4[k] for k in ("MPC_ACC_HOR", "MPC_JERK_AUTO", "COM_OF_LOSS_T")}
    assert "MNT_TAU" not in info.capabilities
    # PX4 says PARAM_ERROR for a name it lacks: asked once, not three times
    assert reads.count("MNT_TAU") == 1 and reads.count("MPC_XY_VEL_MAX") == 1
    assert set(CAPABILITY_PARAMS["px4"]) - {"MNT_TAU"} <= set(info.capabilities)


def test_read_params_asks_again_for_what_went_unanswered():
    with Peer(PX4) as peer:
        link = connect(peer.url, timeout=5)
        values = read_params(link, ["MPC_XY_VEL_MAX", "NO_SUCH_PARAM", "MNT_MODE_OUT"], timeout=0.3)
    assert values == {"MPC_XY_VEL_MAX": 12.0, "MNT_MODE_OUT": 0.0}


def test_a_px4_stream_passes_naming_what_it_was_judged_by(shot_file, tmp_path):
    record = tmp_path / "params.json"
    with Peer(PX4, params=STAB, position=(0.0, 0.0, -10.0)) as peer:
        r = fly(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--json",
                "--param-record", record)
        tau = peer.params["MNT_TAU"]
    assert r.exit_code == 0, r.stderr
    limits = checks_of(r)["vehicle limits"]["detail"]
    for words in ("(MPC_TILTMAX_AIR)", "(MC_YAWRATE_MAX)", "MNT_MODE_IN 4 (MAVLink gimbal v2)",
                  "MNT_DO_STAB 3: the angles go locked to the horizon where PX4 stabilises them, the yaw from the nose",
                  "gimbal pitch -20..-10 within -45..45 deg (MNT_MIN_PITCH, MNT_MAX_PITCH)",
                  "within -180..180 deg (MNT_RANGE_YAW)",
                  "MNT_TAU 0.3 s: sent that much ahead"):
        assert words in limits
    loss = checks_of(r)["offboard loss"]
    assert loss["status"] == "pass"
    assert "COM_OF_LOSS_T 1 s without a setpoint, then COM_OBL_RC_ACT 0 (Position)" in loss["detail"]
    assert "--link-timeout 3 s" in loss["detail"]
    # the AUX output's filter is the user's: it is led, not switched off
    assert tau == pytest.approx(0.3)


@pytest.mark.parametrize(("params", "check", "words"), [
    ({"MPC_TILTMAX_AIR": 5.0}, "vehicle limits", "> 5.0 deg (MPC_TILTMAX_AIR)"),
    ({"MC_YAWRATE_MAX": 2.0}, "vehicle limits", "> 2 deg/s (MC_YAWRATE_MAX)"),
    ({"MNT_MIN_PITCH": -15.0}, "vehicle limits", "gimbal pitch -20..-10 outside -15..45 deg (MNT_MIN_PITCH, "),
    ({"MNT_MODE_IN": -1}, "vehicle limits", "MNT_MODE_IN -1 (disabled): PX4 takes none of fly's gimbal commands"),
    ({"MNT_MODE_IN": 1}, "vehicle limits", "set MNT_MODE_IN 4 (MAVLink gimbal protocol v2"),
    ({"MPC_XY_VEL_MAX": 0.5}, "speeds", "(MPC_XY_VEL_MAX)"),
    ({"COM_OF_LOSS_T": 0.1}, "offboard loss", "a late setpoint or two would trip it (COM_OF_LOSS_T >= 0.30 s"),
])
def test_a_px4_stream_beyond_the_vehicle_fails_naming_the_parameter(shot_file, params, check, words):
    with Peer(PX4, params={**STAB, **params}) as peer:
        r = fly(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--json")
        sent = list(peer.setpoints)
    assert r.exit_code == 3
    detail = checks_of(r)[check]
    assert detail["status"] == "fail" and words in detail["detail"] and next(iter(params)) in detail["detail"]
    assert not sent


def test_gimbal_none_flies_no_camera_angles_whatever_the_gimbal_module(shot_file):
    with Peer(PX4, params={"MNT_MODE_IN": -1}, position=(0.0, 0.0, -10.0)) as peer:
        r = fly(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--json", "--gimbal", "none")
        gimbal, setpoints = list(peer.gimbal), list(peer.setpoints)
        configured = [c for c in peer.commands if c.msg.command == 1001]
    assert r.exit_code == 0, r.stderr
    assert not configured  # the gimbal manager is left to whoever has it
    assert "the camera's angles are not flown (--gimbal none)" in checks_of(r)["vehicle limits"]["detail"]
    assert setpoints and not gimbal and "MNT_TAU" not in json.loads(r.stdout).get("params_set", {})


def test_mnt_mode_in_auto_takes_the_commands_too(shot_file):
    with Peer(PX4, params={**STAB, "MNT_MODE_IN": 0}) as peer:
        r = fly(shot_file, "--connect", peer.url, "--mode", "stream", "--json")
    limits = checks_of(r)["vehicle limits"]
    assert limits["status"] == "pass" and "MNT_MODE_IN 0 (RC or MAVLink gimbal v2)" in limits["detail"]


def test_a_px4_mission_is_judged_by_its_engines_limits(tmp_path):
    shot_file = tmp_path / "brisk.yaml"  # the default profile, its jerk unbounded
    shot_file.write_text(SHOT % {"lat": EKF[0], "lon": EKF[1], "alt": EKF[2], "vehicle": "default"})
    with Peer(PX4) as peer:
        r = fly(shot_file, "--connect", peer.url, "--json")
    assert r.exit_code == 3
    mission = checks_of(r)["mission limits"]
    assert mission["status"] == "fail"
    assert "horizontal jerk 4.3 > 4.0 m/s^3 (MPC_JERK_AUTO)" in mission["detail"]
    assert "fly --mode stream keeps the plan's timing" in mission["detail"] and "--accept-timing" in mission["detail"]
    with Peer(PX4) as peer:
        r = fly(shot_file, "--connect", peer.url, "--json", "--accept-timing")
    assert r.exit_code == 0, r.stderr
    assert "accepted (--accept-timing)" in checks_of(r)["mission limits"]["detail"]
    roomy = {"MPC_ACC_HOR": 10.0, "MPC_JERK_AUTO": 20.0, "MPC_YAWRAUTO_ACC": 720.0, "MPC_ACC_UP_MAX": 10.0,
             "MPC_ACC_DOWN_MAX": 10.0}
    with Peer(PX4, params=roomy) as peer:  # (the engine's predicted timing is judged on its own: accepted)
        r = fly(shot_file, "--connect", peer.url, "--json", "--accept-timing")
    assert r.exit_code == 0, r.stderr
    passed = checks_of(r)["mission limits"]
    assert passed["status"] == "pass"
    for words in ("(MPC_ACC_HOR)", "(MPC_JERK_AUTO)", "(MPC_YAWRAUTO_MAX)", "(MPC_Z_V_AUTO_UP)",
                  "from take-off to the first waypoint at 5 m/s (MPC_XY_CRUISE)",
                  "a waypoint counts as reached within 2 m (NAV_ACC_RAD)"):
        assert words in passed["detail"]


# ---- the gimbal's lag (PX4's AUX output: a first-order filter of MNT_TAU)


def _ramp(rate_dps: float, hz: float = 20.0, duration: float = 6.0) -> legs.Setpoints:
    t = np.arange(0.0, duration, 1 / hz)
    z = np.zeros((len(t), 3))
    pitch = -np.radians(np.minimum(rate_dps * t, 40.0))
    return legs.Setpoints(t, z, z, z, np.zeros(len(t)), pitch, np.zeros(len(t)), [("shot", 0.0, duration)])


def _px4_info(**params) -> VehicleInfo:
    scale = CAPABILITY_PARAMS["px4"]
    cap = {k: v * scale[k] for k, v in {**DEFAULT_PARAMS[PX4], **STAB, **params}.items() if k in scale}
    return VehicleInfo("px4", False, None, None, None, capabilities=cap)


def test_a_gimbal_device_keeps_its_own_range():
    check = preflight._capabilities(_ramp(1.0), _px4_info(MNT_MODE_OUT=2, MNT_MIN_PITCH=0.0, MNT_DO_STAB=0), "stream",
                                    {})
    assert check.status == "pass" and "MNT_MODE_OUT 2: the angles go to a gimbal device" in check.detail


# ---- the px4-sih profile: PX4 SITL's defaults


def test_the_px4_sih_profile_is_the_sitls_defaults():
    v, p = PROFILES["px4-sih"], DEFAULT_PARAMS[PX4]
    assert v.mass == 1.0 and v.drag == 1.0  # SIH_MASS 1 kg, SIH_KDV 1 N s/m
    assert (v.max_horizontal_speed, v.max_ascent_speed, v.max_descent_speed) == \
        (p["MPC_XY_VEL_MAX"], p["MPC_Z_VEL_MAX_UP"], p["MPC_Z_VEL_MAX_DN"])
    assert v.max_horizontal_force / (v.mass * G) == pytest.approx(0.8 * math.tan(math.radians(p["MPC_TILTMAX_AIR"])))
    assert v.max_thrust / v.mass - G == pytest.approx(p["MPC_ACC_UP_MAX"])
    assert G - v.min_thrust / v.mass == pytest.approx(p["MPC_ACC_DOWN_MAX"])
    assert v.max_horizontal_jerk == v.max_vertical_jerk == p["MPC_JERK_AUTO"]
    assert math.degrees(v.max_yaw_rate) == pytest.approx(p["MPC_YAWRAUTO_MAX"])
    assert np.degrees(v.gimbal_pitch_range) == pytest.approx([p["MNT_MIN_PITCH"], p["MNT_MAX_PITCH"]])
    assert np.degrees(v.gimbal_yaw_range) == pytest.approx([-p["MNT_RANGE_YAW"] / 2, p["MNT_RANGE_YAW"] / 2])
    assert v.cruise_speed == p["MPC_XY_CRUISE"]
