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
import shlex

import numpy as np

from wyfiwyg_cli.base.diagnostics import Coded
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


def beyond_gimbal(shot: Shot, k, tol_deg: float) -> bool:
    """A keyframe pitch outside the gimbal's range by more than the tolerance: no timing reaches it."""
    lo, hi = shot.vehicle.gimbal_pitch_range
    return not lo - math.radians(tol_deg) <= k.pitch_rad <= hi + math.radians(tol_deg)


def unreachable_words(shot: Shot, tolerance_m: float, tolerance_deg: float) -> list[str]:
    """Each keyframe that no timing can reach, with the limit or the object that holds it off."""
    from wyfiwyg_cli.optimiser import keepout

    lo, hi = shot.vehicle.gimbal_pitch_range
    bad = [f"{k.label}: pitch {math.degrees(k.pitch_rad):g} deg is beyond the gimbal's range "
           f"(vehicle.gimbal_pitch_range {math.degrees(lo):g}..{math.degrees(hi):g} deg)"
           for k in shot.keyframes if beyond_gimbal(shot, k, tolerance_deg)]
    bad += [f"{k.label}: {d:.2f} m from scene {o.kind} '{o.name}' (scene[{shot.scene.index(o)}]), "
            f"{o.clearance - d:.2f} m inside its {o.clearance:g} m clearance, which every plan keeps: more than "
            f"the {tolerance_m:g} m tolerance (move the keyframe or lower the clearance)"
            for k, o, d in keepout.unreachable_keyframes(shot, tolerance_m)]
    return bad


def segment_minimums(shot: Shot, tolerance_m: float, tolerance_deg: float) -> list[tuple[float, str]]:
    """Per segment: a time in less than which no plan reaches both its keyframes within the tolerance,
    whatever the rest of the shot does (its horizontal and vertical distance, less the tolerance at
    either end, at the vehicle's top speeds, which the plan's inscribed 16-gon never exceeds; its pitch
    change, less the tolerance, at the gimbal's rate), and the limit that sets it."""
    veh = shot.vehicle
    slack_m, slack_rad = 2 * tolerance_m, 2 * math.radians(tolerance_deg)
    out = []
    for a, b in zip(shot.keyframes, shot.keyframes[1:], strict=False):
        step = b.position - a.position
        rise = float(step[2])
        climb = veh.max_ascent_speed if rise > 0 else veh.max_descent_speed
        candidates = [
            (max(0.0, float(np.hypot(step[0], step[1])) - slack_m) / veh.max_horizontal_speed, "horizontal speed"),
            (max(0.0, abs(rise) - slack_m) / climb if climb > 0 else 0.0, "vertical speed"),
        ]
        if veh.gimbal_pitch_rate > 0:
            candidates.append((max(0.0, abs(b.pitch_rad - a.pitch_rad) - slack_rad) / veh.gimbal_pitch_rate,
                               "gimbal pitch rate"))
        out.append(max(candidates, key=lambda c: c[0]))
    return out


def reach_warnings(shot: Shot, tolerance_m: float, tolerance_deg: float) -> list[Coded]:
    """What `validate` says without solving of keyframes the plan will miss: those no timing reaches,
    and each segment asked in less time than it can be flown in, with a time that reaches its end
    (the stop-to-stop time, segment_bounds) and the command that fits the timing."""
    warnings = [Coded("keyframe-unreachable", f"{text}: no timing reaches it")
                for text in unreachable_words(shot, tolerance_m, tolerance_deg)]
    times, holds, keyframes = shot.times, shot.holds, shot.keyframes
    bounds = segment_bounds(shot)
    for i, (least, why) in enumerate(segment_minimums(shot, tolerance_m, tolerance_deg)):
        asked = times[i + 1] - times[i] - holds[i]
        if least > asked * (1 + 1e-9):
            enough = bounds[i][0]
            reach = f"; {math.ceil(enough * 10) / 10:.1f} s stop to stop would reach it" \
                if math.isfinite(enough) else ""
            warnings.append(Coded("keyframe-unreachable", f"{keyframes[i].label} -> {keyframes[i + 1].name} is asked "
                                  f"in {asked:.2f} s but needs at least {least:.2f} s at the vehicle's {why}, so the "
                                  f"plan will miss one of them at least{reach} (`wyfiwyg plan {shlex.quote(shot.file)} "
                                  "--fit-timing` plans at the nearest timing that reaches every keyframe)",
                                  ("keyframes", i + 1)))
    return warnings
