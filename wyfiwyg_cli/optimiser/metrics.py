"""Figures of a trajectory against its shot: keyframe errors, jerk, speeds, force use (summary keys)."""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.optimiser.trajectory import Trajectory
from wyfiwyg_cli.shotfile.types import Shot


def keyframe_errors(traj: Trajectory, shot: Shot, times=None) -> dict[str, np.ndarray]:
    """Position (m), heading and pitch (rad) errors at each keyframe's exact time (and hold end)."""
    times = shot.times if times is None else np.asarray(times, float)
    holds = shot.holds
    pose = traj.at_time(times)
    pose_end = traj.at_time(times + holds)
    target_p = np.array([k.position for k in shot.keyframes])
    target_h = np.array([k.heading_rad for k in shot.keyframes])
    target_pitch = np.array([k.pitch_rad for k in shot.keyframes])
    pos = np.maximum(np.linalg.norm(pose.position - target_p, axis=1),
                     np.linalg.norm(pose_end.position - target_p, axis=1))
    head = np.maximum(np.abs(pose.heading_rad - target_h), np.abs(pose_end.heading_rad - target_h))
    pitch = np.maximum(np.abs(pose.pitch_rad - target_pitch), np.abs(pose_end.pitch_rad - target_pitch))
    return {"position_m": pos, "heading_rad": head, "pitch_rad": pitch}


def mean_jerk(traj: Trajectory) -> float:
    """(1/T) sum |j_i| dt with j_i = (a[i+1] - a[i]) / dt: the paper's accumulated jerk per horizon."""
    if traj.stages < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(traj.jerk, axis=1)) * traj.dt / traj.duration)


def mean_angular_jerk_deg(traj: Trajectory) -> float:
    """(1/T) sum over stages of |third difference of (heading, pitch)| / dt^3, deg/s^3."""
    ang = np.degrees(np.column_stack([traj.heading_rad, traj.pitch_rad]))
    if len(ang) < 4:
        return 0.0
    d3 = np.diff(ang, n=3, axis=0) / traj.dt**3
    return float(np.sum(np.linalg.norm(d3, axis=1)) * traj.dt / traj.duration)


def force_use(traj: Trajectory, vehicle) -> np.ndarray:
    """Per stage, the largest |u - mid| / half-range over the bounded force components and yaw torque."""
    horiz = vehicle.horizontal_force_use(traj.force[:, :2], traj.velocity[:-1, :2])
    mid = 0.5 * (vehicle.max_thrust + vehicle.min_thrust)
    half = 0.5 * (vehicle.max_thrust - vehicle.min_thrust)
    vert = np.abs(traj.force[:, 2] - mid) / half if half > 0 else np.zeros(traj.stages)
    torque = np.abs(traj.yaw_torque) / vehicle.max_yaw_torque
    return np.max(np.column_stack([horiz, vert, torque]), axis=1)


def summary_figures(traj: Trajectory, shot: Shot) -> dict:
    errs = keyframe_errors(traj, shot)
    v, veh = traj.velocity, shot.vehicle
    return {
        "max_position_error_m": float(errs["position_m"].max()),
        "max_heading_error_deg": float(math.degrees(errs["heading_rad"].max())),
        "max_pitch_error_deg": float(math.degrees(errs["pitch_rad"].max())),
        "mean_jerk_mps3": mean_jerk(traj),
        "mean_angular_jerk_dps3": mean_angular_jerk_deg(traj),
        "max_speed_mps": float(traj.speed.max()),
        # Against the limits the vehicle has: horizontal speed, and climb and descent each on its own.
        "max_horizontal_speed_mps": float(np.hypot(v[:, 0], v[:, 1]).max()),
        # 0.0 first: max keeps the first of equals, and -0.0 (a level shot) would print as "-0.0".
        "max_ascent_speed_mps": max(0.0, float(v[:, 2].max())),
        "max_descent_speed_mps": max(0.0, float(-v[:, 2].min())),
        "speed_limits_mps": {"horizontal": veh.max_horizontal_speed, "ascent": veh.max_ascent_speed,
                             "descent": veh.max_descent_speed},
        "max_force_use": float(force_use(traj, shot.vehicle).max()),
    }
