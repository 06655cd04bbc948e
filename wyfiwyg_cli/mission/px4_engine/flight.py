"""A PX4 mission of NAV_WAYPOINTs flown by the model: the navigator's waypoint logic around
FlightTaskAuto's smoothing, sampled every dt."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.mission.ardupilot_engine.flight import EngineFlight
from wyfiwyg_cli.mission.px4_engine.params import Px4Params
from wyfiwyg_cli.mission.px4_engine.smoothing import PositionSmoothing, Vehicle, VelocitySmoothing

# The model gives up on a waypoint after its leg's straight-line time plus this much (a model bug or a
# heading PX4 would never reach within MIS_YAW_ERR).
STUCK_S = 30.0


class StuckError(RuntimeError):
    """The model never reaches a waypoint (past it at speed while turning, PositionSmoothing's L1 point
    runs on along the leg): PX4 would not either."""

    def __init__(self, waypoint: int):
        super().__init__(f"waypoint {waypoint} was never reached")
        self.waypoint = waypoint


@dataclass(frozen=True)
class Leg:
    """One NAV_WAYPOINT: where (ENU m), the leg's DO_CHANGE_SPEED (m/s, None: unchanged), its hold
    (param1, s: > 0 stops there), its yaw (param4, rad clockwise from north, None: none) and its
    acceptance radius (param2, m, None or 0: NAV_ACC_RAD)."""

    position: Sequence[float]
    speed: float | None = None
    hold_s: float = 0.0
    yaw: float | None = None
    acceptance_m: float | None = None


@dataclass(frozen=True)
class Px4Flight(EngineFlight):
    heading: np.ndarray = None  # (n,) rad clockwise from north, the smoothed yaw setpoint


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class _Heading:
    """HeadingSmoothing: the yaw setpoint as a VelocitySmoothing whose 'velocity' is the heading,
    limited to MPC_YAWRAUTO_MAX (its 'acceleration') and MPC_YAWRAUTO_ACC (its 'jerk')."""

    def __init__(self, params: Px4Params, yaw: float):
        self.s = VelocitySmoothing()
        self.s.max_vel, self.s.max_accel, self.s.max_jerk = 2.0 * math.pi, params.yaw_rate, params.yaw_acc
        self.s.v = _wrap_pi(yaw)

    @property
    def yaw(self) -> float:
        return self.s.v

    def update(self, target: float, dt: float) -> None:
        here = self.s.v
        self.s.update_durations(_wrap_pi(target - here) + here)
        self.s.update_traj(dt)
        self.s.v = _wrap_pi(self.s.v)


def _ned(p) -> list[float]:
    return [float(p[1]), float(p[0]), -float(p[2])]


def fly(start: Sequence[float], legs: Sequence[Leg], params: Px4Params, start_yaw: float = 0.0,
        dt: float = 0.05, start_velocity: Sequence[float] = (0.0, 0.0, 0.0)) -> Px4Flight:
    """Fly NAV_WAYPOINTs from `start` (ENU m, at `start_velocity`, yaw `start_yaw`) as PX4's MISSION would, the
    vehicle tracking the smoothed setpoints exactly. Returns them sampled every dt until the last
    waypoint's hold ends; `arrival` is when each waypoint counts as reached (within its acceptance
    radius and NAV_MC_ALT_RAD, its yaw within MIS_YAW_ERR), `hold_end` when the mission moves on."""
    if not legs:
        raise ValueError("a mission needs at least one leg")
    values = [*start, *start_velocity, start_yaw, dt]
    for leg in legs:
        values += [*leg.position, leg.hold_s, leg.speed or 0.0, leg.yaw or 0.0, leg.acceptance_m or 0.0]
    if not all(math.isfinite(v) for v in values) or dt <= 0 or any(leg.hold_s < 0 for leg in legs):
        raise ValueError("the mission's positions, speeds, holds and yaws must be finite (holds >= 0, dt > 0)")
    step = 1.0 / params.loop_hz
    smooth = PositionSmoothing(params, _ned(start))
    for ax, v in zip(smooth.axes, _ned(start_velocity), strict=True):
        ax.reset(0.0, v, ax.x)
    vehicle = Vehicle(params, _ned(start), _ned(start_velocity))
    heading = _Heading(params, start_yaw)
    targets = [_ned(leg.position) for leg in legs]
    t, i, reached_at = 0.0, 0, None
    arrival, hold_end = [], []
    out_t, out = [0.0], [[*_ned(start), 0.0, 0.0, 0.0, _wrap_pi(start_yaw)]]
    next_sample = dt
    previous = _ned(start)
    yaw_sp = start_yaw
    deadline = STUCK_S + math.dist(previous, targets[0]) / max(legs[0].speed or params.cruise, 0.1)
    while i < len(legs):
        leg = legs[i]
        if leg.speed is not None and leg.speed > 0:
            smooth.cruise = min(leg.speed, params.vel_max_xy)
        smooth.acceptance = leg.acceptance_m if leg.acceptance_m else params.acceptance_radius
        # A hold brakes at the waypoint (mission.cpp brake_for_hold), so does the last one.
        through = leg.hold_s <= 0 and i + 1 < len(legs)
        waypoints = [previous, targets[i], targets[i + 1] if through else targets[i]]
        if leg.yaw is not None:
            yaw_sp = leg.yaw
        smooth.step(waypoints, step, vehicle.pos)
        vehicle.step(smooth.position, smooth.velocity, [ax.a for ax in smooth.axes], step)
        heading.update(yaw_sp, step)
        t += step
        while next_sample <= t + 1e-9:
            out_t.append(next_sample)
            out.append([*vehicle.pos, *vehicle.vel, heading.yaw])
            next_sample += dt
        pos = vehicle.pos
        if reached_at is None:
            here = targets[i]
            near = math.hypot(pos[0] - here[0], pos[1] - here[1]) <= smooth.acceptance
            level = abs(pos[2] - here[2]) <= params.altitude_radius
            aimed = leg.yaw is None or abs(_wrap_pi(leg.yaw - heading.yaw)) < params.yaw_error
            if near and level and aimed:
                reached_at = t
                arrival.append(t)
        if reached_at is not None and t >= reached_at + max(leg.hold_s, 0.0) - 1e-9:
            hold_end.append(t)
            previous, reached_at = targets[i], None
            i += 1
            if i < len(legs):
                deadline = t + STUCK_S + math.dist(previous, targets[i]) / max(legs[i].speed or smooth.cruise, 0.1)
        elif reached_at is None and t > deadline:
            raise StuckError(i)
    arr = np.asarray(out, dtype=float)
    perm = [1, 0, 2]
    sign = np.array([1.0, 1.0, -1.0])
    heading_cw = np.unwrap(arr[:, 6])
    zeros = np.zeros((len(arr), 3))
    return Px4Flight(t=np.asarray(out_t), position=arr[:, 0:3][:, perm] * sign, velocity=arr[:, 3:6][:, perm] * sign,
                     acceleration=zeros, arrival=np.asarray(arrival), hold_end=np.asarray(hold_end),
                     heading=heading_cw)
