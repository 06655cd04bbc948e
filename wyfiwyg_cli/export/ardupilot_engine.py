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

from __future__ import annotations

import ctypes
import ctypes.util
import math
import warnings
from bisect import bisect_right
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

__all__ = ["ArduPilotInternalError", "EngineFlight", "SCurve", "WpnavParams", "fly"]

# ---------------------------------------------------------------------------------------------------
# float32 arithmetic and AP_Math helpers (AP_Math.h, AP_Math.cpp, vector2/3, control.cpp)
# ---------------------------------------------------------------------------------------------------

# np.float32 scalars keep float32 through arithmetic; Python float literals adapt to them (NEP 50), which
# matches ArduPilot's -fsingle-precision-constant build.
F32 = np.float32
_F0 = F32(0.0)
FLT_EPSILON = 1.1920928955078125e-07
M_PI = F32(math.pi)
GRAVITY_MSS = F32(9.80665)  # AP_Math/definitions.h
DEG_TO_RAD = M_PI / F32(180.0)  # (M_PI / 180.0f)
CDEG_TO_RAD = M_PI / F32(18000.0)  # (M_PI / 18000.0f)


_C_POWF: list = []  # [libm's powf or None], loaded on first use


def _load_powf():
    for name in ("libm.so.6", ctypes.util.find_library("m")):
        if name is None:
            continue
        try:
            powf = ctypes.CDLL(name).powf
        except (OSError, AttributeError):
            continue
        powf.restype = ctypes.c_float
        powf.argtypes = [ctypes.c_float, ctypes.c_float]
        return powf
    return None


def _powf(x, y) -> F32:
    """C powf: libm's own when it can be loaded (bit-exact with ArduPilot), else the double pow rounded."""
    if not _C_POWF:
        _C_POWF.append(_load_powf())
    if _C_POWF[0] is not None:
        return F32(_C_POWF[0](float(x), float(F32(y))))
    try:
        return F32(math.pow(float(x), float(F32(y))))
    except ValueError:  # negative base, non-integer exponent: NaN in C
        return F32(math.nan)
    except OverflowError:
        return F32(math.inf)


def _sinf(x) -> F32:
    return F32(math.sin(float(x)))


def _cosf(x) -> F32:
    return F32(math.cos(float(x)))


def _sqrt_f32(x) -> F32:
    # sqrtf / the double sqrt of ArduPilot's norm() rounded back to float: both are the correctly rounded root
    return F32(math.sqrt(float(x)))


class ArduPilotInternalError(RuntimeWarning):
    """Warned where ArduPilot would call INTERNAL_ERROR (the path is then left zero length, as there)."""


def _internal_error(msg: str) -> None:
    warnings.warn(msg, ArduPilotInternalError, stacklevel=3)


def _is_zero(x) -> bool:
    return abs(x) < FLT_EPSILON


def _is_positive(x) -> bool:
    return x >= FLT_EPSILON


def _is_negative(x) -> bool:
    return x <= -FLT_EPSILON


def _is_equal(a, b) -> bool:
    return abs(a - b) < FLT_EPSILON


def _MIN(a, b):  # noqa: N802 - AP_Math's MIN: `one < two ? one : two` (so a NaN second argument wins)
    return a if a < b else b


def _MAX(a, b):  # noqa: N802 - AP_Math's MAX: `one > two ? one : two`
    return a if a > b else b


def _safe_sqrt(x) -> F32:
    # isgreaterequal(val, 0) is false for NaN
    return _sqrt_f32(x) if x >= 0.0 else _F0


def _is_finite(x) -> bool:
    return math.isfinite(float(x))


# Vector3f / Vector2f as tuples of float32.  On SITL (and double-FPU boards) norm() is
# sqrt(double(sq(x) + sq(y, z))) with sq(y, z) summed in float, hence the mixed precision below.


def _v3_length(v) -> F32:
    x, y, z = v
    return _sqrt_f32(float(x * x) + float(y * y + z * z))


def _v3_length_squared(v) -> F32:
    x, y, z = v
    return x * x + y * y + z * z


def _v2_length(x, y) -> F32:
    return _sqrt_f32(x * x + y * y)


def _v3_is_zero(v) -> bool:
    return _is_zero(v[0]) and _is_zero(v[1]) and _is_zero(v[2])


def _v3(v) -> tuple[F32, F32, F32]:
    return (F32(v[0]), F32(v[1]), F32(v[2]))


def _kinematic_limit(direction, max_xy, max_z_pos, max_z_neg) -> F32:
    """AP_Math/control.cpp kinematic_limit: the speed/accel limit along a 3D direction."""
    if _is_zero(_v3_length_squared(direction)) or _is_zero(max_xy) or _is_zero(max_z_pos) or _is_zero(max_z_neg):
        return _F0
    max_xy = abs(max_xy)
    max_z_pos = abs(max_z_pos)
    max_z_neg = abs(max_z_neg)
    n = _v3_length(direction)  # direction.normalize()
    dx, dy, dz = direction[0] / n, direction[1] / n, direction[2] / n
    xy_length = _v2_length(dx, dy)
    if _is_zero(xy_length):
        # Pure vertical motion
        return max_z_pos if _is_positive(dz) else max_z_neg
    if _is_zero(dz):
        # Pure horizontal motion
        return max_xy
    slope = dz / xy_length
    if _is_positive(slope):
        if abs(slope) < max_z_pos / max_xy:
            return max_xy / xy_length
        return abs(max_z_pos / dz)
    if abs(slope) < max_z_neg / max_xy:
        return max_xy / xy_length
    return abs(max_z_neg / dz)


# ---------------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------------

# ArduPilot name -> (field, divisor from the raw unit to the field's unit), defaults from the source:
#   AC_WPNav.cpp AP_GROUPINFO: SPEED 1000 cm/s, RADIUS 200 cm, SPEED_UP 250 cm/s, SPEED_DN 150 cm/s,
#     ACCEL WPNAV_ACCELERATION = 250 cm/s/s (AC_WPNav.h), ACCEL_Z 100 cm/s/s, JERK 1.0 m/s/s/s, ACCEL_C 0
#   AC_AttitudeControl.cpp: RATE_R_MAX / RATE_P_MAX 0 deg/s, ACCEL_R_MAX / ACCEL_P_MAX
#     AC_ATTITUDE_CONTROL_ACCEL_RP_MAX_DEFAULT_CDSS = 110000 cdeg/s/s (AC_AttitudeControl.h), INPUT_TC 0.15 s
#   AP_Scheduler.cpp: SCHED_LOOP_RATE 400 Hz for Copter
_PARAMS: dict[str, tuple[str, float]] = {
    "WPNAV_SPEED": ("speed_xy", 100.0),
    "WPNAV_SPEED_UP": ("speed_up", 100.0),
    "WPNAV_SPEED_DN": ("speed_down", 100.0),
    "WPNAV_ACCEL": ("accel_xy", 100.0),
    "WPNAV_ACCEL_Z": ("accel_z", 100.0),
    "WPNAV_JERK": ("jerk", 1.0),
    "WPNAV_ACCEL_C": ("accel_corner", 100.0),
    "WPNAV_RADIUS": ("radius", 100.0),
    "ATC_RATE_R_MAX": ("rate_r_max", 1.0),
    "ATC_RATE_P_MAX": ("rate_p_max", 1.0),
    "ATC_ACCEL_R_MAX": ("accel_r_max", 100.0),
    "ATC_ACCEL_P_MAX": ("accel_p_max", 100.0),
    "ATC_INPUT_TC": ("input_tc", 1.0),
    "SCHED_LOOP_RATE": ("loop_rate_hz", 1.0),
}

WPNAV_ACCELERATION_CMSS = 250.0  # AC_WPNav.h, used when WPNAV_ACCEL <= 0
WPNAV_WP_SPEED_MIN_CMS = 10.0  # AC_WPNav.cpp
WPNAV_WP_RADIUS_MIN_CM = 5.0  # AC_WPNav.cpp


@dataclass(frozen=True)
class WpnavParams:
    """The parameters that shape an ArduCopter AUTO waypoint path (SI units; defaults = ArduCopter 4.7)."""

    speed_xy: float = 10.0  # m/s, WPNAV_SPEED
    speed_up: float = 2.5  # m/s, WPNAV_SPEED_UP
    speed_down: float = 1.5  # m/s, WPNAV_SPEED_DN
    accel_xy: float = 2.5  # m/s^2, WPNAV_ACCEL (<= 0 means 2.5, AC_WPNav::get_wp_acceleration_cmss)
    accel_z: float = 1.0  # m/s^2, WPNAV_ACCEL_Z
    jerk: float = 1.0  # m/s^3, WPNAV_JERK
    accel_corner: float = 0.0  # m/s^2, WPNAV_ACCEL_C (0 means 2 * WPNAV_ACCEL, get_corner_acceleration_cmss)
    radius: float = 2.0  # m, WPNAV_RADIUS (bounds the corner cut at a fast waypoint)
    rate_r_max: float = 0.0  # deg/s, ATC_RATE_R_MAX (0 = unlimited; else caps the s-curve jerk at rate * g)
    rate_p_max: float = 0.0  # deg/s, ATC_RATE_P_MAX
    accel_r_max: float = 1100.0  # deg/s^2, ATC_ACCEL_R_MAX (caps the s-curve snap at accel * g)
    accel_p_max: float = 1100.0  # deg/s^2, ATC_ACCEL_P_MAX
    input_tc: float = 0.15  # s, ATC_INPUT_TC (s-curve snap = jerk * pi / (2 * tc))
    loop_rate_hz: float = 400.0  # Hz, SCHED_LOOP_RATE: the rate at which the target is advanced

    PARAM_NAMES: ClassVar[tuple[str, ...]] = tuple(_PARAMS)

    @classmethod
    def from_params(cls, values: Mapping[str, float]) -> WpnavParams:
        """From ArduPilot parameter names and raw units (cm/s, cm/s/s, cdeg/s/s); missing names use the defaults."""
        defaults = cls()
        kwargs = {}
        for name, (field, div) in _PARAMS.items():
            kwargs[field] = float(values[name]) / div if name in values else getattr(defaults, field)
        return cls(**kwargs)

    def to_params(self) -> dict[str, float]:
        """ArduPilot parameter names -> raw values (the inverse of from_params)."""
        return {name: float(getattr(self, field)) * div for name, (field, div) in _PARAMS.items()}

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v):
                raise ValueError(f"WpnavParams.{f.name} must be finite, got {v}")
        if self.loop_rate_hz <= 0:
            raise ValueError("WpnavParams.loop_rate_hz must be positive")

    def raw(self, name: str) -> F32:
        """The float32 value ArduPilot holds for parameter `name` (its AP_Float, in raw units)."""
        field, div = _PARAMS[name]
        return F32(getattr(self, field) * div)

    @property
    def wp_accel(self) -> float:
        """AC_WPNav::get_wp_acceleration_cmss, in m/s^2."""
        accel = self.raw("WPNAV_ACCEL")
        return float(accel if _is_positive(accel) else F32(WPNAV_ACCELERATION_CMSS)) / 100.0

    @property
    def corner_accel(self) -> float:
        """AC_WPNav::get_corner_acceleration_cmss, in m/s^2: WPNAV_ACCEL_C, or twice the wp acceleration if 0."""
        accel_c = self.raw("WPNAV_ACCEL_C")
        return float(accel_c) / 100.0 if _is_positive(accel_c) else 2.0 * self.wp_accel

    @property
    def scurve_jerk_snap(self) -> tuple[F32, F32]:
        """(jerk m/s^3, snap m/s^4) given to SCurve: wp_and_spline_init_cm + AC_WPNav::calc_scurve_jerk_and_snap."""
        wp_jerk = self.raw("WPNAV_JERK")
        if not _is_positive(wp_jerk):
            # wp_and_spline_init_cm: `_wp_jerk_msss.set(get_wp_acceleration_cmss())` - the cm/s/s value is
            # stored as m/s/s/s (ArduPilot's units slip, kept as is)
            accel = self.raw("WPNAV_ACCEL")
            wp_jerk = accel if _is_positive(accel) else F32(WPNAV_ACCELERATION_CMSS)
        # get_ang_vel_roll_max_rads() = radians(ATC_RATE_R_MAX)
        jerk = _MIN(
            self.raw("ATC_RATE_R_MAX") * DEG_TO_RAD * GRAVITY_MSS, self.raw("ATC_RATE_P_MAX") * DEG_TO_RAD * GRAVITY_MSS
        )
        jerk = wp_jerk if _is_zero(jerk) else _MIN(jerk, wp_jerk)
        # snap uses the attitude input time constant because multicopters lean to accelerate
        snap = (jerk * M_PI) / (2.0 * _MAX(self.raw("ATC_INPUT_TC"), F32(0.1)))
        snap_att = (
            _MIN(self.raw("ATC_ACCEL_R_MAX") * CDEG_TO_RAD, self.raw("ATC_ACCEL_P_MAX") * CDEG_TO_RAD) * GRAVITY_MSS
        )
        if _is_positive(snap_att):
            snap = _MIN(snap, snap_att)
        # "reduce maximum snap by a factor of two from what the aircraft is capable of"
        return jerk, snap * 0.5


# ---------------------------------------------------------------------------------------------------
# SCurve (AP_Math/SCurve.cpp)
# ---------------------------------------------------------------------------------------------------

SEG_INIT = 0
SEG_ACCEL_MAX = 4
SEG_ACCEL_END = 7
SEG_SPEED_CHANGE_END = 14
SEG_CONST = 15
SEG_DECEL_START = 15
SEG_DECEL_END = 22
SEGMENTS_MAX = 23

CONSTANT_JERK = 0
POSITIVE_JERK = 1
NEGATIVE_JERK = 2


def _calculate_path(Sm, Jm, V0, Am, Vm, L):
    """SCurve::calculate_path -> (Jm_out, tj_out, t2_out, t4_out, t6_out); float32, C operation order."""
    if not (_is_positive(Sm) and _is_positive(Jm) and _is_positive(Am) and _is_positive(Vm) and _is_positive(L)):
        _internal_error("SCurve::calculate_path invalid inputs")
        return _F0, _F0, _F0, _F0, _F0
    if V0 >= Vm:  # noqa: SIM300 - ArduPilot's names
        # no velocity change so all segments as zero length
        return _F0, _F0, _F0, _F0, _F0

    tj = Jm * M_PI / (2 * Sm)
    At = _MIN(_MIN(Am, (Vm - V0) / (2.0 * tj)), (L + 4.0 * V0 * tj) / (4.0 * (tj * tj)))
    if abs(At) < Jm * tj:
        if _is_zero(V0):
            # we do not have a solution for non-zero initial velocity
            tj = _MIN(
                _MIN(
                    _MIN(tj, _powf((L * M_PI) / (8.0 * Sm), 1.0 / 4.0)),
                    _powf((Vm * M_PI) / (4.0 * Sm), 1.0 / 3.0),
                ),
                _safe_sqrt((Am * M_PI) / (2.0 * Sm)),
            )
            Jm = 2.0 * Sm * tj / M_PI
            Am = Jm * tj
        else:
            # When doing speed change we use fixed tj and adjust Jm for small changes
            Am = At
            Jm = Am / tj
        if (Vm <= V0 + 2.0 * Am * tj) or (L <= 4.0 * V0 * tj + 4.0 * Am * (tj * tj)):  # noqa: SIM300
            # solution = 0 - t6 t4 t2 = 0 0 0
            t2, t4, t6 = _F0, _F0, _F0
        else:
            # solution = 2 - t6 t4 t2 = 0 1 0
            t2 = _F0
            t4 = _MAX(_t4_const_accel(Am, Jm, V0, Vm, L, tj), _F0)
            t6 = _F0
    elif (Vm < V0 + Am * tj + (Am * Am) / Jm) or (
        L < 1.0 / (Jm * Jm) * (Am * Am * Am + Am * Jm * (V0 * 2.0 + Am * tj * 2.0)) + V0 * tj * 2.0 + Am * (tj * tj)  # noqa: SIM300
    ):
        # solution = 5 - t6 t4 t2 = 1 0 1: the acceleration is cut to what the speed and length allow
        s = _safe_sqrt((V0 * -4.0 + Vm * 4.0 + Jm * (tj * tj)) / Jm)
        a_speed = _MAX(Jm * (tj + s) * (-1.0 / 2.0), Jm * (tj - s) * (-1.0 / 2.0))
        p = (Jm * Jm) * (tj * tj) * (1.0 / 9.0) - Jm * V0 * (2.0 / 3.0)
        q = (
            -(Jm * Jm) * L * (1.0 / 2.0)
            + (Jm * Jm * Jm) * (tj * tj * tj) * (8.0 / 2.7e1)
            - Jm * tj * ((Jm * Jm) * (tj * tj) + Jm * V0 * 2.0) * (1.0 / 3.0)
            + (Jm * Jm) * V0 * tj
        )
        x = (
            _safe_sqrt(_powf(q, 2.0) - _powf(p, 3.0))
            + (Jm * Jm) * L * (1.0 / 2.0)
            - (Jm * Jm * Jm) * (tj * tj * tj) * (8.0 / 2.7e1)
            + Jm * tj * ((Jm * Jm) * (tj * tj) + Jm * V0 * 2.0) * (1.0 / 3.0)
            - (Jm * Jm) * V0 * tj
        )
        cbrt_x = _powf(x, 1.0 / 3.0)
        a_length = Jm * tj * (-2.0 / 3.0) + p * 1.0 / cbrt_x + cbrt_x
        Am = _MIN(_MIN(Am, a_speed), a_length)
        t2 = Am / Jm - tj
        t4 = _F0
        t6 = t2
    else:
        # solution = 7 - t6 t4 t2 = 1 1 1
        t2 = Am / Jm - tj
        t4 = _MAX(_t4_const_accel(Am, Jm, V0, Vm, L, tj), _F0)
        t6 = t2

    # check outputs and reset back to zero if necessary (tj_out is kept, as in ArduPilot)
    for v in (Jm, tj, t2, t4, t6):
        if not _is_finite(v) or _is_negative(v):
            _internal_error("SCurve::calculate_path invalid outputs")
            return _F0, tj, _F0, _F0, _F0
    return Jm, tj, t2, t4, t6


def _t4_const_accel(Am, Jm, V0, Vm, L, tj):
    """The constant-acceleration time t4 of calculate_path's solutions 2 and 7 (before the MAX(t4, 0))."""
    root = _safe_sqrt(
        (Am * Am * Am * Am) * (1.0 / 4.0)
        + (Jm * Jm) * (V0 * V0)
        + (Am * Am) * (Jm * Jm) * (tj * tj) * (1.0 / 4.0)
        + Am * (Jm * Jm) * L * 2.0
        - (Am * Am) * Jm * V0
        + (Am * Am * Am) * Jm * tj * (1.0 / 2.0)
        - Am * (Jm * Jm) * V0 * tj
    )
    t4_plus = ((Am * Am) * (-3.0 / 2.0) + root - Jm * V0 - Am * Jm * tj * (3.0 / 2.0)) / (Am * Jm)
    t4_minus = ((Am * Am) * (-3.0 / 2.0) - root - Jm * V0 - Am * Jm * tj * (3.0 / 2.0)) / (Am * Jm)
    return _MIN(-(V0 - Vm + Am * tj + (Am * Am) / Jm) / Am, _MAX(t4_plus, t4_minus))


# SCurve::calc_javp_for_segment_const_jerk
def _javp_const_jerk(t, J0, A0, V0, P0):
    return (
        J0,
        A0 + J0 * t,
        V0 + A0 * t + 0.5 * J0 * (t * t),
        P0 + V0 * t + 0.5 * A0 * (t * t) + (1.0 / 6.0) * J0 * (t * t * t),
    )


# SCurve::calc_javp_for_segment_incr_jerk (raised cosine jerk 0 -> Jm over tj)
def _javp_incr_jerk(t, tj, Jm, A0, V0, P0):
    if not _is_positive(tj):
        return _F0, A0, V0, P0
    Alpha = Jm * 0.5
    Beta = M_PI / tj
    s, c = _sinf(Beta * t), _cosf(Beta * t)
    return (
        Alpha * (1.0 - c),
        A0 + Alpha * t - (Alpha / Beta) * s,
        V0 + A0 * t + (Alpha * 0.5) * (t * t) + (Alpha / (Beta * Beta)) * c - Alpha / (Beta * Beta),
        P0 + V0 * t + 0.5 * A0 * (t * t) + (-Alpha / (Beta * Beta)) * t + Alpha * (t * t * t) / 6.0
        + (Alpha / (Beta * Beta * Beta)) * s,
    )  # fmt: skip


# SCurve::calc_javp_for_segment_decr_jerk (raised cosine jerk Jm -> 0 over tj)
def _javp_decr_jerk(t, tj, Jm, A0, V0, P0):
    if not _is_positive(tj):
        return _F0, A0, V0, P0
    Alpha = Jm * 0.5
    Beta = M_PI / tj
    AT = Alpha * tj
    VT = Alpha * ((tj * tj) * 0.5 - 2.0 / (Beta * Beta))
    PT = Alpha * ((-1.0 / (Beta * Beta)) * tj + (1.0 / 6.0) * (tj * tj * tj))
    tt = t + tj
    s, c = _sinf(Beta * tt), _cosf(Beta * tt)
    return (
        Alpha * (1.0 - c),
        (A0 - AT) + Alpha * tt - (Alpha / Beta) * s,
        (V0 - VT) + (A0 - AT) * t + 0.5 * Alpha * tt * tt + (Alpha / (Beta * Beta)) * c - Alpha / (Beta * Beta),
        (P0 - PT) + (V0 - VT) * t + 0.5 * (A0 - AT) * (t * t) + (-Alpha / (Beta * Beta)) * tt
        + (Alpha / 6.0) * tt * tt * tt + (Alpha / (Beta * Beta * Beta)) * s,
    )  # fmt: skip


class SCurve:
    """A port of ArduPilot's SCurve: one straight leg's 23-segment jerk-limited path (float32, any units)."""

    __slots__ = (
        "snap_max", "jerk_max", "accel_max", "accel_z_max", "vel_max", "time", "position_sq", "num_segs",
        "jerk_ref", "seg_type", "end_time", "end_accel", "end_vel", "end_pos", "track", "delta_unit",
    )  # fmt: skip

    def __init__(self) -> None:
        # accel_z_max is not touched by init() in ArduPilot; AC_WPNav's objects start zeroed
        self.accel_z_max = _F0
        self.jerk_ref = [_F0] * SEGMENTS_MAX
        self.seg_type = [CONSTANT_JERK] * SEGMENTS_MAX
        self.end_time = [_F0] * SEGMENTS_MAX
        self.end_accel = [_F0] * SEGMENTS_MAX
        self.end_vel = [_F0] * SEGMENTS_MAX
        self.end_pos = [_F0] * SEGMENTS_MAX
        self.init()

    def copy(self) -> SCurve:
        """C++ assignment (`_scurve_prev_leg = _scurve_this_leg`)."""
        c = SCurve.__new__(SCurve)
        for name in SCurve.__slots__:
            v = getattr(self, name)
            setattr(c, name, list(v) if isinstance(v, list) else v)
        return c

    # SCurve::init - initialise and clear the path
    def init(self) -> None:
        self.snap_max = _F0
        self.jerk_max = _F0
        self.accel_max = _F0
        self.vel_max = _F0
        self.time = _F0
        self.num_segs = self._add_segment(SEG_INIT, _F0, CONSTANT_JERK, _F0, _F0, _F0, _F0)
        self.track = (_F0, _F0, _F0)
        self.delta_unit = (_F0, _F0, _F0)
        self.position_sq = _F0

    # SCurve::calculate_track - a path from origin to destination for the given speed, accel and jerk limits
    def calculate_track(
        self, origin, destination, speed_xy, speed_up, speed_down, accel_xy, accel_z, snap_maximum, jerk_maximum
    ):
        self.init()
        origin, destination = _v3(origin), _v3(destination)
        track_temp = (destination[0] - origin[0], destination[1] - origin[1], destination[2] - origin[2])
        # leave track as zero length if origin and destination are equal
        if _v3_is_zero(track_temp) or _is_zero(_v3_length_squared(track_temp)):
            return
        self.snap_max = F32(snap_maximum)
        self.jerk_max = F32(jerk_maximum)
        self._set_kinematic_limits(track_temp, speed_xy, speed_up, speed_down, accel_xy, accel_z)
        # avoid divide-by zeros. Path will be left as a zero length path
        if not (
            _is_positive(self.snap_max)
            and _is_positive(self.jerk_max)
            and _is_positive(self.accel_max)
            and _is_positive(self.vel_max)
        ):
            _internal_error("SCurve::calculate_track created zero length path")
            return
        self.track = track_temp
        track_length = _v3_length(track_temp)
        if _is_zero(track_length):
            self.delta_unit = (_F0, _F0, _F0)
        else:
            self.delta_unit = (track_temp[0] / track_length, track_temp[1] / track_length, track_temp[2] / track_length)
            self._add_segments(track_length)
        if not self._valid():
            _internal_error("SCurve::calculate_track invalid path")
            self.init()

    # SCurve::set_speed_max - change the speed limits of a path, possibly while it is being flown
    def set_speed_max(self, speed_xy, speed_up, speed_down) -> None:
        if self.num_segs != SEGMENTS_MAX:
            return
        # segment accelerations can not be changed after segment creation
        track_speed_max = _kinematic_limit(self.delta_unit, F32(speed_xy), F32(speed_up), abs(F32(speed_down)))
        if _is_equal(self.vel_max, track_speed_max):
            return  # new speed is equal to current speed maximum so no need to change anything
        if _is_zero(track_speed_max):
            return  # new speed is zero which is not supported
        self.vel_max = track_speed_max
        if self.time >= self.end_time[SEG_CONST]:
            return

        # re-calculate the s-curve path based on update speeds
        T, A, V, P = self.end_time, self.end_accel, self.end_vel, self.end_pos
        Pend = P[SEG_DECEL_END]
        Vend = _MIN(self.vel_max, V[SEG_DECEL_END])

        if _is_zero(self.time):
            # path has not started so we can recompute the path
            Vstart = _MIN(self.vel_max, V[SEG_INIT])
            self.num_segs = self._add_segment(SEG_INIT, _F0, CONSTANT_JERK, _F0, _F0, _F0, _F0)
            self._add_segments(Pend)
            self.set_origin_speed_max(Vstart)
            self.set_destination_speed_max(Vend)
            return

        if T[SEG_ACCEL_END] <= self.time <= T[SEG_SPEED_CHANGE_END]:
            # in the speed change phase: move it to the acceleration phase to provide room for further changes
            self._set_segment(
                SEG_INIT, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], A[SEG_ACCEL_END], V[SEG_ACCEL_END], P[SEG_ACCEL_END]
            )
            for i in range(SEG_INIT + 1, SEG_ACCEL_END + 1):
                self._copy_segment(i, i + 7)
            for i in range(SEG_ACCEL_END + 1, SEG_SPEED_CHANGE_END + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])
        elif T[SEG_SPEED_CHANGE_END] < self.time <= T[SEG_CONST]:
            # in the constant speed phase: overwrite the acceleration and speed change phases with the current state
            self._set_segment(
                SEG_INIT,
                CONSTANT_JERK,
                _F0,
                T[SEG_SPEED_CHANGE_END],
                _F0,
                V[SEG_SPEED_CHANGE_END],
                P[SEG_SPEED_CHANGE_END],
            )
            _, _, Vt, Pt = self.get_jerk_accel_vel_pos_at_time(self.time)
            for i in range(SEG_INIT + 1, SEG_SPEED_CHANGE_END + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, self.time, _F0, Vt, Pt)

        # adjust the INIT and ACCEL segments for new speed
        if (
            self.time <= T[SEG_ACCEL_MAX]
            and _is_positive(T[SEG_ACCEL_MAX] - T[SEG_ACCEL_MAX - 1])
            and self.vel_max < V[SEG_ACCEL_END]
            and _is_positive(A[SEG_ACCEL_MAX])
        ):
            # path has not finished constant positive acceleration segment
            # reduce velocity as close to target velocity as possible
            Vstart = V[SEG_INIT]
            # minimum velocity that can be obtained by shortening SEG_ACCEL_MAX
            Vmin = V[SEG_ACCEL_END] - A[SEG_ACCEL_MAX] * (T[SEG_ACCEL_MAX] - _MAX(self.time, T[SEG_ACCEL_MAX - 1]))

            Jm, tj, t2, t4, t6 = _calculate_path(
                self.snap_max, self.jerk_max, Vstart, self.accel_max, _MAX(Vmin, self.vel_max), Pend * 0.5
            )
            seg = self._add_segments_jerk(SEG_INIT + 1, tj, Jm, t2)
            seg = self._add_segment_const_jerk(seg, t4, _F0)
            seg = self._add_segments_jerk(seg, tj, -Jm, t6)
            A[SEG_ACCEL_END] = _F0  # remove numerical errors

            # add empty speed adjust segments
            for i in range(SEG_ACCEL_END + 1, SEG_CONST + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])

            Jm, tj, t2, t4, t6 = _calculate_path(
                self.snap_max, self.jerk_max, _F0, self.accel_max, _MAX(Vmin, self.vel_max), Pend * 0.5
            )
            seg = self._add_segments_jerk(SEG_CONST + 1, tj, -Jm, t6)
            seg = self._add_segment_const_jerk(seg, t4, _F0)
            seg = self._add_segments_jerk(seg, tj, Jm, t2)
            A[SEG_DECEL_END] = _F0
            V[SEG_DECEL_END] = _MAX(_F0, V[SEG_DECEL_END])
            self._stretch_const_segment(Pend)

        # adjust the speed change segments (8 to 14) for new speed: start with empty speed adjust segments
        for i in range(SEG_ACCEL_END + 1, SEG_SPEED_CHANGE_END + 1):
            self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])
        if not _is_equal(self.vel_max, V[SEG_ACCEL_END]):
            # add velocity adjustment: the time is taken as distance/max_vel and 8 jerk segments
            L = P[SEG_CONST] - P[SEG_ACCEL_END]
            Jm = tj = t2 = t4 = t6 = _F0
            # ArduPilot writes powf(x, 1/3) with integer division, i.e. powf(x, 0) = 1 (kept as is)
            jerk_time = _MIN(F32(1.0), self.jerk_max * M_PI / (2 * self.snap_max))
            if self.vel_max < V[SEG_ACCEL_END] and jerk_time * 12.0 < L / V[SEG_ACCEL_END]:
                # we have a problem here with small segments
                Jm, tj, t6, t4, t2 = _calculate_path(
                    self.snap_max, self.jerk_max, self.vel_max, self.accel_max, V[SEG_ACCEL_END], L * 0.5
                )
                Jm = -Jm
            elif self.vel_max > V[SEG_ACCEL_END] and L / (jerk_time * 12.0) > V[SEG_ACCEL_END]:
                Vm = _MIN(self.vel_max, L / (jerk_time * 12.0))
                Jm, tj, t2, t4, t6 = _calculate_path(
                    self.snap_max, self.jerk_max, V[SEG_ACCEL_END], self.accel_max, Vm, L * 0.5
                )
            if not _is_zero(Jm) and not _is_negative(t2) and not _is_negative(t4) and not _is_negative(t6):
                seg = self._add_segments_jerk(SEG_ACCEL_END + 1, tj, Jm, t2)
                seg = self._add_segment_const_jerk(seg, t4, _F0)
                seg = self._add_segments_jerk(seg, tj, -Jm, t6)
                A[SEG_SPEED_CHANGE_END] = _F0  # remove numerical errors

        # add deceleration segments
        Vend = _MIN(Vend, V[SEG_SPEED_CHANGE_END])
        seg = self._add_segment_const_jerk(SEG_CONST, _F0, _F0)
        if Vend < V[SEG_SPEED_CHANGE_END]:
            Jm, tj, t2, t4, t6 = _calculate_path(
                self.snap_max, self.jerk_max, Vend, self.accel_max, V[SEG_CONST], Pend - P[SEG_CONST]
            )
            seg = self._add_segments_jerk(seg, tj, -Jm, t6)
            seg = self._add_segment_const_jerk(seg, t4, _F0)
            seg = self._add_segments_jerk(seg, tj, Jm, t2)
        else:
            # No deceleration is required
            for i in range(SEG_CONST + 1, SEG_DECEL_END + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_CONST], _F0, V[SEG_CONST], P[SEG_CONST])
        A[SEG_DECEL_END] = _F0
        V[SEG_DECEL_END] = _MAX(_F0, V[SEG_DECEL_END])
        self._stretch_const_segment(Pend)

        if not self._valid():
            _internal_error("SCurve::set_speed_max invalid path")
            self.init()

    def _stretch_const_segment(self, length) -> None:
        # "add to constant velocity segment to end at the correct position"
        dP = _MAX(_F0, length - self.end_pos[SEG_DECEL_END])
        t15 = dP / self.end_vel[SEG_CONST]
        for i in range(SEG_CONST, SEG_DECEL_END + 1):
            self.end_time[i] += t15
            self.end_pos[i] += dP

    # SCurve::set_origin_speed_max - returns the speed at the origin (<= speed)
    def set_origin_speed_max(self, speed) -> F32:
        if self.num_segs != SEGMENTS_MAX:
            return _F0  # if path is zero length then start speed must be zero
        if _is_equal(self.end_vel[SEG_INIT], speed):
            return speed  # avoid re-calculating if unnecessary
        Vm = self.end_vel[SEG_ACCEL_END]
        track_length = _v3_length(self.track)
        speed = _MIN(speed, Vm)

        Jm, tj, t2, t4, t6 = _calculate_path(
            self.snap_max, self.jerk_max, speed, self.accel_max, Vm, track_length * 0.5
        )
        seg = self._add_segment(SEG_INIT, _F0, CONSTANT_JERK, _F0, _F0, speed, _F0)
        seg = self._add_segments_jerk(seg, tj, Jm, t2)
        seg = self._add_segment_const_jerk(seg, t4, _F0)
        seg = self._add_segments_jerk(seg, tj, -Jm, t6)
        self.end_accel[SEG_ACCEL_END] = _F0  # remove numerical errors

        # offset acceleration segment if we can't fit it all into half the original length
        T, V, P = self.end_time, self.end_vel, self.end_pos
        dPstart = _MIN(_F0, track_length * 0.5 - P[SEG_ACCEL_END])
        dt = dPstart / V[SEG_ACCEL_END]
        for i in range(SEG_INIT, SEG_ACCEL_END + 1):
            T[i] += dt
            P[i] += dPstart

        # add empty speed change segments and constant speed segment
        for i in range(SEG_ACCEL_END + 1, SEG_SPEED_CHANGE_END + 1):
            self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])
        seg = self._add_segment_const_jerk(SEG_CONST, _F0, _F0)

        Jm, tj, t2, t4, t6 = _calculate_path(
            self.snap_max, self.jerk_max, _F0, self.accel_max, V[SEG_CONST], track_length * 0.5
        )
        seg = self._add_segments_jerk(seg, tj, -Jm, t6)
        seg = self._add_segment_const_jerk(seg, t4, _F0)
        seg = self._add_segments_jerk(seg, tj, Jm, t2)
        self.end_accel[SEG_DECEL_END] = _F0
        V[SEG_DECEL_END] = _MAX(_F0, V[SEG_DECEL_END])
        self._stretch_const_segment(track_length)

        if not self._valid():
            _internal_error("SCurve::set_origin_speed_max invalid path")
            self.init()
            return _F0
        return speed

    # SCurve::set_destination_speed_max
    def set_destination_speed_max(self, speed) -> None:
        if self.num_segs != SEGMENTS_MAX:
            return  # if path is zero length then all speeds must be zero
        if _is_equal(self.end_vel[SEGMENTS_MAX - 1], speed):
            return  # avoid re-calculating if unnecessary
        Vm = self.end_vel[SEG_CONST]
        track_length = _v3_length(self.track)
        speed = _MIN(speed, Vm)

        Jm, tj, t2, t4, t6 = _calculate_path(
            self.snap_max, self.jerk_max, speed, self.accel_max, Vm, track_length * 0.5
        )
        seg = self._add_segment_const_jerk(SEG_CONST, _F0, _F0)
        seg = self._add_segments_jerk(seg, tj, -Jm, t6)
        seg = self._add_segment_const_jerk(seg, t4, _F0)
        seg = self._add_segments_jerk(seg, tj, Jm, t2)
        self.end_accel[SEG_DECEL_END] = _F0
        self.end_vel[SEG_DECEL_END] = _MAX(_F0, self.end_vel[SEG_DECEL_END])
        self._stretch_const_segment(track_length)

        if not self._valid():
            _internal_error("SCurve::set_destination_speed_max invalid path")
            self.init()

    # SCurve::advance_target_along_track
    def advance_target_along_track(
        self, prev_leg: SCurve, next_leg: SCurve, wp_radius, accel_corner, fast_waypoint: bool, dt, target: list | None
    ) -> bool:
        """Advance this leg (and the tail of prev_leg / head of next_leg) by dt; True once past the corner apex.

        target: [pos(3), vel(3), accel(3)], set to this leg's origin, 0, 0, is updated in place.  With None
        only the legs' times advance (the model samples the target at its output rate, see _WPNav.target_at).
        """
        prev_leg._move_to_pos_vel_accel(dt, target)
        self._move_from_pos_vel_accel(dt, target)
        s_finished = self.finished()

        # check for change of leg on fast waypoint
        time_to_destination = self.get_time_remaining()
        if (
            fast_waypoint
            and _is_zero(next_leg.time)  # the next leg has not started
            and self.time >= self.time_decel_start()  # the current leg has started the deceleration phase
            and self.get_time_remaining() <= next_leg.time_accel_end()  # ... and ends before the next one accelerated
        ):
            # Calculate the position, velocity and acceleration at the turn mid point
            turn = [-self.track[0], -self.track[1], -self.track[2], _F0, _F0, _F0, _F0, _F0, _F0]
            self._move_from_time_pos_vel_accel(self.time + time_to_destination * 0.5, turn)
            next_leg._move_from_time_pos_vel_accel(time_to_destination * 0.5, turn)
            speed_min = _MIN(self.vel_max, next_leg.vel_max)
            accel_z_lim = _MIN(self.accel_z_max, next_leg.accel_z_max)
            if (
                _v3_length(turn[0:3]) < wp_radius  # the turn mid point is within the waypoint radius
                and _v3_length(turn[3:6]) < speed_min  # the speed there is less than the minimum speed
                and _v2_length(turn[6], turn[7]) < accel_corner  # horizontal accel below the corner acceleration
                and abs(turn[8]) < accel_z_lim  # vertical accel below the maximum vertical acceleration
            ):
                next_leg._move_from_pos_vel_accel(dt, target)
        elif not _is_zero(next_leg.time):
            next_leg._move_from_pos_vel_accel(dt, target)
            if next_leg.time >= self.get_time_remaining():
                # consider the current leg finished when we have passed half way through the turn between legs
                s_finished = True
        return s_finished

    # SCurve::finished - time has reached the end of the sequence (or, in float32, the position has)
    def finished(self) -> bool:
        return self.time >= self.time_end() or self.position_sq >= _v3_length_squared(self.track)

    # SCurve::move_from_pos_vel_accel - advance time, add pos/vel/accel relative to the origin
    def _move_from_pos_vel_accel(self, dt, target: list | None) -> None:
        self._advance_time(dt)
        _, a, v, p = self.get_jerk_accel_vel_pos_at_time(self.time)
        self.position_sq = p * p
        if target is not None:
            self._accumulate(target, p, v, a)

    # SCurve::move_to_pos_vel_accel - advance time, add pos/vel/accel relative to the destination
    def _move_to_pos_vel_accel(self, dt, target: list | None) -> None:
        self._advance_time(dt)
        if target is None:
            return  # nothing reads the previous leg's position_sq: skip the evaluation
        _, a, v, p = self.get_jerk_accel_vel_pos_at_time(self.time)
        self.position_sq = p * p
        self._accumulate(target, p, v, a)
        target[0] -= self.track[0]
        target[1] -= self.track[1]
        target[2] -= self.track[2]

    # SCurve::move_from_time_pos_vel_accel
    def _move_from_time_pos_vel_accel(self, time_now, target: list) -> None:
        _, a, v, p = self.get_jerk_accel_vel_pos_at_time(time_now)
        self._accumulate(target, p, v, a)

    def _accumulate(self, target: list, p, v, a) -> None:
        # pos += delta_unit * P; vel += delta_unit * V; accel += delta_unit * A
        ux, uy, uz = self.delta_unit
        target[0] += ux * p
        target[1] += uy * p
        target[2] += uz * p
        target[3] += ux * v
        target[4] += uy * v
        target[5] += uz * v
        target[6] += ux * a
        target[7] += uy * a
        target[8] += uz * a

    def time_end(self) -> F32:
        return self.end_time[SEG_DECEL_END] if self.num_segs == SEGMENTS_MAX else _F0

    def get_time_remaining(self) -> F32:
        return self.end_time[SEG_DECEL_END] - self.time if self.num_segs == SEGMENTS_MAX else _F0

    def time_accel_end(self) -> F32:
        return self.end_time[SEG_ACCEL_END] if self.num_segs == SEGMENTS_MAX else _F0

    def time_decel_start(self) -> F32:
        return self.end_time[SEG_DECEL_START] if self.num_segs == SEGMENTS_MAX else _F0

    def _advance_time(self, dt) -> None:
        self.time = _MIN(self.time + dt, self.time_end())

    # SCurve::get_jerk_accel_vel_pos_at_time
    def get_jerk_accel_vel_pos_at_time(self, time_now) -> tuple[F32, F32, F32, F32]:
        """(jerk, accel, vel, pos) along the track at time_now: the closed form of the active segment."""
        if self.num_segs != SEGMENTS_MAX:
            return _F0, _F0, _F0, _F0
        # the active segment is the first whose end_time is after time_now (end times never decrease)
        pnt = bisect_right(self.end_time, time_now)
        if pnt == 0 or pnt == SEGMENTS_MAX:
            i = 0 if pnt == 0 else SEGMENTS_MAX - 1
            jtype, Jm, tj = CONSTANT_JERK, _F0, _F0
            T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        else:
            jtype, Jm = self.seg_type[pnt], self.jerk_ref[pnt]
            T0 = self.end_time[pnt - 1]
            tj = self.end_time[pnt] - T0
            A0, V0, P0 = self.end_accel[pnt - 1], self.end_vel[pnt - 1], self.end_pos[pnt - 1]
        t = time_now - T0
        if jtype == CONSTANT_JERK:
            j, a, v, p = _javp_const_jerk(t, Jm, A0, V0, P0)
        elif jtype == POSITIVE_JERK:
            j, a, v, p = _javp_incr_jerk(t, tj, Jm, A0, V0, P0)
        else:
            j, a, v, p = _javp_decr_jerk(t, tj, Jm, A0, V0, P0)
        return j, a, v, _MAX(_F0, p)

    # --- segment builders ---

    def _set_segment(self, i: int, seg_type: int, jerk_ref, end_time, end_accel, end_vel, end_pos) -> None:
        self.seg_type[i] = seg_type
        self.jerk_ref[i] = jerk_ref
        self.end_time[i] = end_time
        self.end_accel[i] = end_accel
        self.end_vel[i] = end_vel
        self.end_pos[i] = end_pos

    def _copy_segment(self, dst: int, src: int) -> None:
        self._set_segment(
            dst,
            self.seg_type[src],
            self.jerk_ref[src],
            self.end_time[src],
            self.end_accel[src],
            self.end_vel[src],
            self.end_pos[src],
        )

    # SCurve::add_segment (returns the incremented index, which C++ passes by reference)
    def _add_segment(self, index: int, end_time, seg_type: int, jerk_ref, end_accel, end_vel, end_pos) -> int:
        self._set_segment(index, seg_type, jerk_ref, end_time, end_accel, end_vel, end_pos)
        return index + 1

    # SCurve::add_segments_jerk - three segments forming a jerk profile
    def _add_segments_jerk(self, index: int, tj, Jm, Tcj) -> int:
        index = self._add_segment_incr_jerk(index, tj, Jm)
        index = self._add_segment_const_jerk(index, Tcj, Jm)
        return self._add_segment_decr_jerk(index, tj, Jm)

    def _copy_previous(self, index: int, jerk_ref) -> int:
        # "if no time increase copy previous segment"
        i = index - 1
        return self._add_segment(
            index, self.end_time[i], CONSTANT_JERK, jerk_ref, self.end_accel[i], self.end_vel[i], self.end_pos[i]
        )

    # SCurve::add_segment_const_jerk
    def _add_segment_const_jerk(self, index: int, tj, J0) -> int:
        if not _is_positive(tj):
            return self._copy_previous(index, J0)
        i = index - 1
        T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        T = T0 + tj
        A = A0 + J0 * tj
        V = V0 + A0 * tj + 0.5 * J0 * (tj * tj)
        P = P0 + V0 * tj + 0.5 * A0 * (tj * tj) + (1.0 / 6.0) * J0 * _powf(tj, 3.0)
        return self._add_segment(index, T, CONSTANT_JERK, J0, A, V, P)

    # SCurve::add_segment_incr_jerk (raised cosine)
    def _add_segment_incr_jerk(self, index: int, tj, Jm) -> int:
        if not _is_positive(tj):
            return self._copy_previous(index, _F0)
        i = index - 1
        T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        Beta = M_PI / tj
        Alpha = Jm * 0.5
        AT = Alpha * tj
        VT = Alpha * ((tj * tj) * 0.5 - 2.0 / (Beta * Beta))
        PT = Alpha * ((-1.0 / (Beta * Beta)) * tj + (1.0 / 6.0) * _powf(tj, 3.0))
        T = T0 + tj
        A = A0 + AT
        V = V0 + A0 * tj + VT
        P = P0 + V0 * tj + 0.5 * A0 * (tj * tj) + PT
        return self._add_segment(index, T, POSITIVE_JERK, Jm, A, V, P)

    # SCurve::add_segment_decr_jerk (raised cosine)
    def _add_segment_decr_jerk(self, index: int, tj, Jm) -> int:
        if not _is_positive(tj):
            return self._copy_previous(index, _F0)
        i = index - 1
        T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        Beta = M_PI / tj
        Alpha = Jm * 0.5
        AT = Alpha * tj
        VT = Alpha * ((tj * tj) * 0.5 - 2.0 / (Beta * Beta))
        PT = Alpha * ((-1.0 / (Beta * Beta)) * tj + (1.0 / 6.0) * _powf(tj, 3.0))
        A2T = Jm * tj
        V2T = Jm * (tj * tj)
        P2T = Alpha * ((-1.0 / (Beta * Beta)) * 2.0 * tj + (4.0 / 3.0) * _powf(tj, 3.0))
        T = T0 + tj
        A = (A0 - AT) + A2T
        V = (V0 - VT) + (A0 - AT) * tj + V2T
        P = (P0 - PT) + (V0 - VT) * tj + 0.5 * (A0 - AT) * (tj * tj) + P2T
        return self._add_segment(index, T, NEGATIVE_JERK, Jm, A, V, P)

    # SCurve::add_segments - the 23 segments of a path of length L from rest to rest:
    # 1 initial, 7 acceleration, 7 speed change, 1 constant velocity, 7 deceleration
    def _add_segments(self, L) -> None:
        if _is_zero(L):
            return
        Jm, tj, t2, t4, t6 = _calculate_path(self.snap_max, self.jerk_max, _F0, self.accel_max, self.vel_max, L * 0.5)
        n = self._add_segments_jerk(self.num_segs, tj, Jm, t2)
        n = self._add_segment_const_jerk(n, t4, _F0)
        n = self._add_segments_jerk(n, tj, -Jm, t6)
        self.end_accel[SEG_ACCEL_END] = _F0  # remove numerical errors
        for _ in range(7):  # empty speed adjust segments
            n = self._add_segment_const_jerk(n, _F0, _F0)
        t15 = _MAX(_F0, (L - 2.0 * self.end_pos[SEG_SPEED_CHANGE_END]) / self.end_vel[SEG_SPEED_CHANGE_END])
        n = self._add_segment_const_jerk(n, t15, _F0)
        n = self._add_segments_jerk(n, tj, -Jm, t6)
        n = self._add_segment_const_jerk(n, t4, _F0)
        n = self._add_segments_jerk(n, tj, Jm, t2)
        self.num_segs = n
        self.end_accel[SEG_DECEL_END] = _F0
        self.end_vel[SEG_DECEL_END] = _F0

    # SCurve::set_kinematic_limits
    def _set_kinematic_limits(self, direction, speed_xy, speed_up, speed_down, accel_xy, accel_z) -> None:
        speed_xy, speed_up, speed_down = abs(F32(speed_xy)), abs(F32(speed_up)), abs(F32(speed_down))
        accel_xy, accel_z = abs(F32(accel_xy)), abs(F32(accel_z))
        self.vel_max = _kinematic_limit(direction, speed_xy, speed_up, speed_down)
        self.accel_max = _kinematic_limit(direction, accel_xy, accel_z, accel_z)
        self.accel_z_max = accel_z

    # SCurve::valid - identify and protect against code errors
    def _valid(self) -> bool:
        if self.num_segs != SEGMENTS_MAX:
            return False
        for i in range(self.num_segs):
            # jerk_ref should be finite; time, accel, vel and pos should be finite and vel not negative
            if not (
                _is_finite(self.jerk_ref[i])
                and _is_finite(self.end_time[i])
                and _is_finite(self.end_accel[i])
                and _is_finite(self.end_vel[i])
                and not _is_negative(self.end_vel[i])
                and _is_finite(self.end_pos[i])
            ):
                return False
            # time and pos should be increasing
            if i >= 1 and (
                _is_negative(self.end_time[i] - self.end_time[i - 1])
                or _is_negative(self.end_pos[i] - self.end_pos[i - 1])
            ):
                return False
        # last segment should have zero acceleration
        return _is_zero(self.end_accel[self.num_segs - 1])


# ---------------------------------------------------------------------------------------------------
# AC_PosControl (only the limits AC_WPNav sets and reads back) and AC_WPNav
# ---------------------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------------------
# ModeAuto / AP_Mission for a mission of NAV_WAYPOINTs (each optionally preceded by a DO_CHANGE_SPEED)
# ---------------------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------------------
# Public entry point
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EngineFlight:
    """The position target of an ArduCopter AUTO mission, sampled every dt from the mission start."""

    t: np.ndarray  # (n,) s since the mission started (the first NAV_WAYPOINT began)
    position: np.ndarray  # (n, 3) ENU m
    velocity: np.ndarray  # (n, 3) ENU m/s
    acceleration: np.ndarray  # (n, 3) ENU m/s^2
    arrival: np.ndarray  # (len(legs),) s: the loop at which verify_nav_wp first sees reached_wp_destination()
    hold_end: np.ndarray  # (len(legs),) s: when verify_nav_wp returns true and the mission moves on


Leg = tuple[Sequence[float], float | None, float]


def _enu_to_neu_cm(p) -> tuple[F32, F32, F32]:
    return (F32(float(p[1]) * 100.0), F32(float(p[0]) * 100.0), F32(float(p[2]) * 100.0))


def fly(start: Sequence[float], legs: Sequence[Leg], params: WpnavParams, dt: float = 0.02) -> EngineFlight:
    """Fly a mission of straight NAV_WAYPOINTs from rest at `start` as ArduCopter's AUTO mode would.

    start: (3,) ENU m. legs: (destination (3,) ENU m, speed_xy m/s or None = unchanged (a DO_CHANGE_SPEED
    stored just before this waypoint, so issued as the leg starts), hold_s (NAV_WAYPOINT param1: > 0 stops
    there for that long, 0 blends into the next leg)). The last waypoint is a stop. Returns the target
    sampled every dt until the last hold ends; the model itself loops at params.loop_rate_hz like ArduCopter.
    """
    start_enu = np.asarray(start, dtype=float).reshape(-1)
    if start_enu.shape != (3,) or not np.all(np.isfinite(start_enu)):
        raise ValueError("start must be a finite (3,) ENU position")
    if len(legs) == 0:
        raise ValueError("a mission needs at least one leg")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError("dt must be positive")
    dests, speeds, holds = [], [], []
    for i, (dest, speed, hold) in enumerate(legs):
        d = np.asarray(dest, dtype=float).reshape(-1)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ValueError(f"leg {i}: destination must be a finite (3,) ENU position")
        if speed is not None and not math.isfinite(speed):
            raise ValueError(f"leg {i}: speed must be finite or None")
        if not (math.isfinite(hold) and hold >= 0):
            raise ValueError(f"leg {i}: hold_s must be >= 0")
        dests.append(_enu_to_neu_cm(d))
        speeds.append(None if speed is None else float(speed))
        holds.append(float(hold))

    rate = params.loop_rate_hz
    loop_dt = F32(1.0) / F32(rate)  # AP_Scheduler::get_loop_period_s(), the dt AC_WPNav advances by
    with np.errstate(all="ignore"):  # float32 divisions by zero give inf/nan as in C; the checks catch them
        wp_nav = _WPNav(params)
        mission = _ModeAuto(wp_nav, _enu_to_neu_cm(start_enu), dests, speeds, holds, rate)

        samples: list[list] = [[*_enu_to_neu_cm(start_enu), _F0, _F0, _F0, _F0, _F0, _F0]]

        def sample_tick(i: int) -> int:  # output sample i (time i * dt) is taken from this loop's state
            return math.floor(i * dt * rate + 1e-9)

        i_next, k_next = 1, sample_tick(1)
        tick, cmd, deadline = 0, -1, math.inf
        while True:
            tick += 1
            # ModeAuto::run: mission.update() then wp_run() -> wp_nav->update_wpnav()
            mission.update(tick)
            if mission.complete:
                break
            if mission.cmd != cmd:
                cmd = mission.cmd
                deadline = tick / rate + wp_nav.this_leg_time_left() + holds[cmd] + 10.0
            elif tick / rate > deadline:
                raise RuntimeError(f"waypoint {cmd} was never reached (engine model bug)")
            wp_nav.update_wpnav(loop_dt)
            while k_next <= tick:
                samples.append(wp_nav.target_at(i_next * dt - tick / rate))
                i_next += 1
                k_next = sample_tick(i_next)

        # mission complete: the target stays at the last waypoint; sample up to the first sample at/after the end
        t_end = mission.hold_end[-1]
        while (i_next - 1) * dt < t_end - 1e-9:
            samples.append(wp_nav.target_at(i_next * dt - (tick - 1) / rate))
            i_next += 1

    arr = np.asarray(samples, dtype=float) / 100.0  # NEU cm -> m
    perm = [1, 0, 2]  # NEU -> ENU
    return EngineFlight(
        t=np.arange(len(samples)) * dt,
        position=arr[:, 0:3][:, perm],
        velocity=arr[:, 3:6][:, perm],
        acceleration=arr[:, 6:9][:, perm],
        arrival=np.asarray(mission.arrival),
        hold_end=np.asarray(mission.hold_end),
    )
