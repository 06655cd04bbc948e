"""Quantities a preview plots, derived from a Trajectory and its vehicle (vectorised, SI units)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base.geo import wrap_deg_180
from wyfiwyg_cli.shotfile.vehicle import G


def compass_deg(deg):
    """Headings in degrees (unwrapped, any number of turns) as every picture writes them: clockwise
    from north in (-180, 180]."""
    return -wrap_deg_180(-np.asarray(deg, float))


def compass_text(deg: float) -> str:
    """A heading in whole degrees, rounded before it is wrapped (179.6 reads 180, never -180)."""
    return f"{float(compass_deg(round(float(deg)))) + 0.0:.0f}"


def _fraction(steps: np.ndarray) -> np.ndarray:
    """Cumulative share of a non-negative quantity, from 0 to 1 (all zero if nothing accumulates)."""
    total = np.concatenate([[0.0], np.cumsum(steps)])
    return total / total[-1] if total[-1] > 0 else np.zeros_like(total)


def path_progress(traj) -> np.ndarray:
    """(N+1,) fraction of the path length flown at each stage boundary."""
    return _fraction(np.linalg.norm(np.diff(traj.position, axis=0), axis=1))


def turn_progress(traj) -> np.ndarray:
    """(N+1,) fraction of the camera's total turn (distance in heading, pitch) done at each boundary."""
    return _fraction(np.hypot(np.diff(traj.heading_rad), np.diff(traj.pitch_rad)))


@dataclass(frozen=True)
class ForceUse:
    """Per stage, |u - mid| / half-range of each bounded input: 1 means the bound is touched."""

    horizontal_force: np.ndarray
    thrust: np.ndarray
    yaw_torque: np.ndarray
    gimbal_yaw_rate: np.ndarray
    gimbal_pitch_rate: np.ndarray

    def items(self) -> list[tuple[str, np.ndarray]]:
        return [("horizontal force", self.horizontal_force), ("thrust", self.thrust),
                ("yaw torque", self.yaw_torque), ("gimbal yaw rate", self.gimbal_yaw_rate),
                ("gimbal pitch rate", self.gimbal_pitch_rate)]


def force_use(traj, vehicle) -> ForceUse:
    # The same definitions as the summary's max_force_use (metrics.force_use), one curve per input.
    mid = (vehicle.max_thrust + vehicle.min_thrust) / 2
    half = (vehicle.max_thrust - vehicle.min_thrust) / 2
    return ForceUse(
        horizontal_force=vehicle.horizontal_force_use(traj.force[:, :2], traj.velocity[:-1, :2]),
        thrust=_use(traj.force[:, 2] - mid, half),
        yaw_torque=_use(traj.yaw_torque, vehicle.max_yaw_torque),
        gimbal_yaw_rate=_use(traj.gimbal_rates[:, 0], vehicle.gimbal_yaw_rate),
        gimbal_pitch_rate=_use(traj.gimbal_rates[:, 1], vehicle.gimbal_pitch_rate),
    )


def _use(value: np.ndarray, half_range: float) -> np.ndarray:
    """|value| / half_range; an axis with no range (a gimbal without yaw) is never used."""
    if half_range <= 0:
        return np.zeros_like(value)
    return np.abs(value) / half_range


def acceleration_limits(vehicle) -> tuple[float, float, float]:
    """(largest horizontal, lowest vertical, highest vertical) acceleration the force bounds allow."""
    m = vehicle.mass
    return vehicle.max_horizontal_force / m, vehicle.min_thrust / m - G, vehicle.max_thrust / m - G
