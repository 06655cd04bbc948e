"""The pace of a segment without times: how long cruising it takes, the shot format's "missing times"
rule (docs/shot-format.md). Cruising slows for the turns the path makes (their lateral acceleration
v^2 / r) and takes time to speed up from rest and to stop, besides the length and the camera's turns."""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.shotfile.types import Shot

# Of the vehicle's horizontal acceleration (max_horizontal_force / mass), the part a cruise pace plans
# for, in a turn and from or to rest. The plan is not flown at the mean pace: it swings about it, most
# where it starts from rest (the jerk cost spreads the speeding up over the segments that follow), and
# a turn's acceleration grows with the square of the speed. At half, untimed 15 m orbits in 8 keyframes
# use 44-83 % of the force on the five profiles (at distance / cruise_speed alone: 63-100 %, the limit
# touched on three of them).
CRUISE_ACCEL_FRACTION = 0.5


def turn_curvatures(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per keyframe, two curvatures (1/m) of the horizontal turn the path makes there, 0 at the ends
    and where it goes straight on or only climbs. The path's: the circle through the keyframe and its
    two neighbours, 2 sin(angle) / |neighbour to neighbour|, which the segments either side follow.
    The corner's: the circle that turns the incoming direction into the outgoing one over the shorter
    step, 2 sin(angle / 2) / step, which the keyframe itself is passed on (a 90 deg corner after a
    1 cm step is sharp, a turn back is a circle of half the step). Evenly spaced round a circle, both
    are the circle's."""
    flat = points[:, :2]
    step = np.diff(flat, axis=0)
    length = np.linalg.norm(step, axis=1)
    a, b = step[:-1], step[1:]
    angle = np.arctan2(np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.einsum("ij,ij->i", a, b))
    across = np.linalg.norm(flat[2:] - flat[:-2], axis=1)
    chord = np.minimum(length[:-1], length[1:])
    path = 2 * np.sin(angle) / np.where(across > 0, across, np.inf)
    corner = 2 * np.sin(angle / 2) / np.where(chord > 0, chord, np.inf)
    return np.pad(path, 1), np.pad(corner, 1)


def turn_speed(curvature: np.ndarray, accel: float, drag: float) -> np.ndarray:
    """The speed at which the thrust's horizontal part is `accel` (per kg) on a turn of `curvature`: the
    lateral acceleration v^2 k and, square to it, the drag's drag v, so (v^2 k)^2 + (drag v)^2 = accel^2,
    a quadratic in v^2. Infinite on a straight line without drag."""
    with np.errstate(divide="ignore"):
        return np.sqrt(2 * accel**2 / (np.sqrt(drag**4 + 4 * accel**2 * curvature**2) + drag**2))


def segment_nominal_durations(shot: Shot) -> np.ndarray:
    """Cruise-pace duration of each segment, at least the minimum gap (the shot format's rule)."""
    kfs = shot.keyframes
    p = np.array([k.position for k in kfs])
    h = np.array([k.heading_rad for k in kfs])
    pit = np.array([k.pitch_rad for k in kfs])
    v = shot.vehicle
    accel = CRUISE_ACCEL_FRACTION * v.max_horizontal_force / v.mass
    length = np.linalg.norm(np.diff(p, axis=0), axis=1)
    path, corner = (turn_speed(c, accel, v.drag) for c in turn_curvatures(p))
    # Each segment is cruised no faster than the turns of the path at its two ends let it.
    cruise = np.minimum(v.cruise_speed, np.minimum(path[:-1], path[1:]))
    either_side = np.minimum(np.append(cruise, np.inf), np.insert(cruise, 0, np.inf))
    ends = _keyframe_speeds(shot, np.minimum(corner, either_side), length, accel)
    v1, v2 = ends[:-1], ends[1:]
    # A trapezoid of speed: from v1 up to the top speed (the segment's cruise, or what its length lets
    # it reach) and down to v2 at `accel`; each ramp loses (top - v)^2 / (2 accel top) against the top.
    top = np.minimum(cruise, np.sqrt(accel * length + (v1**2 + v2**2) / 2))
    moving = top > 0
    safe = np.where(moving, top, 1.0)
    d = np.where(moving, length / safe + ((safe - v1) ** 2 + (safe - v2) ** 2) / (2 * accel * safe), 0.0)
    dh = np.abs(np.diff(h)) / v.cruise_yaw_rate
    dp = np.abs(np.diff(pit)) / v.cruise_yaw_rate
    return np.maximum.reduce([d, dh, dp, np.full(len(d), shot.timing.min_gap)])


def _keyframe_speeds(shot: Shot, speed: np.ndarray, length: np.ndarray, accel: float) -> np.ndarray:
    """Per keyframe, the speed the cruise passes it at: `speed` (its corner's, and no faster than the
    segments either side), 0 where the shot is at rest (a rest start or end, a hold), and no faster than
    slowing down to a slower keyframe before or after at `accel` allows: v_i^2 = min over j of v_j^2 +
    2 accel |s_i - s_j| along the path's length s, the keyframes before i and after it each a running
    minimum."""
    kfs = shot.keyframes
    still = np.array([k.hold > 0 for k in kfs])
    still[0] |= shot.timing.start == "rest"
    still[-1] |= shot.timing.end == "rest"
    speed = np.where(still, 0.0, speed)
    reach = 2 * accel * np.concatenate([[0.0], np.cumsum(length)])
    before = np.minimum.accumulate(speed**2 - reach) + reach
    after = np.minimum.accumulate((speed**2 + reach)[::-1])[::-1] - reach
    return np.sqrt(np.maximum(np.minimum(before, after), 0.0))
