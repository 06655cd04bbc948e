"""Trajectory: the zero-order-hold solution of the model, per stage, with evaluation at any time.

Everything after the optimiser (plan files, previews, exports, flight) consumes this type. Angles
are radians; headings are clockwise from north (compass), unwrapped; ENU metres.
Between stages the trajectory is the exact ZOH solution: constant force and torque, so position
and body yaw are quadratic and the gimbal angles linear within a stage.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.shotfile.vehicle import G

GRAVITY = np.array([0.0, 0.0, -G])


@dataclass
class Pose:
    """The trajectory at one time (scalars, or arrays when evaluated at many times)."""

    t: np.ndarray
    position: np.ndarray  # (..., 3)
    velocity: np.ndarray  # (..., 3)
    acceleration: np.ndarray  # (..., 3)
    body_heading_rad: np.ndarray
    body_yaw_rate: np.ndarray
    gimbal_yaw_rad: np.ndarray
    gimbal_pitch_rad: np.ndarray

    @property
    def heading_rad(self) -> np.ndarray:
        """Camera heading = body heading + gimbal yaw (relative to the body)."""
        return self.body_heading_rad + self.gimbal_yaw_rad

    @property
    def pitch_rad(self) -> np.ndarray:
        return self.gimbal_pitch_rad


@dataclass
class Trajectory:
    t: np.ndarray  # (N+1,) s, stage boundaries, t[0] = 0, t[-1] = duration
    position: np.ndarray  # (N+1, 3) m ENU
    velocity: np.ndarray  # (N+1, 3) m/s
    body_heading_rad: np.ndarray  # (N+1,) rad
    body_yaw_rate: np.ndarray  # (N+1,) rad/s
    gimbal_yaw_rad: np.ndarray  # (N+1,) rad, relative to the body
    gimbal_pitch_rad: np.ndarray  # (N+1,) rad
    force: np.ndarray  # (N, 3) N, the commanded force (gravity not included)
    yaw_torque: np.ndarray  # (N,) N m
    gimbal_rates: np.ndarray  # (N, 2) rad/s, (yaw rate, pitch rate)
    mass: float
    yaw_inertia: float
    keyframe_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    keyframe_names: list[str] = field(default_factory=list)

    # ---- shape
    @property
    def stages(self) -> int:
        return len(self.t) - 1

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    # ---- per-stage derived quantities
    @property
    def acceleration(self) -> np.ndarray:
        """(N, 3) the constant acceleration of each stage, F/m + g."""
        return self.force / self.mass + GRAVITY

    @property
    def yaw_acceleration(self) -> np.ndarray:
        return self.yaw_torque / self.yaw_inertia

    @property
    def heading_rad(self) -> np.ndarray:
        """(N+1,) camera heading at the stage boundaries."""
        return self.body_heading_rad + self.gimbal_yaw_rad

    @property
    def pitch_rad(self) -> np.ndarray:
        return self.gimbal_pitch_rad

    @property
    def speed(self) -> np.ndarray:
        return np.linalg.norm(self.velocity, axis=1)

    @property
    def jerk(self) -> np.ndarray:
        """(N-1, 3) jerk between consecutive stages, (a[i+1] - a[i]) / dt."""
        return np.diff(self.acceleration, axis=0) / self.dt

    # ---- evaluation between stages
    def at_time(self, t) -> Pose:
        """The exact ZOH solution at time(s) t (clamped to [0, duration])."""
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        n = self.stages
        i = np.minimum((tt / self.dt).astype(int), n - 1)
        # Guard against floating error in tt / dt near boundaries.
        i = np.clip(i - (self.t[i] > tt), 0, n - 1)
        tau = tt - self.t[i]
        acc = self.acceleration[i]
        tau3 = tau[..., None]
        pos = self.position[i] + self.velocity[i] * tau3 + 0.5 * acc * tau3**2
        vel = self.velocity[i] + acc * tau3
        yaw_acc = self.yaw_acceleration[i]
        body = self.body_heading_rad[i] + self.body_yaw_rate[i] * tau + 0.5 * yaw_acc * tau**2
        body_rate = self.body_yaw_rate[i] + yaw_acc * tau
        gy = self.gimbal_yaw_rad[i] + self.gimbal_rates[i, 0] * tau
        gp = self.gimbal_pitch_rad[i] + self.gimbal_rates[i, 1] * tau
        return Pose(tt, pos, vel, acc, body, body_rate, gy, gp)

    def sample(self, rate_hz: float) -> Pose:
        """The trajectory at a fixed rate, both ends included (for streaming, video, exports)."""
        count = max(2, int(math.floor(self.duration * rate_hz + 1e-9)) + 1)
        times = np.linspace(0.0, (count - 1) / rate_hz, count)
        if times[-1] < self.duration - 1e-9:
            times = np.append(times, self.duration)
        return self.at_time(np.minimum(times, self.duration))

    # ---- files
    def to_samples(self) -> dict[str, list]:
        """Plan-file columns, one entry per stage boundary, in the shot format's units (degrees)."""
        n = self.stages
        acc = np.vstack([self.acceleration, self.acceleration[-1:]]) if n else np.zeros((1, 3))

        def pad(a):
            return np.concatenate([a, a[-1:]]) if len(a) else a

        cols = {
            "t": self.t,
            "east": self.position[:, 0], "north": self.position[:, 1], "up": self.position[:, 2],
            "v_east": self.velocity[:, 0], "v_north": self.velocity[:, 1], "v_up": self.velocity[:, 2],
            "a_east": acc[:, 0], "a_north": acc[:, 1], "a_up": acc[:, 2],
            "heading": np.degrees(self.heading_rad), "pitch": np.degrees(self.pitch_rad),
            "body_heading": np.degrees(self.body_heading_rad),
            "body_yaw_rate": np.degrees(self.body_yaw_rate),
            "gimbal_yaw": np.degrees(self.gimbal_yaw_rad), "gimbal_pitch": np.degrees(self.gimbal_pitch_rad),
            "force_east": pad(self.force[:, 0]), "force_north": pad(self.force[:, 1]),
            "force_up": pad(self.force[:, 2]),
            "yaw_torque": pad(self.yaw_torque),
            "gimbal_yaw_rate": np.degrees(pad(self.gimbal_rates[:, 0])),
            "gimbal_pitch_rate": np.degrees(pad(self.gimbal_rates[:, 1])),
        }
        return {k: np.round(np.asarray(v, float), 9).tolist() for k, v in cols.items()}

    @classmethod
    def from_samples(cls, samples: dict, mass: float, yaw_inertia: float,
                     keyframe_times=(), keyframe_names=()) -> Trajectory:
        """Rebuild from plan-file columns (the inverse of `to_samples`)."""
        s = {k: np.asarray(v, dtype=float) for k, v in samples.items()}
        rad = np.radians
        return cls(
            t=s["t"],
            position=np.column_stack([s["east"], s["north"], s["up"]]),
            velocity=np.column_stack([s["v_east"], s["v_north"], s["v_up"]]),
            body_heading_rad=rad(s["body_heading"]),
            body_yaw_rate=rad(s["body_yaw_rate"]),
            gimbal_yaw_rad=rad(s["gimbal_yaw"]),
            gimbal_pitch_rad=rad(s["gimbal_pitch"]),
            force=np.column_stack([s["force_east"], s["force_north"], s["force_up"]])[:-1],
            yaw_torque=s["yaw_torque"][:-1],
            gimbal_rates=rad(np.column_stack([s["gimbal_yaw_rate"], s["gimbal_pitch_rate"]]))[:-1],
            mass=mass,
            yaw_inertia=yaw_inertia,
            keyframe_times=np.asarray(keyframe_times, float),
            keyframe_names=list(keyframe_names),
        )
