"""The common types of recorded flights: `Track`, what one reader found in its file, and `Recording`,
the same flight cleaned and placed in a local ENU frame (what import-flight and compare consume).

Angles are radians (camera heading clockwise from north, pitch negative down); times seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.base.geo import Origin


@dataclass
class Track:
    """One reader's output, in the file's own frame. Exactly one of `enu` and `geodetic` is set."""

    file: str
    format: str  # a FORMATS key
    t: np.ndarray  # (M,) s, as the file counts them (NaN everywhere when `timed` is False)
    heading_rad: np.ndarray  # (M,) rad, camera
    pitch_rad: np.ndarray  # (M,) rad, camera
    angle_source: str  # told to the user: where the camera angles came from
    enu: np.ndarray | None = None  # (M, 3) m in the frame of `origin` (None: an unknown place)
    geodetic: np.ndarray | None = None  # (M, 3) lat deg, lon deg, alt m AMSL (or above `origin` if relative)
    origin: Origin | None = None  # the frame of `enu`, or the take-off point the file names
    relative_alt: bool = False  # geodetic altitudes are heights above the origin's ground
    vehicle_log: bool = False  # recorded by a vehicle: may start and end on the ground
    timed: bool = True  # False for missions (waypoints without times)
    sensed: bool = True  # positions measured (GPS, estimators: they glitch), False for a rendered camera
    holds: np.ndarray | None = None  # (M,) s to stay at each waypoint (missions)
    notes: list[str] = field(default_factory=list)
    shot: object = None  # a plan file's Shot: the imported shot keeps its version, vehicle and scene


@dataclass
class Recording:
    """A cleaned flight: samples in time order, times from the first kept sample."""

    file: str
    format: str
    t: np.ndarray  # (M,) s from the first kept sample (NaN when untimed)
    position: np.ndarray  # (M, 3) ENU m from `origin`
    heading_rad: np.ndarray  # (M,) rad, unwrapped along the samples
    pitch_rad: np.ndarray  # (M,) rad
    origin: Origin | None
    angle_source: str
    timed: bool = True
    holds: np.ndarray | None = None
    log_start: float = 0.0  # s, the kept part's start in the log's own time (from its first sample)
    samples_read: int = 0
    gaps: list[tuple[float, float]] = field(default_factory=list)  # (start, end) s, recording time
    on_ground: tuple[bool, bool] = (False, False)  # a vehicle log's kept part starts / ends on the ground
    notes: list[str] = field(default_factory=list)  # what was cleaned, and other facts worth telling
    shot: object = None  # Track.shot

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.timed else float("nan")

    def interpolate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, heading and pitch at `times` (s, recording time), linear between samples."""
        times = np.asarray(times, float)
        pos = np.column_stack([np.interp(times, self.t, self.position[:, i]) for i in range(3)])
        return pos, np.interp(times, self.t, self.heading_rad), np.interp(times, self.t, self.pitch_rad)
