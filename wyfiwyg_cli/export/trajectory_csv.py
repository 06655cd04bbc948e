"""The sampled trajectory as CSV, one row per stage boundary, every column named with its unit.

Needs no origin; with one, latitude, longitude, the altitude above mean sea level and the height above
the ground (over the shot's terrain model, or without one the flat ground at the take-off height the
plan assumed: `up`) are added.
"""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base.geo import enu_to_geodetic
from wyfiwyg_cli.export._text import format_table
from wyfiwyg_cli.export.heights import above_ground
from wyfiwyg_cli.optimiser.trajectory import Trajectory


def trajectory_columns(traj: Trajectory, origin=None, ground=None) -> dict[str, np.ndarray]:
    acc = np.vstack([traj.acceleration, traj.acceleration[-1:]])
    cols = {
        "t_s": traj.t,
        "east_m": traj.position[:, 0], "north_m": traj.position[:, 1], "up_m": traj.position[:, 2],
        "v_east_mps": traj.velocity[:, 0], "v_north_mps": traj.velocity[:, 1],
        "v_up_mps": traj.velocity[:, 2],
        "a_east_mps2": acc[:, 0], "a_north_mps2": acc[:, 1], "a_up_mps2": acc[:, 2],
        "speed_mps": traj.speed,
        "heading_deg": np.degrees(traj.heading_rad), "pitch_deg": np.degrees(traj.pitch_rad),
        "body_heading_deg": np.degrees(traj.body_heading_rad), "gimbal_yaw_deg": np.degrees(traj.gimbal_yaw_rad),
        "gimbal_pitch_deg": np.degrees(traj.gimbal_pitch_rad),
    }
    if origin is not None:
        lat, lon, alt = enu_to_geodetic(traj.position, origin)
        cols |= {"lat_deg": lat, "lon_deg": lon, "alt_amsl_m": alt,
                 "above_ground_m": above_ground(traj.position, ground)}
    return cols


_DIGITS = {"t_s": 4, "lat_deg": 8, "lon_deg": 8}


def trajectory_csv(traj: Trajectory, origin=None, ground=None) -> str:
    cols = trajectory_columns(traj, origin, ground)
    table = np.column_stack(list(cols.values()))
    return ",".join(cols) + "\n" + format_table(table, [_DIGITS.get(k, 4) for k in cols])
