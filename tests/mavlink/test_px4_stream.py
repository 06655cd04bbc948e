"""What a stream feeds PX4 beyond the plan's own setpoints, each found on PX4's SITL (SIH): the drag
and the attitude loop's lag fed forward, every setpoint sent half a period ahead (PX4 holds it until
the next), and the gimbal's angles as its manager takes them (MNT_DO_STAB, MNT_TAU)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wyfiwyg_cli.mavlink import gimbal
from wyfiwyg_cli.mavlink.stream import PX4_TILT_LAG_S, VehicleFeed
from wyfiwyg_cli.mission import legs
from wyfiwyg_cli.recordings.angles import BODY, HEADING, quaternion_yaw_pitch
from wyfiwyg_cli.recordings.ulog import _commanded_gimbal


def ramp(rate_hz=10.0, duration=4.0) -> legs.Setpoints:
    """East at 2 m/s then braking, climbing 0.5 m/s; camera pitch and pan turning at 0.1 rad/s."""
    t = np.arange(0.0, duration + 1e-9, 1.0 / rate_hz)
    v = np.column_stack([2.0 - 0.25 * t, np.zeros_like(t), np.full_like(t, 0.5)])
    p = np.column_stack([2.0 * t - 0.125 * t ** 2, np.zeros_like(t), 10 + 0.5 * t])
    a = np.column_stack([np.full_like(t, -0.25), np.zeros_like(t), np.zeros_like(t)])
    return legs.Setpoints(t, p, v, a, np.full_like(t, 0.5), -0.3 + 0.1 * t, 0.1 * t, [("shot", 0.0, duration)])


def test_px4_feed_holds_the_drag_in_three_axes_and_leads_the_tilt_by_one_over_mc_roll_p():
    sp = ramp()
    feed = VehicleFeed.px4(1.0, {"MC_ROLL_P": 5.0, "MC_PITCH_P": 5.0})
    assert feed.tilt_lag_s == pytest.approx(0.2) and feed.held
    position, velocity, acc = feed.motion(sp)
    half = 0.05  # half of the 10 Hz period: PX4 flies each setpoint until the next
    k = 10
    later = sp.t[k] + half
    assert position[k, 0] == pytest.approx(2.0 * later - 0.125 * later ** 2, abs=1e-3)  # linear between samples
    assert velocity[k, 0] == pytest.approx(2.0 - 0.25 * later)
    # The horizontal acceleration as it will be 0.2 s (tilt) + 0.05 s later, the drag included.
    assert acc[k, 0] == pytest.approx(-0.25 + (2.0 - 0.25 * (sp.t[k] + 0.25)))
    assert acc[k, 2] == pytest.approx(0.5)  # the climb's drag, vertically: SIH's drag is three-dimensional
    assert VehicleFeed.px4(0.0, {}).tilt_lag_s == PX4_TILT_LAG_S


def test_ardupilot_feed_sends_the_plan_as_it_is():
    sp = ramp()
    position, velocity, acc = VehicleFeed().motion(sp)
    assert np.array_equal(position, sp.position) and np.array_equal(velocity, sp.velocity)
    assert np.array_equal(acc, sp.acceleration)


@pytest.mark.parametrize(("stab", "flags"), [(0, 0), (1, 4 | 8), (2, 0), (3, 8), (None, 0)])
def test_px4_gimbal_locks_the_roll_and_pitch_px4_stabilises_and_never_the_yaw(stab, flags):
    sp = ramp()
    g = gimbal.px4(sp, stab, 0.0)
    assert g.flags == flags and g.attitude
    k = 10
    later = sp.t[k] + 0.05
    expected_yaw = 0.1 * later  # from the nose: PX4 wraps no locked yaw (see mavlink/gimbal.py)
    yaw, pitch = quaternion_yaw_pitch(g.quaternions()[k:k + 1])
    assert float(pitch[0]) == pytest.approx(-0.3 + 0.1 * later)
    assert float(yaw[0]) == pytest.approx(expected_yaw)


def test_px4_gimbal_is_sent_ahead_by_its_filter_constant():
    sp = ramp()
    g = gimbal.px4(sp, 0, None)  # MNT_TAU unknown: PX4's default 0.3 s
    assert g.pitch[10] == pytest.approx(-0.3 + 0.1 * (1.0 + 0.3 + 0.05))
    assert g.pitch[-1] == pytest.approx(sp.gimbal_pitch_rad[-1])  # the last angle held, not extrapolated


def test_ardupilot_gimbal_is_unchanged_earth_locked_pitchyaw():
    sp = ramp()
    g = gimbal.ardupilot(sp)
    assert g.flags == 4 | 8 | 16 and not g.attitude
    assert g.yaw[10] == pytest.approx(0.5 + 0.1)


def test_what_px4_commanded_an_aux_gimbal_is_read_back_in_its_frame():
    controls = {"timestamp": np.array([1e6, 2e6]), "control[0]": np.zeros(2),
                "control[1]": np.array([-0.5, 0.5]), "control[2]": np.array([0.25, -0.25])}
    g = _commanded_gimbal(controls, {"MNT_MIN_PITCH": -60.0, "MNT_MAX_PITCH": 20.0, "MNT_RANGE_YAW": 360.0})
    yaw, pitch = quaternion_yaw_pitch(g.q)
    assert np.degrees(pitch) == pytest.approx([-30.0, 10.0])
    assert np.degrees(yaw) == pytest.approx([45.0, -45.0])
    assert (g.frame == HEADING).all() and "MNT_DO_STAB 0" in g.what
    stabilised = _commanded_gimbal(controls, {"MNT_DO_STAB": 1})
    assert (stabilised.frame == BODY).all()
    assert math.degrees(quaternion_yaw_pitch(stabilised.q)[1][0]) == pytest.approx(-22.5)  # default -45 deg


class _Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _attitude(boot_s: float):
    from types import SimpleNamespace

    return SimpleNamespace(time_boot_ms=int(round(boot_s * 1000)))


def test_the_stream_keeps_the_vehicles_clock(monkeypatch):
    """A simulator at 0.99 of real time sees the plan's seconds as its own, not the wall's."""
    from types import SimpleNamespace

    from wyfiwyg_cli.base import clock
    from wyfiwyg_cli.mavlink.stream import VehicleTime

    now = _Clock()
    monkeypatch.setattr(clock, "monotonic", now)
    link = SimpleNamespace(latest={}, received={})

    def vehicle_says(boot_s):
        link.latest["ATTITUDE"], link.received["ATTITUDE"] = _attitude(boot_s), now.t

    vehicle_says(50.0)
    vt = VehicleTime(link)
    for _ in range(100):  # 10 s of wall time, 9.9 s of the vehicle's
        now.t += 0.1
        vehicle_says(50.0 + 0.99 * (now.t - 100.0))
    assert vt.elapsed() == pytest.approx(9.9, abs=1e-3)
    now.t += 0.05  # between two messages: moved on by the wall clock
    assert vt.elapsed() == pytest.approx(9.95, abs=1e-3)
    vehicle_says(50.0 + 0.99 * (now.t - 100.0) - 0.02)  # a late one: time does not go back
    assert vt.elapsed() == pytest.approx(9.95, abs=1e-3)
    vehicle_says(1.0)  # rebooted: its new clock is not ours, the wall clock goes on
    now.t += 0.1
    assert vt.elapsed() == pytest.approx(10.05, abs=2e-2)
    link.latest.clear()
    now.t += 2.0  # nothing from the vehicle: the wall clock
    assert vt.elapsed() == pytest.approx(12.05, abs=2e-2)
