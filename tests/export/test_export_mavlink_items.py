"""Mission items per firmware: frames, parameters and order, checked against the waypoint plan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.export.test_export_common import ORIGIN, arc_trajectory
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import geodetic_to_enu
from wyfiwyg_cli.export import mavlink_items as mi
from wyfiwyg_cli.export.waypoints import choose_waypoints
from wyfiwyg_cli.mission.items import FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION


@pytest.fixture(scope="module")
def plan():
    return choose_waypoints(arc_trajectory())


def _cmds(items):
    return [it.command for it in items]


def test_ardupilot_items(plan):
    items = mi.mission_items(plan, ORIGIN, "ardupilot")
    assert items[0].command == mi.NAV_TAKEOFF and items[0].frame == FRAME_GLOBAL_RELATIVE_ALT
    assert items[0].z == pytest.approx(20.0)
    navs = [it for it in items if it.command == mi.NAV_WAYPOINT]
    assert len(navs) == len(plan.waypoints)
    for k, (it, w) in enumerate(zip(navs, plan.waypoints, strict=True)):
        assert it.frame == FRAME_GLOBAL_RELATIVE_ALT
        back = geodetic_to_enu(it.x, it.y, ORIGIN.alt + it.z, ORIGIN)
        assert np.allclose(back, w.position, atol=1e-6)
        assert it.params[0] == pytest.approx(w.hold_s if k else 0.0)
        assert it.params[3] == pytest.approx(w.heading_deg % 360, abs=5e-4)
    # the vehicle settles at the first waypoint, then the shot starts: recording, then its first hold (filmed)
    first = _cmds(items).index(mi.NAV_WAYPOINT)
    assert _cmds(items)[first + 1 : first + 4] == [mi.NAV_DELAY, mi.VIDEO_START_CAPTURE, mi.NAV_DELAY]
    assert items[first + 1].params == pytest.approx((mi.ARDUPILOT_SETTLE_S, -1, -1, -1))
    assert items[first + 3].params == pytest.approx((plan.waypoints[0].hold_s, -1, -1, -1))
    assert plan.waypoints[0].hold_s > 2.0
    for it in items:
        if it.command not in (mi.NAV_TAKEOFF, mi.NAV_WAYPOINT):
            assert it.frame == FRAME_MISSION
    assert _cmds(items).count(mi.VIDEO_START_CAPTURE) == 1 and _cmds(items)[-1] == mi.VIDEO_STOP_CAPTURE


def test_ardupilot_yaw_turns_over_the_leg(plan):
    items = mi.mission_items(plan, ORIGIN, "ardupilot")
    yaws = [it for it in items if it.command == mi.CONDITION_YAW]
    assert len(yaws) == len(plan.waypoints)
    for k in range(1, len(plan.waypoints)):
        prev, w = plan.waypoints[k - 1], plan.waypoints[k]
        leg = w.t - prev.t - prev.hold_s
        change = w.heading_deg - prev.heading_deg
        p1, rate, direction, relative = yaws[k].params
        assert p1 == pytest.approx(w.heading_deg % 360, abs=5e-4) and relative == 0
        assert rate * leg == pytest.approx(abs(change), abs=1e-4)
        assert direction == (1.0 if change >= 0 else -1.0)


def test_speed_and_gimbal_come_before_their_waypoint(plan):
    """AP_Mission runs the DO items between two NAV items as the later one starts (seen in ArduCopter
    SITL's log: "Reached command #2, Mission: 3 GimbalPitchYaw, Mission: 5 WP, Mission: 4 CondYaw")."""
    items = mi.mission_items(plan, ORIGIN, "ardupilot")
    nav_at = [i for i, it in enumerate(items) if it.command == mi.NAV_WAYPOINT]
    for k in range(1, len(plan.waypoints)):
        leg_items = items[nav_at[k - 1] + 1 : nav_at[k]]
        gimbal = [it for it in leg_items if it.command == mi.DO_GIMBAL_MANAGER_PITCHYAW]
        assert len(gimbal) == 1
        # pitch and yaw both set (ArduPilot ignores an angle target otherwise), flags 0: body frame
        assert gimbal[0].params[:2] == pytest.approx((plan.waypoints[k].gimbal_pitch_deg, 0.0))
        assert gimbal[0].x == 0
        speeds = [it for it in leg_items if it.command == mi.DO_CHANGE_SPEED]
        if speeds:
            assert speeds[0].params[:3] == pytest.approx((1.0, plan.waypoints[k].speed, -1.0))
    commanded = [it.params[1] for it in items if it.command == mi.DO_CHANGE_SPEED]
    assert len(commanded) >= 3


def test_px4_has_no_condition_yaw_or_spline(plan):
    items = mi.mission_items(plan, ORIGIN, "px4")
    assert mi.CONDITION_YAW not in _cmds(items) and 82 not in _cmds(items)
    assert _cmds(items).count(mi.NAV_WAYPOINT) == len(plan.waypoints)


def test_mount_option_and_end_actions(plan):
    items = mi.mission_items(plan, ORIGIN, "ardupilot", gimbal="mount", end="rtl")
    mounts = [it for it in items if it.command == mi.DO_MOUNT_CONTROL]
    assert len(mounts) == len(plan.waypoints) and all(m.z == 2 for m in mounts)
    assert items[-1].command == mi.NAV_RETURN_TO_LAUNCH and items[-1].frame == FRAME_MISSION
    land = mi.mission_items(plan, ORIGIN, "px4", gimbal="none", end="land", video=False)
    assert land[-1].command == mi.NAV_LAND and land[-1].z == 0.0
    assert not {mi.DO_GIMBAL_MANAGER_PITCHYAW, mi.VIDEO_START_CAPTURE} & set(_cmds(land))


def test_gimbal_rates_px4_nan_ardupilot_zero(plan):
    items = mi.mission_items(plan, ORIGIN, "px4")
    gimbal = next(it for it in items if it.command == mi.DO_GIMBAL_MANAGER_PITCHYAW)
    assert math.isnan(gimbal.params[2]) and math.isnan(gimbal.params[3])
    # ArduCopter refuses the whole mission at the first NaN (MAV_MISSION_INVALID_PARAM3)
    items = mi.mission_items(plan, ORIGIN, "ardupilot")
    assert all(math.isfinite(p) for it in items for p in it.params)
    gimbal = next(it for it in items if it.command == mi.DO_GIMBAL_MANAGER_PITCHYAW)
    assert gimbal.params[2:] == (0.0, 0.0)


def test_a_non_finite_position_is_never_an_item(plan):
    import dataclasses

    bad = dataclasses.replace(plan, waypoints=[*plan.waypoints[:-1], dataclasses.replace(
        plan.waypoints[-1], position=np.array([np.inf, 0.0, 10.0]))])
    with np.errstate(all="ignore"), pytest.raises(InputError, match="not finite"):
        mi.mission_items(bad, ORIGIN, "ardupilot")


@pytest.mark.parametrize("kwargs", [{"firmware": "inav"}, {"gimbal": "servo"}, {"end": "crash"}])
def test_bad_options(plan, kwargs):
    with pytest.raises(InputError):
        mi.mission_items(plan, ORIGIN, **({"firmware": "ardupilot"} | kwargs))
