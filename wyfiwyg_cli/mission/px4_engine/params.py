"""The PX4 parameters its mission engine reads, with PX4's defaults (SI units; angles in radians)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

# PX4 name -> (field, factor from the parameter's unit to the field's). Defaults from the source at the
# commit flown (254f4515e6): mc_pos_control's multicopter_*_params.yaml, navigator_params.yaml and
# mission_params.yaml.
_PARAMS: dict[str, tuple[str, float]] = {
    "MPC_XY_CRUISE": ("cruise", 1.0),
    "MPC_XY_VEL_MAX": ("vel_max_xy", 1.0),
    "MPC_ACC_HOR": ("acc_xy", 1.0),
    "MPC_JERK_AUTO": ("jerk", 1.0),
    "MPC_XY_TRAJ_P": ("traj_p", 1.0),
    "MPC_Z_V_AUTO_UP": ("vel_up", 1.0),
    "MPC_Z_V_AUTO_DN": ("vel_down", 1.0),
    "MPC_ACC_UP_MAX": ("acc_up", 1.0),
    "MPC_ACC_DOWN_MAX": ("acc_down", 1.0),
    "MPC_YAWRAUTO_MAX": ("yaw_rate", math.pi / 180.0),
    "MPC_YAWRAUTO_ACC": ("yaw_acc", math.pi / 180.0),
    "NAV_ACC_RAD": ("acceptance_radius", 1.0),
    "NAV_MC_ALT_RAD": ("altitude_radius", 1.0),
    "MIS_YAW_ERR": ("yaw_error", math.pi / 180.0),
    "MPC_XY_ERR_MAX": ("err_max", 1.0),
    "MPC_XY_P": ("pos_p_xy", 1.0),
    "MPC_Z_P": ("pos_p_z", 1.0),
    "MPC_XY_VEL_P_ACC": ("vel_p_xy", 1.0),
    "MPC_XY_VEL_I_ACC": ("vel_i_xy", 1.0),
    "MPC_XY_VEL_D_ACC": ("vel_d_xy", 1.0),
    "MPC_Z_VEL_P_ACC": ("vel_p_z", 1.0),
    "MPC_Z_VEL_I_ACC": ("vel_i_z", 1.0),
    "MPC_TILTMAX_AIR": ("tilt_max", math.pi / 180.0),
}


@dataclass(frozen=True)
class Px4Params:
    """What shapes a PX4 multicopter mission (FlightTaskAuto, PositionSmoothing, the navigator)."""

    cruise: float = 5.0  # m/s, MPC_XY_CRUISE: a leg's speed without DO_CHANGE_SPEED
    vel_max_xy: float = 12.0  # m/s, MPC_XY_VEL_MAX: caps every leg speed
    acc_xy: float = 3.0  # m/s^2, MPC_ACC_HOR
    jerk: float = 4.0  # m/s^3, MPC_JERK_AUTO (all three axes)
    traj_p: float = 0.5  # MPC_XY_TRAJ_P: share of MPC_ACC_HOR a corner may use sideways
    vel_up: float = 3.0  # m/s, MPC_Z_V_AUTO_UP
    vel_down: float = 1.5  # m/s, MPC_Z_V_AUTO_DN
    acc_up: float = 4.0  # m/s^2, MPC_ACC_UP_MAX
    acc_down: float = 3.0  # m/s^2, MPC_ACC_DOWN_MAX
    yaw_rate: float = math.radians(60.0)  # MPC_YAWRAUTO_MAX
    yaw_acc: float = math.radians(20.0)  # MPC_YAWRAUTO_ACC
    acceptance_radius: float = 2.0  # m, NAV_ACC_RAD as rc.mc_defaults sets it (navigator's own default: 10)
    altitude_radius: float = 0.8  # m, NAV_MC_ALT_RAD
    yaw_error: float = math.radians(12.0)  # MIS_YAW_ERR: a waypoint's heading counts as reached within this
    err_max: float = 2.0  # m, MPC_XY_ERR_MAX: a vehicle this far behind its setpoint stops the setpoint's clock
    # mc_pos_control's PositionControl: P on position, PID on velocity to an acceleration, tilt-limited.
    pos_p_xy: float = 0.95  # MPC_XY_P
    pos_p_z: float = 1.0  # MPC_Z_P
    vel_p_xy: float = 1.8  # MPC_XY_VEL_P_ACC
    vel_i_xy: float = 0.4  # MPC_XY_VEL_I_ACC
    vel_d_xy: float = 0.2  # MPC_XY_VEL_D_ACC
    vel_p_z: float = 4.0  # MPC_Z_VEL_P_ACC
    vel_i_z: float = 2.0  # MPC_Z_VEL_I_ACC
    tilt_max: float = math.radians(45.0)  # MPC_TILTMAX_AIR
    drag: float = 0.0  # 1/s, the airframe's linear drag (the vehicle profile's; SIH: SIH_KDV / SIH_MASS = 1)
    loop_hz: float = 100.0  # the model's step (FlightTaskAuto runs on each local position estimate, 125 Hz on SIH)

    @classmethod
    def from_params(cls, params: Mapping[str, float], drag: float = 0.0) -> Px4Params:
        """From raw PX4 parameters (any others are ignored; missing ones keep PX4's defaults) and the
        airframe's drag."""
        known = {f.name for f in fields(cls)}
        values = {field: float(params[name]) * factor for name, (field, factor) in _PARAMS.items()
                  if name in params and field in known and math.isfinite(float(params[name]))}
        return cls(**values, drag=float(drag))

    @staticmethod
    def names() -> tuple[str, ...]:
        return tuple(_PARAMS)
