"""ModeAuto and AP_Mission for a mission of NAV_WAYPOINTs, each optionally preceded by a
DO_CHANGE_SPEED."""

from __future__ import annotations

import math

from wyfiwyg_cli.mission.ardupilot_engine.f32 import _F0, F32, _is_positive
from wyfiwyg_cli.mission.ardupilot_engine.wpnav import _WPNav


class _ModeAuto:
    def __init__(self, wp_nav: _WPNav, start_neu_cm, dests_neu_cm, speeds, holds, loop_rate_hz: float) -> None:
        self.wp_nav = wp_nav
        self.start_neu_cm = start_neu_cm
        self.dests = dests_neu_cm
        self.speeds = speeds
        self.holds = holds
        self.loop_rate_hz = loop_rate_hz
        self.cmd = -1  # index of the running NAV_WAYPOINT; -1 before the mission starts
        self.complete = False
        self.loiter_tick: int | None = None  # ArduPilot's `loiter_time == 0` means "timer not started"
        self.loiter_time_max = 0.0
        self.desired_speed_override_xy = _F0
        n = len(dests_neu_cm)
        self.arrival = [math.nan] * n
        self.hold_end = [math.nan] * n

    # AP_Mission::update (called first in ModeAuto::run)
    def update(self, tick: int) -> None:
        if self.complete:
            return
        if self.cmd < 0:
            self._advance_current_nav_cmd()
        elif self.verify_nav_wp(tick):
            self.hold_end[self.cmd] = tick / self.loop_rate_hz
            self._advance_current_nav_cmd()

    # AP_Mission::advance_current_nav_cmd: the do-command stored after the completed NAV_WAYPOINT (this leg's
    # DO_CHANGE_SPEED) is started first, then the next NAV_WAYPOINT, in the same loop
    def _advance_current_nav_cmd(self) -> None:
        k = self.cmd + 1
        if k >= len(self.dests):
            self.complete = True  # AP_Mission::complete()
            return
        if self.speeds[k] is not None:
            self.do_change_speed(self.speeds[k])
        self.cmd = k
        self.do_nav_wp(k)

    # ModeAuto::do_change_speed (SPEED_TYPE_GROUNDSPEED)
    def do_change_speed(self, target_ms: float) -> None:
        target_ms = F32(target_ms)
        if target_ms > 0:
            self.wp_nav.set_speed_NE_cms(target_ms * 100.0)
            self.desired_speed_override_xy = target_ms

    # ModeAuto::do_nav_wp
    def do_nav_wp(self, k: int) -> None:
        self.wp_start(self.dests[k])
        self.loiter_tick = None  # remember the time after we reach or pass the WP
        self.loiter_time_max = self.holds[k]  # cmd.p1, the delay in seconds
        self.set_next_wp(k)

    # ModeAuto::wp_start
    def wp_start(self, dest_neu_cm) -> None:
        if not self.wp_nav.active:
            override = self.desired_speed_override_xy
            des_speed_xy_cm = override * 100.0 if _is_positive(override) else _F0
            self.wp_nav.wp_and_spline_init_cm(des_speed_xy_cm, self.start_neu_cm)
        self.wp_nav.set_wp_destination_NEU_cm(dest_neu_cm)

    # ModeAuto::set_next_wp
    def set_next_wp(self, k: int) -> None:
        # do not add next wp if current command has a delay meaning the vehicle will stop at the destination
        if self.holds[k] > 0:
            return
        # do not add next wp if there are no more navigation commands
        if k + 1 >= len(self.dests):
            return
        # the next command is a NAV_WAYPOINT: blend into it
        self.wp_nav.set_wp_destination_next_NEU_cm(self.dests[k + 1])

    # ModeAuto::verify_nav_wp
    def verify_nav_wp(self, tick: int) -> bool:
        # check if we have reached the waypoint
        if not self.wp_nav.reached_destination:
            return False
        # start timer if necessary
        if self.loiter_tick is None:
            self.loiter_tick = tick
            self.arrival[self.cmd] = tick / self.loop_rate_hz
        # ((millis() - loiter_time) / 1000) >= loiter_time_max, the hold taken as given (not floored to seconds)
        return (tick - self.loiter_tick) / self.loop_rate_hz >= self.loiter_time_max - 1e-9
