"""A plan file (`*.plan.json`) read as a flight: its samples, in its shot's frame, and its shot, whose
version, vehicle and scene the imported shot keeps."""

from __future__ import annotations

from wyfiwyg_cli.recordings.track import Track


def read(path: str, default_pitch: float) -> Track:
    from wyfiwyg_cli.optimiser.planfile import load_plan

    result = load_plan(path)  # verified, as every reader of a plan does
    traj, shot = result.trajectory, result.shot
    return Track(file=path, format="plan", t=traj.t.copy(), heading_rad=traj.heading_rad.copy(),
                 pitch_rad=traj.pitch_rad.copy(), angle_source="the plan's camera heading and pitch",
                 enu=traj.position.copy(), origin=shot.origin, sensed=False, shot=shot)
