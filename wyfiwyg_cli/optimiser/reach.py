"""How long a segment takes at most under the vehicle's limits: the time of a stop-to-stop move between
its two keyframes (speed, force, jerk; climb or descent; body yaw; gimbal pitch), with a margin for the
smoothness the plan also prices. No solve: `plan` names it in a missed keyframe's warning, and the
nearest feasible timing (fit_timing) starts its search there.

Why it is enough: a stop at both keyframes can always be flown in that time whatever the rest of the
shot does (the neighbours then start and end at rest too), and the margin leaves the plan room to
round off the corners rather than miss the keyframe (at the bare minimum time every switch of the force
is a jerk that costs more than half a metre of keyframe error). tests/test_fit_timing.py checks it.
"""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.shotfile.polygons import POLYGON_SIDES
from wyfiwyg_cli.shotfile.types import Shot
from wyfiwyg_cli.shotfile.vehicle import G

MARGIN = 1.2
POLYGON = math.cos(math.pi / POLYGON_SIDES)  # the 16-gon's inner radius: the bound in its worst direction


def rest_to_rest(distance: float, speed: float, accel: float, jerk: float | None = None) -> float:
    """Time to move `distance` from rest to rest with speed, acceleration and (optionally) jerk capped:
    the trapezoid L/v + v/a, or the triangle 2 sqrt(L/a) when it never reaches v, plus a/j for each
    jerk-limited ramp pair (an upper bound of the S-curve's time). Infinite where the vehicle cannot
    move that way at all (a thrust range short of hovering gives no vertical acceleration)."""
    if distance <= 0:
        return 0.0
    if speed <= 0 or accel <= 0:
        return math.inf
    top = min(speed, math.sqrt(distance * accel))
    return distance / top + top / accel + (accel / jerk if jerk else 0.0)


def segment_bounds(shot: Shot) -> list[tuple[float, str]]:
    """Per segment (keyframe i to i + 1): a time that is enough (infinite: none is known), and the limit
    that sets it."""
    veh = shot.vehicle
    force = POLYGON * veh.max_horizontal_force / veh.mass
    # The thrust also holds the drag: cruise no faster than where half the force goes to it.
    speed = POLYGON * veh.max_horizontal_speed
    if veh.drag > 0:
        speed = min(speed, 0.5 * force / veh.drag)
    accel = force - veh.drag * speed
    climb_accel = min(veh.max_thrust / veh.mass - G, G - veh.min_thrust / veh.mass)
    yaw_accel = veh.max_yaw_torque / veh.yaw_inertia
    out = []
    for a, b in zip(shot.keyframes, shot.keyframes[1:], strict=False):
        step = b.position - a.position
        flat = float(np.hypot(step[0], step[1]))
        rise = float(step[2])
        candidates = [
            (rest_to_rest(flat, speed, accel, veh.max_horizontal_jerk),
             "horizontal speed" if flat >= speed**2 / accel else "horizontal force"),
            (rest_to_rest(abs(rise), veh.max_ascent_speed if rise > 0 else veh.max_descent_speed, climb_accel,
                          veh.max_vertical_jerk), "vertical speed"),
            (rest_to_rest(abs(b.heading_rad - a.heading_rad), veh.max_yaw_rate, yaw_accel), "body yaw rate"),
            (rest_to_rest(abs(b.pitch_rad - a.pitch_rad), veh.gimbal_pitch_rate, math.inf), "gimbal pitch rate"),
        ]
        time, why = max(candidates, key=lambda c: c[0])
        out.append((MARGIN * time, why))
    return out
