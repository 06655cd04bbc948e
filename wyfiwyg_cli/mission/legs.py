"""What is streamed, as time-stamped setpoints in the shot's ENU frame: the approach from wherever
the vehicle is to the first pose, then the plan itself.

The approach is a vertical leg to the first pose's altitude, then a straight horizontal leg, each a
rest-to-rest minimum-jerk (quintic) profile timed so its peak speed and acceleration stay within the
vehicle's cruise speed, climb/descent speeds, half its force authority and its jerk bounds. Both legs join points
that are inside the (convex) fence and altitude band, so they stay inside them as well. Past keep-out
objects (route.py) the horizontal legs are flown higher, above them, or around them, and a vertical
leg descends onto the first pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.mission.route import SAME_POINT_M, route_to
from wyfiwyg_cli.optimiser.trajectory import Trajectory

# Peak speed and acceleration of the quintic s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 over distance 1, time 1.
_PEAK_SPEED = 1.875
_PEAK_ACCEL = 10 / math.sqrt(3)
_PEAK_JERK = 60.0
MIN_LEG_S = 1.0
# m/s^3, for a vehicle whose profile has no jerk bound: gentle, and within every autopilot's shaping
# (ArduCopter's PSC_JERK_XY and PSC_JERK_Z default to 5).
APPROACH_JERK = 2.0


@dataclass
class Setpoints:
    t: np.ndarray  # (M,) s from the start of the stream
    position: np.ndarray  # (M, 3) ENU m, shot frame
    velocity: np.ndarray  # (M, 3)
    acceleration: np.ndarray  # (M, 3)
    yaw: np.ndarray  # (M,) body heading, rad clockwise from north
    gimbal_pitch_rad: np.ndarray  # (M,) rad, + up
    gimbal_yaw_rad: np.ndarray  # (M,) rad relative to the body, + right
    phases: list[tuple[str, float, float]] = field(default_factory=list)  # (name, start s, end s)

    @classmethod
    def empty(cls) -> Setpoints:
        return cls(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0),
                   np.zeros(0), np.zeros(0))

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0

    @property
    def yaw_rate(self) -> np.ndarray:
        """rad/s, what a yaw setpoint carries beside the yaw (without it ArduCopter holds the rate at 0)."""
        return np.gradient(np.unwrap(self.yaw), self.t) if len(self.t) > 1 else np.zeros(len(self.t))

    def phase_at(self, t: float) -> str:
        for name, a, b in self.phases:
            if a - 1e-9 <= t <= b + 1e-9:
                return name
        return ""

    def phase_duration(self, name: str) -> float:
        return sum(b - a for n, a, b in self.phases if n == name)

    def then(self, other: Setpoints) -> Setpoints:
        """`other` appended after this one (its first sample one period after this one's last)."""
        if not len(self.t):
            return other
        period = float(other.t[1] - other.t[0]) if len(other.t) > 1 else 0.1
        shift = self.duration + period - float(other.t[0])
        return Setpoints(
            np.concatenate([self.t, other.t + shift]),
            *(np.concatenate([getattr(self, k), getattr(other, k)]) for k in
              ("position", "velocity", "acceleration", "yaw", "gimbal_pitch_rad", "gimbal_yaw_rad")),
            phases=self.phases + [(n, a + shift, b + shift) for n, a, b in other.phases],
        )


def ahead(t: np.ndarray, x: np.ndarray, lead_s: float) -> np.ndarray:
    """`x` (per column of a 2-D one) as it will be `lead_s` later along `t`, the last value held: what
    to command so that a lag of about that time constant puts out `x` on time. A time shift rather
    than x + lead dx/dt, which a plan's stage-wise constant acceleration would turn into spikes."""
    x = np.asarray(x, float)
    if len(t) < 2 or lead_s <= 0:
        return x
    later = np.minimum(np.asarray(t, float) + lead_s, t[-1])
    if x.ndim == 1:
        return np.interp(later, t, x)
    return np.column_stack([np.interp(later, t, x[:, i]) for i in range(x.shape[1])])


def from_trajectory(traj: Trajectory, rate_hz: float, name: str = "shot") -> Setpoints:
    pose = traj.sample(rate_hz)
    return Setpoints(pose.t, pose.position, pose.velocity, pose.acceleration, pose.body_heading_rad,
                     pose.gimbal_pitch_rad, pose.gimbal_yaw_rad, [(name, 0.0, float(pose.t[-1]))])


def leg_duration(distance: float, speed: float, accel: float, turn: float = 0.0,
                 yaw_rate: float = 1.0, jerk: float = APPROACH_JERK) -> float:
    """Rest-to-rest quintic time for `distance` (and a `turn` of the body) within the given peaks."""
    if distance < SAME_POINT_M and abs(turn) < 1e-3:
        return 0.0
    return max(MIN_LEG_S, _PEAK_SPEED * distance / speed, math.sqrt(_PEAK_ACCEL * distance / accel),
               _PEAK_SPEED * abs(turn) / yaw_rate, (_PEAK_JERK * distance / jerk) ** (1 / 3))


def quintic_leg(start: np.ndarray, end: np.ndarray, yaw0: float, yaw1: float, gimbal0, gimbal1,
                duration: float, rate_hz: float, name: str) -> Setpoints:
    """Rest-to-rest minimum-jerk motion from `start` to `end`, yaw and gimbal (pitch, yaw) alongside."""
    count = max(2, int(math.ceil(duration * rate_hz)) + 1)
    t = np.linspace(0.0, duration, count)
    tau = t / duration
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2 / duration
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    delta = np.asarray(end, float) - np.asarray(start, float)
    g0, g1 = np.asarray(gimbal0, float), np.asarray(gimbal1, float)
    return Setpoints(
        t, start + s[:, None] * delta, ds[:, None] * delta, dds[:, None] * delta,
        yaw0 + s * (yaw1 - yaw0), g0[0] + s * (g1[0] - g0[0]), g0[1] + s * (g1[1] - g0[1]),
        [(name, 0.0, duration)],
    )


def _vertical_duration(vehicle, dz: float) -> float:
    speed = vehicle.max_ascent_speed if dz > 0 else vehicle.max_descent_speed
    accel = 0.5 * min(vehicle.max_thrust - vehicle.hover_thrust, vehicle.hover_thrust - vehicle.min_thrust) \
        / vehicle.mass
    return leg_duration(abs(dz), min(speed, vehicle.cruise_speed), accel,
                        jerk=vehicle.max_vertical_jerk or APPROACH_JERK)


def approach(vehicle, start: np.ndarray, start_yaw: float, traj: Trajectory, rate_hz: float,
             route=None) -> Setpoints:
    """From `start` (ENU, shot frame) to the plan's first pose along `route` (route.Route: vertical,
    horizontal legs, vertical; by default the climb to the first pose's altitude and the straight
    leg), stopping at each corner."""
    first = traj.at_time(0.0)
    target = np.asarray(first.position, float)
    yaw1 = float(first.body_heading_rad)
    # Turn the short way, then land on the plan's unwrapped heading so the join is continuous.
    yaw0 = yaw1 + (start_yaw - yaw1 + math.pi) % (2 * math.pi) - math.pi
    gimbal1 = (float(first.gimbal_pitch_rad), float(first.gimbal_yaw_rad))
    accel = 0.5 * vehicle.max_horizontal_force / vehicle.mass
    route = route if route is not None else route_to(start, target, [])
    pts = route.points
    jerk = vehicle.max_horizontal_jerk or APPROACH_JERK
    # The turn is flown on the first horizontal leg; the legs around objects after it keep the heading.
    legs_ = [(pts[0], pts[1], yaw0, yaw0, _vertical_duration(vehicle, pts[1, 2] - pts[0, 2]), "climb")]
    for k in range(1, len(pts) - 2):
        turn = (yaw0, yaw1) if k == 1 else (yaw1, yaw1)
        legs_.append((pts[k], pts[k + 1], *turn, leg_duration(float(np.linalg.norm(pts[k + 1, :2] - pts[k, :2])),
                                                              vehicle.cruise_speed, accel, turn[1] - turn[0],
                                                              vehicle.cruise_yaw_rate, jerk), "approach"))
    legs_.append((pts[-2], target, yaw1, yaw1, _vertical_duration(vehicle, target[2] - pts[-2, 2]), "descent"))
    legs = Setpoints.empty()
    for a, b, y0, y1, duration, name in legs_:
        if duration > 0:
            legs = legs.then(quintic_leg(a, b, y0, y1, gimbal1, gimbal1, duration, rate_hz, name))
    return legs


def exit_duration(vehicle, end: str, last: np.ndarray, home: np.ndarray) -> float:
    """How long the end action takes (for the endurance check): the autopilot flies it."""
    if end == "hold":
        return 0.0
    descent = max(float(last[2]), 0.0) / vehicle.max_descent_speed
    if end == "land":
        return descent
    return float(np.linalg.norm(np.asarray(last[:2]) - np.asarray(home[:2]))) / vehicle.cruise_speed + descent
