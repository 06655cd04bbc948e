"""The shot as the rest of the program sees it (docs/shot-format.md is the contract): dataclasses in SI
units and radians, the format's defaults and the magnitudes its numbers may have. Degrees exist only in
the file; `shotfile.load` builds these from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.shotfile import vehicle as vehicle_mod
from wyfiwyg_cli.shotfile.polygons import polygon_halfplanes, regular_polygon_halfplanes
from wyfiwyg_cli.shotfile.yamlmarks import Marks

NADIR_TOLERANCE = math.radians(0.5)


# Published default weights (see the README): with them, keyframes that the limits let the vehicle
# reach are hit within 5 cm and 0.5 deg on every bundled shot.
DEFAULT_WEIGHTS = {"position": 1000.0, "orientation": 1000.0, "smoothness": 1.0, "time": 1.0}
DEFAULT_LIMITS = {"min_altitude": 0.0, "max_altitude": 120.0}
DEFAULT_CLEARANCE = 2.0  # m, version 2: how far the path keeps from every keep-out object
# m, with a terrain model: how far above the ground the path keeps; SRTM's own heights err by about
# 10 m (16 m at 90 %), so less than this would trust the model beyond what it knows.
DEFAULT_GROUND_CLEARANCE = 10.0
DEFAULT_MAX_ABOVE_GROUND = 120.0  # m, with a terrain model: the rule pilots fly under (120 m, 400 ft)
VERSIONS = (1, 2)  # version 2: scene boxes and cylinders are keep-out volumes
DEFAULT_TIMING = {"dt": 0.05, "start": "rest", "end": "rest"}

# Magnitudes a shot's numbers may have: far beyond any real shot, small enough that no product, square
# or sum of them in the QP or the checks overflows or loses the metres (a plan of 1e300 m is all NaN).
MAX_COORDINATE_M = 100_000.0  # positions, targets, fences, scene objects and altitudes: 100 km
MAX_TIME_S = 100_000.0  # keyframe times and holds (the planner's stage cap at timing.dt 1 s)
MAX_WEIGHT = 1e6  # weights.position, orientation, smoothness and time; smoothness at least 1/MAX_WEIGHT
MAX_KEYFRAME_WEIGHT = 100.0
MAX_MAGNITUDE = 1e9  # any other number (vehicle limits, headings in degrees)

SOLID_KINDS = ("box", "cylinder")  # keep-out volumes in version 2
SCENE_KINDS = ("box", "cylinder", "point", "ground")


@dataclass(frozen=True)
class Limits:
    min_altitude: float = 0.0
    max_altitude: float = 120.0
    fence: np.ndarray | None = None  # (K, 2) east/north, counter-clockwise
    max_distance: float | None = None
    clearance: float = DEFAULT_CLEARANCE  # m, version 2: the scene objects' clearance unless they set one
    ground_clearance: float = DEFAULT_GROUND_CLEARANCE  # m above the terrain model's ground (with a model)
    max_above_ground: float | None = None  # m above the model's ground, a hard limit (with a model)

    def halfplanes(self) -> tuple[np.ndarray, np.ndarray]:
        """Horizontal envelope as G @ [e, n] <= h: the fence's edges and the distance 16-gon."""
        rows, rhs = [], []
        if self.fence is not None:
            g, h = polygon_halfplanes(self.fence)
            rows.append(g)
            rhs.append(h)
        if self.max_distance is not None:
            g, h = regular_polygon_halfplanes(self.max_distance)
            rows.append(g)
            rhs.append(h)
        if not rows:
            return np.zeros((0, 2)), np.zeros(0)
        return np.vstack(rows), np.concatenate(rhs)


@dataclass(frozen=True)
class Timing:
    dt: float = 0.05
    start: str = "rest"
    end: str = "rest"

    @property
    def min_gap(self) -> float:
        return max(3 * self.dt, 0.2)


@dataclass(frozen=True)
class Weights:
    position: float
    orientation: float
    smoothness: float
    time: float


@dataclass(frozen=True)
class Camera:
    hfov: float  # rad
    aspect: float


@dataclass(frozen=True)
class SceneObject:
    """One scene object. Boxes and cylinders of a version 2 shot are keep-out volumes (unless the file
    says `keep_out: false`): the path keeps `clearance` metres from them (wyfiwyg_cli/scene.py is
    their geometry). Points and the ground are for previews only."""

    kind: str  # box | cylinder | point | ground
    name: str
    center: np.ndarray | None = None
    size: np.ndarray | None = None  # extents in the object's frame (a cylinder's: 2r, 2r, height); ground: 1-vector
    heading_rad: float = 0.0  # a box's y axis clockwise from north (0: x east, y north)
    radius: float = 0.0  # m, a cylinder's
    clearance: float = 0.0  # m, the object's own or the shot's (limits.clearance)
    keep_out: bool = False  # resolved: a version 2 box or cylinder that did not opt out
    above_ground: float | None = None  # m from the terrain model's ground to its base: as given (center [e, n])

    @property
    def solid(self) -> bool:
        return self.kind in SOLID_KINDS


@dataclass
class Keyframe:
    index: int
    name: str
    position: np.ndarray  # (3,) ENU m
    heading_rad: float  # clockwise from north, unwrapped along the shot
    pitch_rad: float  # negative down
    time: float  # s, filled in when the file has none
    time_given: bool
    hold: float = 0.0
    weight: float = 1.0
    turn: str | None = None
    look_at: np.ndarray | None = None
    above_ground: float | None = None  # m over the terrain model's ground: as given, then as resolved
    look_at_above_ground: float | None = None  # the look_at point's, as given ({position: [e, n], above_ground})

    @property
    def label(self) -> str:
        return f"keyframes[{self.index}] ({self.name})"


@dataclass
class Shot:
    name: str
    file: str
    vehicle: vehicle_mod.Vehicle
    limits: Limits
    timing: Timing
    weights: Weights
    camera: Camera
    keyframes: list[Keyframe]
    origin: Origin | None = None
    scene: list[SceneObject] = field(default_factory=list)
    version: int = 2
    raw: dict = field(default_factory=dict)
    marks: Marks | None = None
    warnings: list[str] = field(default_factory=list)  # about the file as read (plan and validate show them)
    # The ground (a wyfiwyg_cli.terrain Terrain) when the shot or --terrain names a model, and the take-off
    # point's height AMSL that `up` is measured from (origin.alt, or the model's ground at the origin).
    terrain: object | None = None
    ground_alt: float | None = None

    @property
    def times(self) -> np.ndarray:
        return np.array([k.time for k in self.keyframes])

    @property
    def holds(self) -> np.ndarray:
        return np.array([k.hold for k in self.keyframes])

    @property
    def duration(self) -> float:
        return self.keyframes[-1].time + self.keyframes[-1].hold

    def with_times(self, times) -> Shot:
        """The same shot with new keyframe times (all marked as given)."""
        import copy

        out = copy.copy(self)
        out.keyframes = [copy.copy(k) for k in self.keyframes]
        for k, t in zip(out.keyframes, times, strict=True):
            k.time = float(t)
            k.time_given = True
        return out

    def to_dict(self) -> dict:
        """The shot as parsed, in the file's units and a valid shot file itself: every time explicit,
        headings unwrapped, look_at resolved into heading and pitch, the vehicle as its full mapping."""
        kfs = []
        for k in self.keyframes:
            d = {
                "name": k.name,
                "position": [float(x) for x in k.position],
                "heading": math.degrees(k.heading_rad),
                "pitch": math.degrees(k.pitch_rad),
                "time": k.time,
                "hold": k.hold,
                "weight": k.weight,
            }
            if k.turn:
                d["turn"] = k.turn
            kfs.append(d)
        out = {
            "version": self.version,
            "name": self.name,
            "vehicle": self.vehicle.to_file_dict(),
            "limits": {
                "min_altitude": self.limits.min_altitude,
                "max_altitude": self.limits.max_altitude,
                **({"fence": self.limits.fence.tolist()} if self.limits.fence is not None else {}),
                **({"max_distance": self.limits.max_distance} if self.limits.max_distance is not None else {}),
                **({"clearance": self.limits.clearance} if self.version >= 2 else {}),
            },
            "timing": {"dt": self.timing.dt, "start": self.timing.start, "end": self.timing.end},
            "weights": vars(self.weights).copy(),
            "camera": {"hfov": math.degrees(self.camera.hfov), "aspect": self.camera.aspect},
            "keyframes": kfs,
            "scene": [_scene_to_dict(o, self.version) for o in self.scene],
        }
        if self.origin is not None:
            alt = self.ground_alt if self.ground_alt is not None else self.origin.alt
            out["origin"] = {"lat": self.origin.lat, "lon": self.origin.lon, "alt": alt}
        if self.terrain is not None:
            out["terrain"] = str(Path(self.terrain.source).resolve())
            out["limits"]["ground_clearance"] = self.limits.ground_clearance
            if self.limits.max_above_ground is not None:
                out["limits"]["max_above_ground"] = self.limits.max_above_ground
        return out


def _scene_to_dict(o: SceneObject, version: int) -> dict:
    if o.solid:
        if o.kind == "box":
            body = {"center": o.center.tolist(), "size": o.size.tolist()}
            if version >= 2:
                body["heading"] = math.degrees(o.heading_rad)
        else:
            body = {"center": o.center.tolist(), "radius": o.radius, "height": float(o.size[2])}
        out = {"name": o.name, o.kind: body}
        if version >= 2:
            out.update(clearance=o.clearance, keep_out=o.keep_out)
        return out
    if o.kind == "point":
        return {"name": o.name, "point": o.center.tolist()}
    return {"name": o.name, "ground": {"size": float(o.size[0])}}
