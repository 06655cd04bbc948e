"""Vehicle profiles: the limits of the paper's linear quadrotor + 2-axis gimbal model.

Values inside are SI and radians. Profiles quote the manufacturers' published specifications where
they exist (speeds, mass, endurance, gimbal ranges); the force and torque bounds, which no maker
publishes, are derived from the published maximum tilt angle (horizontal force = m g tan(tilt)) and
a thrust-to-weight ratio typical of the class, and are marked as such.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

G = 9.80665

# Keys of the shot format's `vehicle` mapping -> (field, unit conversion from file to SI).
_DEG = math.radians


@dataclass(frozen=True)
class Vehicle:
    name: str
    mass: float  # kg
    max_horizontal_force: float  # N
    max_thrust: float  # N, vertical force component
    min_thrust: float  # N
    yaw_inertia: float  # kg m^2
    max_yaw_torque: float  # N m
    max_horizontal_speed: float  # m/s
    max_ascent_speed: float  # m/s
    max_descent_speed: float  # m/s
    max_yaw_rate: float  # rad/s
    gimbal_pitch_range: tuple[float, float]  # rad
    gimbal_yaw_range: tuple[float, float]  # rad, relative to the body
    gimbal_pitch_rate: float  # rad/s
    gimbal_yaw_rate: float  # rad/s
    cruise_speed: float  # m/s
    cruise_yaw_rate: float  # rad/s
    max_flight_time: float  # s
    camera_hfov: float  # rad
    camera_aspect: float
    # m/s^3, None: unbounded. An autopilot that shapes its own setpoints (ArduCopter's GUIDED limits the
    # rate of change of its desired acceleration to PSC_JERK_XY / PSC_JERK_Z) cuts every corner of a
    # plan that changes acceleration faster, by metres where the plan switches between its limits.
    max_horizontal_jerk: float | None = None
    max_vertical_jerk: float | None = None
    # 1/s: air drag, linear in speed (a rotor's momentum drag is). The thrust then has a horizontal
    # part m (a + drag v), which the horizontal force bound (the tilt) limits, not m a alone: a vehicle
    # cruising fast has less tilt left to accelerate, and leans into the wind of its own motion.
    drag: float = 0.0
    description: str = ""

    @property
    def hover_thrust(self) -> float:
        return self.mass * G

    def horizontal_thrust(self, force_h, velocity_h):
        """The thrust's horizontal part (N) for net horizontal forces `force_h` at velocities `velocity_h`."""
        return force_h + self.mass * self.drag * velocity_h

    def horizontal_force_use(self, force_h, velocity_h):
        """Per stage, how much of max_horizontal_force is used: the QP bounds both the net force and the
        thrust that also holds the drag, so the larger of the two."""
        import numpy as np

        thrust = self.horizontal_thrust(force_h, velocity_h)
        return np.maximum(np.linalg.norm(thrust, axis=1), np.linalg.norm(force_h, axis=1)) / self.max_horizontal_force

    def to_file_dict(self) -> dict:
        """The profile in the shot format's units (degrees), as `vehicle:` would spell it."""
        out = {}
        for key, (field, conv) in FILE_KEYS.items():
            value = getattr(self, field)
            if value is None:
                continue
            if conv is _DEG:
                value = [math.degrees(v) for v in value] if isinstance(value, tuple) else math.degrees(value)
            out[key] = value
        return out


# Shot-file key -> (dataclass field, conversion applied to the file's value).
FILE_KEYS: dict[str, tuple[str, object]] = {
    "mass": ("mass", None),
    "max_horizontal_force": ("max_horizontal_force", None),
    "max_thrust": ("max_thrust", None),
    "min_thrust": ("min_thrust", None),
    "yaw_inertia": ("yaw_inertia", None),
    "max_yaw_torque": ("max_yaw_torque", None),
    "max_horizontal_speed": ("max_horizontal_speed", None),
    "max_ascent_speed": ("max_ascent_speed", None),
    "max_descent_speed": ("max_descent_speed", None),
    "max_yaw_rate": ("max_yaw_rate", _DEG),
    "gimbal_pitch_range": ("gimbal_pitch_range", _DEG),
    "gimbal_yaw_range": ("gimbal_yaw_range", _DEG),
    "gimbal_pitch_rate": ("gimbal_pitch_rate", _DEG),
    "gimbal_yaw_rate": ("gimbal_yaw_rate", _DEG),
    "cruise_speed": ("cruise_speed", None),
    "cruise_yaw_rate": ("cruise_yaw_rate", _DEG),
    "max_flight_time": ("max_flight_time", None),
    "camera_hfov": ("camera_hfov", _DEG),
    "camera_aspect": ("camera_aspect", None),
    "max_horizontal_jerk": ("max_horizontal_jerk", None),
    "max_vertical_jerk": ("max_vertical_jerk", None),
    "drag": ("drag", None),
}


def _profile(name: str, description: str, *, mass: float, tilt_deg: float, thrust_to_weight: float,
             yaw_accel_dps2: float, yaw_inertia: float, min_thrust_to_weight: float = 0.3, **rest) -> Vehicle:
    weight = mass * G
    return Vehicle(
        name=name,
        description=description,
        mass=mass,
        max_horizontal_force=weight * math.tan(math.radians(tilt_deg)),
        max_thrust=weight * thrust_to_weight,
        min_thrust=min_thrust_to_weight * weight,
        yaw_inertia=yaw_inertia,
        max_yaw_torque=yaw_inertia * math.radians(yaw_accel_dps2),
        **{k: (tuple(math.radians(x) for x in v) if isinstance(v, tuple) else v) for k, v in rest.items()},
    )


PROFILES: dict[str, Vehicle] = {
    p.name: p
    for p in [
        _profile(
            "default",
            "generic 1.5 kg camera quadrotor with a 2-axis (pitch, yaw) gimbal (conservative, cinematic limits)",
            mass=1.5, tilt_deg=30, thrust_to_weight=2.0, yaw_accel_dps2=360, yaw_inertia=0.03,
            max_horizontal_speed=12.0, max_ascent_speed=5.0, max_descent_speed=3.0,
            max_yaw_rate=math.radians(90), gimbal_pitch_range=(-90.0, 30.0), gimbal_yaw_range=(-30.0, 30.0),
            gimbal_pitch_rate=math.radians(90), gimbal_yaw_rate=math.radians(90),
            cruise_speed=4.0, cruise_yaw_rate=math.radians(30), max_flight_time=1200.0,
            camera_hfov=math.radians(72.0), camera_aspect=16 / 9,
        ),
        # Parrot Bebop 2 (the paper's drone): 500 g, 16 m/s horizontal, 6 m/s vertical, 25 min (Parrot
        # spec sheet). Its "gimbal" is digital stabilisation of a fisheye image; the virtual camera
        # tilts about -83..+17 deg and pans about +-35 deg (Parrot SDK camera orientation limits).
        _profile(
            "bebop2",
            "Parrot Bebop 2, the drone the paper flew (digital gimbal)",
            mass=0.5, tilt_deg=35, thrust_to_weight=2.0, yaw_accel_dps2=360, yaw_inertia=0.0036,
            max_horizontal_speed=16.0, max_ascent_speed=6.0, max_descent_speed=6.0,
            max_yaw_rate=math.radians(100), gimbal_pitch_range=(-83.0, 17.0), gimbal_yaw_range=(-35.0, 35.0),
            gimbal_pitch_rate=math.radians(90), gimbal_yaw_rate=math.radians(90),
            cruise_speed=4.0, cruise_yaw_rate=math.radians(30), max_flight_time=1500.0,
            camera_hfov=math.radians(80.0), camera_aspect=16 / 9,
        ),
        # DJI Mavic 3 (DJI spec): 895 g, 21 m/s (sport; 15 m/s normal, used here), ascent 8 m/s, descent
        # 6 m/s, max tilt 30 deg normal, yaw 200 deg/s, 46 min, gimbal tilt -90..+35 deg, no controllable
        # pan, tilt control speed 100 deg/s, 84 deg FOV (about 72 deg horizontal in 16:9 video).
        _profile(
            "mavic3",
            "DJI Mavic 3 class folding drone (normal mode)",
            mass=0.895, tilt_deg=30, thrust_to_weight=2.2, yaw_accel_dps2=400, yaw_inertia=0.01,
            max_horizontal_speed=15.0, max_ascent_speed=8.0, max_descent_speed=6.0,
            max_yaw_rate=math.radians(200), gimbal_pitch_range=(-90.0, 35.0), gimbal_yaw_range=(0.0, 0.0),
            gimbal_pitch_rate=math.radians(100), gimbal_yaw_rate=math.radians(0.0),
            cruise_speed=5.0, cruise_yaw_rate=math.radians(30), max_flight_time=2760.0,
            camera_hfov=math.radians(72.0), camera_aspect=16 / 9,
        ),
        # DJI Inspire 3 with Zenmuse X9 (DJI spec): 3995 g, 26 m/s, ascent and descent 8 m/s, max tilt 35
        # deg, yaw 150 deg/s, 28 min; gimbal tilt -90..+30 deg (standard), pan +-300 deg, 180 deg/s.
        _profile(
            "inspire3",
            "DJI Inspire 3 class heavy cinema drone",
            mass=3.995, tilt_deg=35, thrust_to_weight=1.8, yaw_accel_dps2=200, yaw_inertia=0.15,
            max_horizontal_speed=26.0, max_ascent_speed=8.0, max_descent_speed=8.0,
            max_yaw_rate=math.radians(150), gimbal_pitch_range=(-90.0, 30.0), gimbal_yaw_range=(-300.0, 300.0),
            gimbal_pitch_rate=math.radians(180), gimbal_yaw_rate=math.radians(180),
            cruise_speed=6.0, cruise_yaw_rate=math.radians(25), max_flight_time=1680.0,
            camera_hfov=math.radians(70.0), camera_aspect=16 / 9,
        ),
        # ArduCopter as its SITL flies it (ArduCopter 4.7 defaults, `--model +`, the servo gimbal of the
        # SITL notes): 3 kg (SIM_Frame.cpp), AUTO and GUIDED shape their targets to WPNAV_ACCEL 250 cm/s^2
        # (the tilt below is that acceleration, well inside ANGLE_MAX 30 deg) and WPNAV_ACCEL_Z 100 cm/s^2,
        # WPNAV_SPEED 1000, WPNAV_SPEED_UP 250, WPNAV_SPEED_DN 150 cm/s, yaw slewed at ATC_SLEW_YAW 6000
        # cdeg/s, yaw acceleration ATC_ACCEL_Y_MAX 27000 cdeg/s^2; MNT1_PITCH -90..30, MNT1_YAW -30..30.
        _profile(
            "sitl-copter",
            "ArduCopter SITL quadrotor with a servo gimbal, limits of its default parameters",
            # The tilt: four fifths of ANGLE_MAX's 30 deg, the rest left to GUIDED's corrections. The drag
            # as measured on SITL (PSCE.TAE at steady speed: 1.7 m/s^2 at 4 m/s, 4.4 m/s^2 at 8.8 m/s).
            mass=3.0, tilt_deg=math.degrees(math.atan(0.8 * math.tan(math.radians(30)))), drag=0.45,
            thrust_to_weight=(G + 1.0) / G,
            yaw_accel_dps2=270, yaw_inertia=0.05,
            max_horizontal_speed=10.0, max_ascent_speed=2.5, max_descent_speed=1.5,
            max_yaw_rate=math.radians(60), gimbal_pitch_range=(-90.0, 30.0), gimbal_yaw_range=(-30.0, 30.0),
            gimbal_pitch_rate=math.radians(90), gimbal_yaw_rate=math.radians(90),
            cruise_speed=4.0, cruise_yaw_rate=math.radians(30), max_flight_time=1200.0,
            camera_hfov=math.radians(72.0), camera_aspect=16 / 9, min_thrust_to_weight=(G - 1.0) / G,
            # PSC_JERK_XY and PSC_JERK_Z default to 5 m/s^3 (AC_PosControl.h); a fifth is left for the
            # shaper's own corrections of tracking errors.
            max_horizontal_jerk=4.0, max_vertical_jerk=4.0,
        ),
        # PX4 SITL with SIH as it flies (PX4 main of May 2026, airframe 10040 sihsim_quadx, its default
        # parameters): SIH_MASS 1 kg, four rotors of SIH_T_MAX 5 N, drag SIH_KDV 1 N s/m (sih.cpp: F = -KDV v)
        # over the mass; OFFBOARD bounds the speeds (MPC_XY_VEL_MAX 12, MPC_Z_VEL_MAX_UP 3, MPC_Z_VEL_MAX_DN
        # 1.5 m/s) and the tilt (MPC_TILTMAX_AIR 45 deg); a mission's trajectory MPC_ACC_UP_MAX 4,
        # MPC_ACC_DOWN_MAX 3 m/s^2, MPC_JERK_AUTO 4 m/s^3, MPC_YAWRAUTO_MAX 60 deg/s. The gimbal module's AUX
        # output (MNT_MODE_OUT 0): MNT_MIN_PITCH..MNT_MAX_PITCH -45..45 deg, MNT_RANGE_YAW 360 deg.
        _profile(
            "px4-sih",
            "PX4 SITL quadrotor (SIH) with its gimbal module, limits of its default parameters",
            # The tilt: four fifths of MPC_TILTMAX_AIR's tan, the rest left to the position controller's
            # corrections; with the drag it leaves about 7.8 m/s of top speed.
            mass=1.0, tilt_deg=math.degrees(math.atan(0.8 * math.tan(math.radians(45)))), drag=1.0,
            thrust_to_weight=(G + 4.0) / G, min_thrust_to_weight=(G - 3.0) / G,
            # SIH_IZZ 0.03 kg m^2; yaw acceleration at half what SIH_Q_MAX's torques give in a hover
            yaw_accel_dps2=180, yaw_inertia=0.03,
            max_horizontal_speed=12.0, max_ascent_speed=3.0, max_descent_speed=1.5,
            max_yaw_rate=math.radians(60), gimbal_pitch_range=(-45.0, 45.0), gimbal_yaw_range=(-180.0, 180.0),
            # PX4's gimbal module limits the rate of the sticks only (MNT_RATE_PITCH, MNT_RATE_YAW 30 deg/s)
            gimbal_pitch_rate=math.radians(90), gimbal_yaw_rate=math.radians(90),
            # MPC_XY_CRUISE 5 m/s; the SITL's battery never runs low (SIM_BAT_MIN_PCT 50)
            cruise_speed=5.0, cruise_yaw_rate=math.radians(30), max_flight_time=1200.0,
            camera_hfov=math.radians(72.0), camera_aspect=16 / 9,
            max_horizontal_jerk=4.0, max_vertical_jerk=4.0,
        ),
    ]
}


def with_overrides(base: Vehicle, overrides_si: dict, name: str | None = None) -> Vehicle:
    """A copy of `base` with the given dataclass fields (already SI) replaced."""
    return dataclasses.replace(base, name=name or base.name, **overrides_si)


def unknown_profile(name, names=(), files: bool = False) -> str:
    """What to say of a name that is no profile: the names (the built-ins, then `names`), whether a
    profile file would do, and the nearest name."""
    import difflib

    known = list(PROFILES) + list(names)
    near = difflib.get_close_matches(str(name), known, n=1, cutoff=0.5)
    hint = f" (did you mean '{near[0]}'?)" if near else ""
    either = " or a profile file (NAME.yaml)" if files else ""
    return f"expected a profile name ({', '.join(known)}){either}, found {name!r}{hint}"

