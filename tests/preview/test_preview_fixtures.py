"""Synthetic plans for the preview tests: a shot file and a Trajectory that flies it exactly enough
(min-jerk segments between keyframes, integrated with the model's zero-order hold), no solver."""

from __future__ import annotations

import textwrap

import numpy as np

from wyfiwyg_cli.optimiser.metrics import summary_figures
from wyfiwyg_cli.optimiser.planner import PlanResult
from wyfiwyg_cli.optimiser.trajectory import GRAVITY, Trajectory
from wyfiwyg_cli.shotfile.load import load_shot

CHURCH = """\
version: 1
name: church reveal
origin: {lat: 41.9022, lon: 12.4539, alt: 30}
limits: {max_altitude: 80, max_distance: 150, fence: [[-60, -80], [70, -80], [70, 90], [-60, 90]]}
camera: {hfov: 60, aspect: 1.5}
keyframes:
  - {position: [0, -60, 3], heading: 0, pitch: 0, time: 0}
  - {position: [0, -40, 20], look_at: [0, 40, 30], time: 6}
  - {position: [25, -10, 35], heading: -30, pitch: -20, time: 14}
scene:
  - {name: dome, box: {center: [0, 40, 25], size: [30, 30, 50]}}
  - {name: statue, point: [0, -20, 2]}
  - {ground: {size: 240}}
"""


def _min_jerk(tau):
    """Position, velocity and acceleration shapes of a rest-to-rest min-jerk move, tau in [0, 1]."""
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = 30 * tau**2 - 60 * tau**3 + 30 * tau**4
    dds = 60 * tau - 180 * tau**2 + 120 * tau**3
    return s, ds, dds


def fly_keyframes(shot, dt: float = 0.05) -> Trajectory:
    times = shot.times
    n = round(times[-1] / dt)
    t = np.arange(n + 1) * times[-1] / n
    dt = float(t[1])
    mid = t[:-1] + dt / 2
    seg = np.clip(np.searchsorted(times, mid, side="right") - 1, 0, len(times) - 2)
    t0, t1 = times[seg], times[seg + 1]
    span = t1 - t0
    _, _, dds = _min_jerk((mid - t0) / span)
    pos = np.array([k.position for k in shot.keyframes])
    acc = (pos[seg + 1] - pos[seg]) * (dds / span**2)[:, None]
    vel = np.vstack([np.zeros(3), np.cumsum(acc * dt, axis=0)])
    position = pos[0] + np.vstack([np.zeros(3), np.cumsum(vel[:-1] * dt + 0.5 * acc * dt**2, axis=0)])

    def angle(values):
        """Exact at stage boundaries: the boundary values of the min-jerk angle path, linear between."""
        bseg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        s, _, _ = _min_jerk(np.clip((t - times[bseg]) / (times[bseg + 1] - times[bseg]), 0, 1))
        return values[bseg] + (values[bseg + 1] - values[bseg]) * s

    heading = angle(np.array([k.heading_rad for k in shot.keyframes]))
    pitch = angle(np.array([k.pitch_rad for k in shot.keyframes]))
    rates = np.column_stack([np.zeros(n), np.diff(pitch) / dt])
    veh = shot.vehicle
    return Trajectory(
        t=t, position=position, velocity=vel,
        # Body yaw as a ZOH of constant rate per stage: the torque is zero, the rate jumps.
        body_heading_rad=heading, body_yaw_rate=np.concatenate([np.diff(heading) / dt, [0.0]]),
        gimbal_yaw_rad=np.zeros(n + 1), gimbal_pitch_rad=pitch,
        force=veh.mass * (acc - GRAVITY), yaw_torque=np.zeros(n), gimbal_rates=rates,
        mass=veh.mass, yaw_inertia=1e9,
        keyframe_times=times, keyframe_names=[k.name for k in shot.keyframes],
    )


def make_result(tmp_path, text: str = CHURCH, name: str = "church.yaml") -> PlanResult:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    shot = load_shot(path)
    traj = fly_keyframes(shot)
    summary = {"name": shot.name, "file": str(path), "duration_s": traj.duration,
               **summary_figures(traj, shot)}
    return PlanResult(shot=shot, trajectory=traj, summary=summary, warnings=[])
