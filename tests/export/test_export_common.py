"""Synthetic trajectories shared by the export tests (exact ZOH integration, so geometry is known)."""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.optimiser.trajectory import GRAVITY, Trajectory

ORIGIN = Origin(47.3977419, 8.5455938, 488.0)
MASS = 1.5


def smooth_step(t, t0, t1):
    """0 before t0, 1 after t1, C2 in between (quintic)."""
    s = np.clip((np.asarray(t, float) - t0) / (t1 - t0), 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def build(t, velocity, yaw_rate, gimbal_rates, p0, heading0=0.0, pitch0=0.0, keyframes=()) -> Trajectory:
    """A trajectory with the given boundary velocities and rates, integrated exactly (constant
    acceleration per stage), like the optimiser's forward simulation."""
    t = np.asarray(t, float)
    dt = np.diff(t)
    v = np.asarray(velocity, float)
    acc = np.diff(v, axis=0) / dt[:, None]
    pos = np.vstack([p0, p0 + np.cumsum((v[:-1] + v[1:]) / 2 * dt[:, None], axis=0)])
    w = np.asarray(yaw_rate, float)
    body = np.concatenate([[heading0], heading0 + np.cumsum((w[:-1] + w[1:]) / 2 * dt)])
    gr = np.asarray(gimbal_rates, float)
    gy = np.concatenate([[0.0], np.cumsum(gr[:, 0] * dt)])
    gp = np.concatenate([[pitch0], pitch0 + np.cumsum(gr[:, 1] * dt)])
    names = [k[0] for k in keyframes]
    return Trajectory(
        t=t, position=pos, velocity=v, body_heading_rad=body, body_yaw_rate=w, gimbal_yaw_rad=gy, gimbal_pitch_rad=gp,
        force=MASS * (acc - GRAVITY), yaw_torque=np.diff(w) / dt * 0.03, gimbal_rates=gr, mass=MASS,
        yaw_inertia=0.03, keyframe_times=np.array([k[1] for k in keyframes], float), keyframe_names=names,
    )


def arc_trajectory(duration=20.0, dt=0.1, radius=30.0, hold=2.0) -> Trajectory:
    """Hold still, then a quarter circle at 20 m up with the camera turning and tilting, ending at rest."""
    t = np.linspace(0.0, duration, int(round(duration / dt)) + 1)
    s = smooth_step(t, hold, duration)
    ds = np.gradient(s, t)
    ang = s * math.pi / 2
    # Centre at (0, radius): starts at the origin heading east, ends at (radius, radius).
    vel = np.column_stack([radius * np.cos(ang) * ds * math.pi / 2, radius * np.sin(ang) * ds * math.pi / 2,
                           np.zeros_like(t)])
    yaw_rate = ds * math.radians(120.0)
    pitch_rate = np.diff(-math.radians(30.0) * s) / np.diff(t)
    rates = np.column_stack([np.zeros(len(t) - 1), pitch_rate])
    return build(t, vel, yaw_rate, rates, np.array([0.0, 0.0, 20.0]), heading0=math.radians(80.0),
                 pitch0=math.radians(-10.0), keyframes=[("start", 0.0), ("go", hold), ("end", duration)])


def test_build_integrates_exactly():
    traj = arc_trajectory()
    mid = traj.at_time(traj.t[:-1] + traj.dt / 2)
    # position at the middle of a stage with constant acceleration: mean of ends minus a dt^2/8
    expect = (traj.position[:-1] + traj.position[1:]) / 2 - traj.acceleration * traj.dt**2 / 8
    assert np.allclose(mid.position, expect, atol=1e-9)
    assert np.allclose(traj.position[-1], [30.0, 30.0, 20.0], atol=0.05)
    assert math.isclose(math.degrees(traj.heading_rad[-1]), 200.0, abs_tol=0.5)
    assert math.isclose(math.degrees(traj.pitch_rad[-1]), -40.0, abs_tol=1e-6)
