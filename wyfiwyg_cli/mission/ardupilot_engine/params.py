"""The WPNAV_ and ATC_ parameters the waypoint engine reads, with ArduPilot's defaults and units."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import ClassVar

from wyfiwyg_cli.mission.ardupilot_engine.f32 import (
    _MAX,
    _MIN,
    CDEG_TO_RAD,
    DEG_TO_RAD,
    F32,
    GRAVITY_MSS,
    M_PI,
    _is_positive,
    _is_zero,
)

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
