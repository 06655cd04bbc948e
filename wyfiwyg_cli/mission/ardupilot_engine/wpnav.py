"""AC_PosControl (only the limits AC_WPNav sets and reads back) and AC_WPNav."""

from __future__ import annotations

from wyfiwyg_cli.mission.ardupilot_engine.f32 import _F0, _MAX, _MIN, F32, _is_negative, _is_positive, _is_zero, _v3
from wyfiwyg_cli.mission.ardupilot_engine.params import (
    WPNAV_ACCELERATION_CMSS,
    WPNAV_WP_RADIUS_MIN_CM,
    WPNAV_WP_SPEED_MIN_CMS,
    WpnavParams,
)
from wyfiwyg_cli.mission.ardupilot_engine.scurve import SEGMENTS_MAX, SCurve


class _PosControl:
    """The speed/accel limits of AC_PosControl that AC_WPNav sets and reads back (cm units)."""

    def __init__(self) -> None:
        # AC_PosControl.h constructor defaults (POSCONTROL_SPEED_MS etc.); overwritten by wp_and_spline_init_cm
        self.vel_max_ne_cms = F32(500.0)
        self.accel_max_ne_cmss = F32(100.0)
        self.vel_max_up_cms = F32(250.0)
        self.vel_max_down_cms = F32(-150.0)
        self.accel_max_u_cmss = F32(250.0)

    # AC_PosControl::set_max_speed_accel_NE_cm -> _m (the limits are stored in m, read back * 100)
    def set_max_speed_accel_NE_cm(self, speed_ne_cms, accel_ne_cmss) -> None:  # noqa: N802
        self.vel_max_ne_cms = (speed_ne_cms * 0.01) * 100.0
        self.accel_max_ne_cmss = (accel_ne_cmss * 0.01) * 100.0

    # AC_PosControl::set_max_speed_accel_U_cm -> _U_m
    def set_max_speed_accel_U_cm(self, speed_down_cms, speed_up_cms, accel_cmss) -> None:  # noqa: N802
        speed_down_ms = -abs(speed_down_cms * 0.01)  # ensure speed_down is always negative
        if _is_negative(speed_down_ms):
            self.vel_max_down_cms = speed_down_ms * 100.0
        if _is_positive(speed_up_cms * 0.01):
            self.vel_max_up_cms = (speed_up_cms * 0.01) * 100.0
        if _is_positive(accel_cmss * 0.01):
            self.accel_max_u_cmss = (accel_cmss * 0.01) * 100.0


class _WPNav:
    """AC_WPNav's straight-line waypoint state and update (NEU cm, float32)."""

    def __init__(self, params: WpnavParams) -> None:
        self.params = params
        # the AP_Float parameters
        self._wp_speed_cms = params.raw("WPNAV_SPEED")
        self._wp_radius_cm = params.raw("WPNAV_RADIUS")
        self._wp_speed_up_cms = params.raw("WPNAV_SPEED_UP")
        self._wp_speed_down_cms = params.raw("WPNAV_SPEED_DN")
        self._wp_accel_cmss = params.raw("WPNAV_ACCEL")
        self._wp_accel_z_cmss = params.raw("WPNAV_ACCEL_Z")
        self._wp_accel_c_cmss = params.raw("WPNAV_ACCEL_C")
        self.pos_control = _PosControl()
        self._wp_desired_speed_ne_cms = _F0
        self._scurve_jerk_max_msss = _F0
        self._scurve_snap_max_mssss = _F0
        self._scurve_prev_leg = SCurve()
        self._scurve_this_leg = SCurve()
        self._scurve_next_leg = SCurve()
        self._origin_neu_cm = (_F0, _F0, _F0)
        self._destination_neu_cm = (_F0, _F0, _F0)
        self._next_destination_neu_cm = (_F0, _F0, _F0)
        self.fast_waypoint = False
        self.reached_destination = False
        self.active = False  # is_active(): update_wpnav ran within the last 200 ms

    def get_wp_acceleration_cmss(self) -> F32:
        return self._wp_accel_cmss if _is_positive(self._wp_accel_cmss) else F32(WPNAV_ACCELERATION_CMSS)

    def get_corner_acceleration_cmss(self) -> F32:
        return self._wp_accel_c_cmss if _is_positive(self._wp_accel_c_cmss) else 2.0 * self.get_wp_acceleration_cmss()

    def get_default_speed_down_cms(self) -> F32:
        return abs(self._wp_speed_down_cms)

    # AC_WPNav::wp_and_spline_init_cm
    def wp_and_spline_init_cm(self, speed_cms, stopping_point_neu_cm) -> None:
        # check _wp_radius_cm and _wp_speed are reasonable
        self._wp_radius_cm = _MAX(self._wp_radius_cm, F32(WPNAV_WP_RADIUS_MIN_CM))
        self._wp_speed_cms = _MAX(self._wp_speed_cms, F32(WPNAV_WP_SPEED_MIN_CMS))
        # initialize the desired wp speed
        desired = speed_cms if _is_positive(speed_cms) else self._wp_speed_cms
        self._wp_desired_speed_ne_cms = _MAX(desired, F32(WPNAV_WP_SPEED_MIN_CMS))
        # initialise position controller speed and acceleration
        pc = self.pos_control
        pc.set_max_speed_accel_NE_cm(self._wp_desired_speed_ne_cms, self.get_wp_acceleration_cmss())
        pc.set_max_speed_accel_U_cm(-self.get_default_speed_down_cms(), self._wp_speed_up_cms, self._wp_accel_z_cmss)
        # calculate scurve jerk and jerk time (calc_scurve_jerk_and_snap, with the WPNAV_JERK <= 0 fallback)
        self._scurve_jerk_max_msss, self._scurve_snap_max_mssss = self.params.scurve_jerk_snap
        self._scurve_prev_leg.init()
        self._scurve_this_leg.init()
        self._scurve_next_leg.init()
        # (_track_dt_scalar = 1 and _offset_vel_cms = desired speed: the time scaling stays 1, see module docstring)
        self.reached_destination = True
        self.fast_waypoint = False
        self._origin_neu_cm = self._destination_neu_cm = _v3(stopping_point_neu_cm)
        self.active = True

    # AC_WPNav::set_speed_NE_cms (DO_CHANGE_SPEED, also in flight)
    def set_speed_NE_cms(self, speed_cms) -> None:  # noqa: N802
        # range check target speed and protect against divide by zero
        if speed_cms >= WPNAV_WP_SPEED_MIN_CMS and _is_positive(self._wp_desired_speed_ne_cms):
            # (_offset_vel_cms is rescaled by speed / desired, so vel_dt_scalar stays 1)
            self._wp_desired_speed_ne_cms = speed_cms
            self.pos_control.set_max_speed_accel_NE_cm(self._wp_desired_speed_ne_cms, self.get_wp_acceleration_cmss())
            self.update_track_with_speed_accel_limits()

    # AC_WPNav::update_track_with_speed_accel_limits - recalculate this and the next leg for the new speed
    def update_track_with_speed_accel_limits(self) -> None:
        pc = self.pos_control
        self._scurve_this_leg.set_speed_max(pc.vel_max_ne_cms, pc.vel_max_up_cms, pc.vel_max_down_cms)
        self._scurve_next_leg.set_speed_max(pc.vel_max_ne_cms, pc.vel_max_up_cms, pc.vel_max_down_cms)

    def _calculate_track(self, leg: SCurve, origin, destination) -> None:
        pc = self.pos_control
        leg.calculate_track(
            origin, destination,
            pc.vel_max_ne_cms, pc.vel_max_up_cms, pc.vel_max_down_cms,
            self.get_wp_acceleration_cmss(), self._wp_accel_z_cmss,
            self._scurve_snap_max_mssss * 100.0, self._scurve_jerk_max_msss * 100.0,
        )  # fmt: skip

    # AC_WPNav::set_wp_destination_NEU_cm (straight legs, same altitude frame)
    def set_wp_destination_NEU_cm(self, destination_neu_cm) -> None:  # noqa: N802
        # "re-initialise if previous destination has been interrupted": AUTO only sets a new destination
        # once the previous one is reached, so this cannot happen here
        assert self.active and self.reached_destination, "destination changed before the previous one was reached"
        self._scurve_prev_leg.init()
        # use previous destination as origin; store previous leg
        self._origin_neu_cm = self._destination_neu_cm
        self._scurve_prev_leg = self._scurve_this_leg.copy()
        self._destination_neu_cm = _v3(destination_neu_cm)
        if self.fast_waypoint and not self._scurve_next_leg.finished():
            # the next leg (already started in the corner blend, possibly re-speeded) becomes this leg
            self._scurve_this_leg = self._scurve_next_leg.copy()
        else:
            self._calculate_track(self._scurve_this_leg, self._origin_neu_cm, self._destination_neu_cm)
        self._scurve_next_leg.init()
        self._next_destination_neu_cm = (_F0, _F0, _F0)
        self.fast_waypoint = False  # default waypoint back to slow
        self.reached_destination = False

    # AC_WPNav::set_wp_destination_next_NEU_cm
    def set_wp_destination_next_NEU_cm(self, destination_neu_cm) -> None:  # noqa: N802
        self._calculate_track(self._scurve_next_leg, self._destination_neu_cm, _v3(destination_neu_cm))
        self.fast_waypoint = True  # next destination provided so fast waypoint
        self._next_destination_neu_cm = _v3(destination_neu_cm)

    # AC_WPNav::update_wpnav (the position controller update itself is not modelled)
    def update_wpnav(self, dt) -> None:
        self.advance_wp_target_along_track(dt)

    # AC_WPNav::advance_wp_target_along_track
    def advance_wp_target_along_track(self, dt, target: list | None = None) -> bool:
        """Move the target along the track by dt, with track_dt_scalar = vel_dt_scalar = 1 (nominal tracking).

        target, if given, is filled with [pos, vel, accel] (NEU cm) as passed to set_pos_vel_accel_NEU_cm.
        """
        if target is not None:
            target[:] = [*self._origin_neu_cm, _F0, _F0, _F0, _F0, _F0, _F0]
        # the s-curve time step is _track_dt_scalar * vel_dt_scalar * dt = dt
        s_finished = self._scurve_this_leg.advance_target_along_track(
            self._scurve_prev_leg, self._scurve_next_leg, self._wp_radius_cm, self.get_corner_acceleration_cmss(),
            self.fast_waypoint, dt, target,
        )  # fmt: skip
        # check if we've reached the waypoint
        if not self.reached_destination and s_finished:
            # "fast" waypoints are complete once the intermediate point reaches the destination; regular ones
            # also need the vehicle within WPNAV_RADIUS, true at once when it tracks the target
            self.reached_destination = True
        return True

    def target_at(self, delta) -> list:
        """The target [pos, vel, accel] (NEU cm) `delta` s after the last loop (the legs' times moved on by delta)."""
        delta = F32(delta)
        target = [*self._origin_neu_cm, _F0, _F0, _F0, _F0, _F0, _F0]
        prev, this, nxt = self._scurve_prev_leg, self._scurve_this_leg, self._scurve_next_leg
        if prev.num_segs == SEGMENTS_MAX:  # move_to_pos_vel_accel
            _, a, v, p = prev.get_jerk_accel_vel_pos_at_time(_MIN(prev.time + delta, prev.time_end()))
            prev._accumulate(target, p, v, a)
            target[0] -= prev.track[0]
            target[1] -= prev.track[1]
            target[2] -= prev.track[2]
        _, a, v, p = this.get_jerk_accel_vel_pos_at_time(_MIN(this.time + delta, this.time_end()))
        this._accumulate(target, p, v, a)
        if not _is_zero(nxt.time):  # the corner blend into the next leg has started
            _, a, v, p = nxt.get_jerk_accel_vel_pos_at_time(_MIN(nxt.time + delta, nxt.time_end()))
            nxt._accumulate(target, p, v, a)
        return target

    def this_leg_time_left(self) -> float:
        return float(self._scurve_this_leg.get_time_remaining())
