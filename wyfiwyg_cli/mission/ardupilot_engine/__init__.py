"""Model of the position target ArduCopter 4.7 produces flying straight NAV_WAYPOINTs in AUTO.

This is a port of the parts of ArduPilot that decide where the position *target* is at each loop
(not how well the vehicle tracks it), so that a mission can be timed before it is flown:

- ``AP_Math/SCurve.cpp``: the jerk-limited straight-line path of one leg and the blending of two legs
  at a corner (``calculate_track``, ``calculate_path``, ``set_speed_max``, ``set_origin_speed_max``,
  ``set_destination_speed_max``, ``advance_target_along_track``, ``move_from_pos_vel_accel``,
  ``move_to_pos_vel_accel``, ``get_jerk_accel_vel_pos_at_time`` and the segment builders), plus
  ``AP_Math/control.cpp`` ``kinematic_limit``.
- ``AC_WPNav/AC_WPNav.cpp``: ``wp_and_spline_init_cm``, ``set_speed_NE_cms``, ``set_wp_destination_NEU_cm``,
  ``set_wp_destination_next_NEU_cm``, ``advance_wp_target_along_track``, ``update_track_with_speed_accel_limits``,
  ``calc_scurve_jerk_and_snap``, ``get_wp_acceleration_cmss`` and ``get_corner_acceleration_cmss``.
- ``ArduCopter/mode_auto.cpp`` and ``AP_Mission/AP_Mission.cpp``: ``do_nav_wp``, ``wp_start``, ``set_next_wp``,
  ``verify_nav_wp``, ``do_change_speed`` and the order in which ``AP_Mission::update`` /
  ``advance_current_nav_cmd`` run them (a DO_CHANGE_SPEED stored between two NAV_WAYPOINTs is started in
  the same loop as the second waypoint's ``do_nav_wp``, just before it).

Each loop of the model is one ArduCopter main loop (``SCHED_LOOP_RATE``, 400 Hz by default):
``mission.update()`` then ``wp_nav->update_wpnav()``, as in ``ModeAuto::run`` / ``ModeAuto::wp_run``.

Arithmetic is float32 like ArduPilot's (numpy float32 scalars, the C++ operation order kept, libm's powf),
because it shows: a stopping leg is "finished" when ``position_sq >= track.length_squared()`` in float32,
and near the end the position creeps up to the track length more slowly than float32 resolves, so legs end
0 to 0.2 s before their analytic end depending on rounding.  Checked by swapping this SCurve for
ArduPilot's SCurve.cpp compiled from the 4.7 source with the SITL flags (same AC_WPNav/mission logic
around it): identical targets and waypoint loops on 160 random missions (corners, collinear and vertical
legs, tiny and zero-length legs, holds, in-flight speed changes, non-default WPNAV_/ATC_ parameters).
(sin/cos are the double results rounded to float32; glibc's sinf differs by one ulp in ~1% of arguments,
which practically never changes a rounded position. Vector lengths follow SITL, where AP_Math's norm() is
double; boards without a double FPU round a few values differently.)

Simplifications (the nominal case):

- The vehicle is assumed to track the target exactly, so ``advance_wp_target_along_track``'s
  ``track_dt_scalar`` (which slows the target when the vehicle lags behind it) is 1, the terrain/pause
  ``vel_dt_scalar`` (``_offset_vel_cms / _wp_desired_speed_ne_cms``) is 1 and the "within WPNAV_RADIUS"
  test for stopping waypoints passes as soon as the s-curve has finished.
  ``set_speed_NE_cms`` rescales ``_offset_vel_cms`` together with the desired speed, so a speed change
  keeps that ratio at 1.
- No terrain following, no splines, no object avoidance, no pause, altitudes above the EKF origin, only
  ground speed changes (no DO_CHANGE_SPEED of the climb/descent rate).
- Output samples are taken every ``dt`` from the loop state; between two loops the legs' times are
  advanced by the fraction of a loop (ArduPilot holds the target for that fraction).

What ArduPilot does after a waypoint that is not followed by a NAV_WAYPOINT (``ModeAuto::set_next_wp``):
NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME and NAV_PAYLOAD_PLACE are blended into like a waypoint
(``set_wp_destination_next_loc``); NAV_SPLINE_WAYPOINT blends into a spline; everything else (NAV_DELAY,
LAND, RTL, TAKEOFF, LOITER_TURNS, ...) makes the vehicle stop at the waypoint, which is then reached when
its s-curve has finished and the vehicle is within WPNAV_RADIUS.  A waypoint whose param1 delay is > 0 also
stops (set_next_wp returns before looking at the next item).  During a NAV_DELAY the submode stays WP, so
the target simply stays at the waypoint until the delay has run out.

Frames: the public API is ENU metres (east, north, up); internally everything is NEU centimetres as in
AC_WPNav (x north, y east, z up).  SCurve is unit agnostic; it is fed cm as ArduPilot does.
"""

from wyfiwyg_cli.mission.ardupilot_engine.f32 import ArduPilotInternalError
from wyfiwyg_cli.mission.ardupilot_engine.flight import EngineFlight, fly
from wyfiwyg_cli.mission.ardupilot_engine.params import WpnavParams
from wyfiwyg_cli.mission.ardupilot_engine.scurve import SCurve

__all__ = ["ArduPilotInternalError", "EngineFlight", "SCurve", "WpnavParams", "fly"]
