"""Shot files (format versions 1 and 2, docs/shot-format.md is the contract): types, loading with
file:line marks, validation with one message per problem, keyframe times and angle resolution.

Degrees exist only in the file; a loaded `Shot` holds SI units and radians.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from wyfiwyg_cli import vehicle as vehicle_mod
from wyfiwyg_cli.errors import InputError
from wyfiwyg_cli.yamlmarks import Marks, load_yaml

NADIR_TOLERANCE = math.radians(0.5)
POLYGON_SIDES = 16  # horizontal force, speed and distance bounds: inscribed regular 16-gon


# Published default weights (see the README): with them, keyframes that the limits let the vehicle
# reach are hit within 5 cm and 0.5 deg on every bundled shot.
DEFAULT_WEIGHTS = {"position": 1000.0, "orientation": 1000.0, "smoothness": 1.0, "time": 1.0}
DEFAULT_LIMITS = {"min_altitude": 0.0, "max_altitude": 120.0}
DEFAULT_CLEARANCE = 2.0  # m, version 2: how far the path keeps from every keep-out object
VERSIONS = (1, 2)  # version 2: scene boxes and cylinders are keep-out volumes
DEFAULT_TIMING = {"dt": 0.05, "start": "rest", "end": "rest"}

# Magnitudes a shot's numbers may have: far beyond any real shot, small enough that no product, square
# or sum of them in the QP or the checks overflows or loses the metres (a plan of 1e300 m is all NaN).
MAX_COORDINATE_M = 100_000.0  # positions, targets, fences, scene objects and altitudes: 100 km
MAX_TIME_S = 100_000.0  # keyframe times and holds (the planner's stage cap at timing.dt 1 s)
MAX_WEIGHT = 1e6  # weights.position, orientation, smoothness and time; smoothness at least 1/MAX_WEIGHT
MAX_KEYFRAME_WEIGHT = 100.0
MAX_MAGNITUDE = 1e9  # any other number (vehicle limits, headings in degrees)
_COORD = {"mag": MAX_COORDINATE_M, "unit": " m"}


@dataclass(frozen=True)
class Origin:
    lat: float  # deg (geodetic coordinates stay in degrees, as every geodesy library takes them)
    lon: float
    alt: float  # m above mean sea level


@dataclass(frozen=True)
class Limits:
    min_altitude: float = 0.0
    max_altitude: float = 120.0
    fence: np.ndarray | None = None  # (K, 2) east/north, counter-clockwise
    max_distance: float | None = None
    clearance: float = DEFAULT_CLEARANCE  # m, version 2: the scene objects' clearance unless they set one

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
            out["origin"] = {"lat": self.origin.lat, "lon": self.origin.lon, "alt": self.origin.alt}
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


# --------------------------------------------------------------------------------------------------
# Geometry shared with the optimiser and the checks (one definition of every envelope polygon)


def regular_polygon_halfplanes(radius: float, sides: int = POLYGON_SIDES) -> tuple[np.ndarray, np.ndarray]:
    """The regular polygon inscribed in a circle of `radius` (vertices on the circle), as G x <= h."""
    theta = 2 * np.pi * (np.arange(sides) + 0.5) / sides
    g = np.column_stack([np.cos(theta), np.sin(theta)])
    return g, np.full(sides, radius * math.cos(math.pi / sides))


def polygon_halfplanes(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges of a counter-clockwise convex polygon as outward normals: G x <= h."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    edge = b - a
    normal = np.column_stack([edge[:, 1], -edge[:, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return normal, np.einsum("ij,ij->i", normal, a)


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _is_convex(poly: np.ndarray) -> bool:
    edge = np.roll(poly, -1, axis=0) - poly
    cross = edge[:, 0] * np.roll(edge, -1, axis=0)[:, 1] - edge[:, 1] * np.roll(edge, -1, axis=0)[:, 0]
    return bool(np.all(cross > -1e-9 * np.max(np.abs(cross))))


def _self_crossing(poly: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """Two non-adjacent edges that meet, as vertex index pairs, if a polygon that turns one way at every
    vertex winds round more than once (a pentagram, an octagon gone round twice); else None."""
    edge = np.roll(poly, -1, axis=0) - poly
    nxt = np.roll(edge, -1, axis=0)
    turning = np.arctan2(edge[:, 0] * nxt[:, 1] - edge[:, 1] * nxt[:, 0], np.einsum("ij,ij->i", edge, nxt))
    if abs(float(np.sum(turning)) - 2 * math.pi) < math.pi:
        return None
    k = len(poly)
    a, b = poly, np.roll(poly, -1, axis=0)

    def side(p, q, r):  # sign of the turn p -> q -> r, for every row
        u, v = q - p, r - p
        return np.sign(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])

    for i in range(k):  # a polygon wound twice has every edge crossed: this ends at the first few
        others = np.array([j for j in range(k) if j != i and (j + 1) % k != i and (i + 1) % k != j])
        p, q = a[i], b[i]
        r, s = a[others], b[others]
        d1, d2 = side(p, q, r), side(p, q, s)
        d3, d4 = side(r, s, p[None]), side(r, s, q[None])
        meets = (d1 * d2 <= 0) & (d3 * d4 <= 0)
        collinear = (d1 == 0) & (d2 == 0)
        # Collinear edges meet only where their extents overlap (on the line's longer axis).
        ax = int(np.argmax(np.abs(q - p)))
        lo, hi = min(p[ax], q[ax]), max(p[ax], q[ax])
        overlap = (np.maximum(r[:, ax], s[:, ax]) >= lo) & (np.minimum(r[:, ax], s[:, ax]) <= hi)
        hit = np.flatnonzero(meets & (~collinear | overlap))
        if len(hit):
            j = int(others[hit[0]])
            return (i, (i + 1) % k), (j, (j + 1) % k)
    return None


# --------------------------------------------------------------------------------------------------
# Validation


class Problems:
    """Collects `FILE:LINE:COL: key.path: expected …, found …` lines, reported in file order."""

    def __init__(self, marks: Marks, names: dict[int, str] | None = None):
        self.marks = marks
        self.names = names or {}
        self.found: list[tuple[tuple[int, int], str]] = []

    def path_str(self, path) -> str:
        out = ""
        for i, p in enumerate(path):
            if isinstance(p, int):
                out += f"[{p}]"
                if i == 1 and path[0] == "keyframes":
                    out += f" ({_short(self.names.get(p, f'k{p + 1}'))})"
            else:
                out += f".{_short(p)}" if out else _short(p)
        return out or "(top level)"

    def add(self, path, message: str, key: bool = False) -> None:
        self.at(self.marks.position(path, key=key), path, message)

    def at(self, position: tuple[int, int], path, message: str) -> None:
        line, col = position
        self.found.append((position, f"{self.marks.file}:{line}:{col}: {self.path_str(path)}: {message}"))

    @property
    def lines(self) -> list[str]:
        """By line and column; problems at one place in the order they were found."""
        return [text for _, text in sorted(self.found, key=lambda f: f[0])]

    def raise_if_any(self) -> None:
        if self.found:
            lines = self.lines
            raise InputError(lines[0], problems=lines)


def found_text(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, float) and not math.isfinite(value):
        return f"{value}"
    if isinstance(value, (int, float)):
        return num_text(value)
    if isinstance(value, str):
        return f"the text {_short(value)!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _short(text, n: int = 60) -> str:
    """A key, name or text from a file, cut to `n` characters for a message."""
    text = str(text)
    return text if len(text) <= n else text[: n - 3] + "..."


def num_text(value: float) -> str:
    """A number as the file gave it, unless that takes more than 20 characters (a 300-digit integer)."""
    text = repr(value)
    if len(text) <= 20:
        return text
    return f"{float(value):.6g}" if abs(value) < 1e300 else f"an integer of {len(text.lstrip('-'))} digits"


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class _Checker:
    def __init__(self, problems: Problems):
        self.p = problems

    def mapping(self, path, value, allowed: set[str] | list[str], required: tuple = ()) -> dict | None:
        """The mapping without its optional keys that are null: `key: ~` is the key left out, for
        every key (a required one is reported as found nothing)."""
        if not isinstance(value, dict):
            self.p.add(path, f"expected a mapping, found {found_text(value)}")
            return None
        for key in value:
            if not isinstance(key, str) or key not in allowed:
                near = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.6)
                hint = f" (did you mean '{near[0]}'?)" if near else f" (known keys: {', '.join(sorted(allowed))})"
                self.p.add(tuple(path) + (key,), f"unknown key '{_short(key)}'{hint}", key=True)
        for key in required:
            if key not in value:
                self.p.add(path, f"expected the key '{key}', found none")
        return {k: v for k, v in value.items() if v is not None or k in required}

    def number(self, path, value, *, lo=None, hi=None, lo_open=False, integer=False, what="a number",
               mag=MAX_MAGNITUDE, unit=""):
        """A finite number within [lo, hi] (lo excluded if lo_open) and within +-mag (in `unit`)."""
        if not _is_num(value) or (integer and not isinstance(value, int)):
            self.p.add(path, f"expected {what}, found {found_text(value)}")
            return None
        if isinstance(value, float) and not math.isfinite(value):  # (an int may be too large for a float)
            self.p.add(path, f"expected a finite number, found {value}")
            return None
        if lo is not None and (value < lo or (lo_open and value <= lo)):
            self.p.add(path, f"expected a number {'>' if lo_open else '>='} {lo:g}, found {found_text(value)}")
            return None
        if hi is not None and value > hi:
            self.p.add(path, f"expected a number <= {hi:g}, found {found_text(value)}")
            return None
        if abs(value) > mag:
            span = f"at most {mag:g}" if lo is not None and lo >= 0 else f"between {-mag:g} and {mag:g}"
            self.p.add(path, f"expected a number {span}{unit}, found {found_text(value)}")
            return None
        return float(value)

    def vector(self, path, value, n: int, what: str, mag=MAX_MAGNITUDE, unit=""):
        if not isinstance(value, list) or len(value) != n:
            found = f"a list of {len(value)} numbers" if isinstance(value, list) else found_text(value)
            self.p.add(path, f"expected {what} ({n} numbers), found {found}")
            return None
        out = [self.number(tuple(path) + (i,), v, mag=mag, unit=unit) for i, v in enumerate(value)]
        return None if any(v is None for v in out) else np.array(out, dtype=float)

    def choice(self, path, value, options: tuple[str, ...]):
        if value not in options:
            self.p.add(path, f"expected one of {', '.join(options)}, found {found_text(value)}")
            return None
        return value

    def boolean(self, path, value):
        if not isinstance(value, bool):
            self.p.add(path, f"expected true or false, found {found_text(value)}")
            return None
        return value

    def text(self, path, value):
        if not isinstance(value, (str, int, float)) or isinstance(value, bool):
            self.p.add(path, f"expected a text, found {found_text(value)}")
            return None
        return str(value)


TOP_KEYS = ("version", "name", "origin", "vehicle", "limits", "timing", "weights", "keyframes", "camera", "scene")
KEYFRAME_KEYS = ("position", "heading", "pitch", "look_at", "time", "turn", "hold", "weight", "name")

# Per vehicle key: (lower bound, lower bound open?) in file units; ranges are handled separately.
_VEHICLE_BOUNDS = {
    "mass": (0, True), "max_horizontal_force": (0, True), "max_thrust": (0, True), "min_thrust": (0, False),
    "yaw_inertia": (0, True), "max_yaw_torque": (0, True), "max_horizontal_speed": (0, True),
    "max_ascent_speed": (0, True), "max_descent_speed": (0, True), "max_yaw_rate": (0, True),
    "gimbal_pitch_rate": (0, False), "gimbal_yaw_rate": (0, False), "cruise_speed": (0, True),
    "cruise_yaw_rate": (0, True), "max_flight_time": (0, True), "camera_hfov": (0, True),
    "camera_aspect": (0, True), "max_horizontal_jerk": (0, True), "max_vertical_jerk": (0, True),
    "drag": (0, False),
}


def _vehicle(ch: _Checker, value) -> vehicle_mod.Vehicle | None:
    profiles = vehicle_mod.PROFILES
    path = ("vehicle",)
    if value is None:
        return profiles["default"]
    if isinstance(value, str):
        if value not in profiles:
            ch.p.add(path, vehicle_mod.unknown_profile(value))
            return None
        return profiles[value]
    m = ch.mapping(path, value, set(vehicle_mod.FILE_KEYS) | {"base"})
    if m is None:
        return None
    base_name = m.get("base", "default")
    if not isinstance(base_name, str) or base_name not in profiles:
        ch.p.add(path + ("base",), f"expected a profile name ({', '.join(profiles)}), found {found_text(base_name)}")
        return None
    base = profiles[base_name]
    over = {}
    ok = True
    for key, raw in m.items():
        if key == "base" or key not in vehicle_mod.FILE_KEYS:
            continue
        field_name, conv = vehicle_mod.FILE_KEYS[key]
        if key.endswith("_range"):
            vec = ch.vector(path + (key,), raw, 2, "[min, max] in degrees")
            if vec is None:
                ok = False
                continue
            if vec[0] > vec[1]:
                ch.p.add(path + (key,), f"expected min <= max, found [{vec[0]:g}, {vec[1]:g}]")
                ok = False
                continue
            over[field_name] = (math.radians(vec[0]), math.radians(vec[1]))
        else:
            lo, lo_open = _VEHICLE_BOUNDS[key]
            hi = 179.0 if key == "camera_hfov" else None
            v = ch.number(path + (key,), raw, lo=lo, lo_open=lo_open, hi=hi)
            if v is None:
                ok = False
                continue
            over[field_name] = math.radians(v) if conv is not None else v
    if not ok:
        return None
    veh = vehicle_mod.with_overrides(base, over, name=f"{base_name}+custom" if over else base_name)
    if veh.min_thrust > veh.max_thrust:
        ch.p.add(path, f"expected min_thrust <= max_thrust, found {veh.min_thrust:g} > {veh.max_thrust:g} N")
        return None
    return veh


def _limits(ch: _Checker, value, version: int) -> Limits | None:
    path = ("limits",)
    if value is None:
        return Limits()
    m = ch.mapping(path, value, {"min_altitude", "max_altitude", "fence", "max_distance", "clearance"})
    if m is None:
        return None
    clearance = DEFAULT_CLEARANCE
    if "clearance" in m:
        clearance = _clearance(ch, path + ("clearance",), m["clearance"], version)
    lo = ch.number(path + ("min_altitude",), m.get("min_altitude", 0.0), **_COORD)
    hi = ch.number(path + ("max_altitude",), m.get("max_altitude", 120.0), **_COORD)
    if lo is not None and hi is not None and lo >= hi:
        ch.p.add(path, f"limits leave no feasible trajectory: min_altitude {lo:g} >= max_altitude {hi:g}")
    dist = None
    if "max_distance" in m:
        dist = ch.number(path + ("max_distance",), m["max_distance"], lo=0, lo_open=True, **_COORD)
    fence = None
    if "fence" in m:
        raw = m["fence"]
        if not isinstance(raw, list) or len(raw) < 3:
            ch.p.add(path + ("fence",),
                     f"expected a polygon of at least 3 [east, north] points, found {found_text(raw)}")
            return None
        pts = [ch.vector(path + ("fence", i), p, 2, "an [east, north] point", **_COORD) for i, p in enumerate(raw)]
        if any(p is None for p in pts):
            return None
        fence = np.array(pts)
        # A ring closed by repeating its first point (as GeoJSON and KML write polygons), or a point
        # given twice, is the same polygon: drop the repeats rather than make zero-length edges.
        keep = np.linalg.norm(fence - np.roll(fence, 1, axis=0), axis=1) > 1e-9
        fence, index = fence[keep], np.flatnonzero(keep)
        if len(fence) < 3:
            ch.p.add(path + ("fence",), f"expected at least 3 distinct [east, north] points, found {len(fence)}")
            return None
        area = _signed_area(fence)
        if abs(area) < 1e-6:
            ch.p.add(path + ("fence",), "expected a polygon with an area, found a degenerate one")
            return None
        if area < 0:
            fence, index = fence[::-1].copy(), index[::-1]
        if not _is_convex(fence):
            ch.p.add(path + ("fence",), "expected a convex polygon, found a non-convex one")
            return None
        crossing = _self_crossing(fence)
        if crossing is not None:
            (a, b), (c, d) = (index[list(e)] for e in crossing)
            ch.p.add(path + ("fence",), f"expected a simple convex polygon, found one that crosses itself: the "
                     f"edge fence[{a}]-fence[{b}] meets fence[{c}]-fence[{d}] (a star, or a ring wound twice)")
            return None
    if lo is None or hi is None or lo >= hi or (dist is None and "max_distance" in m) or clearance is None:
        return None
    return Limits(min_altitude=lo, max_altitude=hi, fence=fence, max_distance=dist, clearance=clearance)


def _needs_version_2(ch: _Checker, path, version: int, what: str) -> bool:
    """False (and a problem reported) when a version 1 file uses a version 2 key."""
    if version >= 2:
        return True
    ch.p.add(path, f"{what} needs version: 2 (version 1 scenes are for previews only and have no {what})", key=True)
    return False


def _clearance(ch: _Checker, path, value, version: int) -> float | None:
    if not _needs_version_2(ch, path, version, "clearance"):
        return None
    return ch.number(path, value, lo=0, **_COORD)


def _inside_object(scene: list[SceneObject], p: np.ndarray) -> str | None:
    """Which keep-out object holds a position (None when none does): the optimiser can only pull a
    keyframe out of an object's clearance, not out of the object itself."""
    from wyfiwyg_cli import scene as scene_mod

    objects = scene_mod.keep_out(scene)
    if not objects:
        return None
    d = scene_mod.signed_distance(p[None], objects, grown=False)[0]
    inside = int(np.argmin(d))
    if d[inside] >= 0:
        return None
    return (f"inside scene {objects[inside].kind} '{_short(objects[inside].name)}' ({-d[inside]:.3g} m deep), a "
            f"keep-out volume (move the keyframe out, or give the object keep_out: false)")


def _simplified_fence(limits: Limits, keyframes: list[Keyframe]) -> tuple[Limits, list[str]]:
    """The limits with a fence of more than MAX_FENCE_SIDES sides replaced by one of at most that many
    inside it, holding the keyframes (the polygon every later step uses), and the warning that says so."""
    from wyfiwyg_cli.fence import MAX_FENCE_SIDES, depth, simplify

    if limits.fence is None or len(limits.fence) <= MAX_FENCE_SIDES:
        return limits, []
    inner = simplify(limits.fence, np.array([k.position for k in keyframes]))
    if len(inner) == len(limits.fence):  # every vertex holds a keyframe in: the budget judges its size
        return limits, []
    return replace(limits, fence=inner), [
        f"fence simplified from {len(limits.fence)} to {len(inner)} sides, up to "
        f"{depth(limits.fence, inner):.3g} m inside the fence given"]


def _inside_envelope(limits: Limits, p: np.ndarray) -> str | None:
    """Which limit a position violates (None when inside), with the optimiser's polygons."""
    tol = 1e-6
    if p[2] < limits.min_altitude - tol:
        return f"below limits.min_altitude ({p[2]:g} < {limits.min_altitude:g} m)"
    if p[2] > limits.max_altitude + tol:
        return f"above limits.max_altitude ({p[2]:g} > {limits.max_altitude:g} m)"
    if limits.fence is not None:
        g, h = polygon_halfplanes(limits.fence)
        if np.any(g @ p[:2] > h + tol):
            return "outside limits.fence"
    if limits.max_distance is not None:
        g, h = regular_polygon_halfplanes(limits.max_distance)
        if np.any(g @ p[:2] > h + tol):
            return (f"beyond limits.max_distance ({math.hypot(p[0], p[1]):.1f} m from the origin, "
                    f"limit {limits.max_distance:g} m as a 16-gon)")
    return None


def parse_shot(data, marks: Marks, *, resolve_times: bool = True, vehicle: str | None = None) -> Shot:
    """Validate parsed YAML and build a Shot. Raises InputError with every problem found. `vehicle`
    names a profile that replaces the file's own (which is still checked)."""
    names = {}
    if isinstance(data, dict) and isinstance(data.get("keyframes"), list):
        for i, k in enumerate(data["keyframes"]):
            if isinstance(k, dict) and isinstance(k.get("name"), (str, int)) and not isinstance(k.get("name"), bool):
                names[i] = str(k["name"])
    problems = Problems(marks, names)
    for path, first_line, position in marks.duplicates:
        problems.at(position, path, f"duplicate key (first at line {first_line})")
    for path, chars in marks.oversized:
        problems.add(path, f"expected a number of usual size, found an integer of {chars} digits")
    if marks.oversized:  # read as 0: checking on would talk about a number the file does not have
        problems.raise_if_any()
    ch = _Checker(problems)
    if data is None:
        problems.add((), "the file is empty: expected a shot mapping")
        problems.raise_if_any()
    top = ch.mapping((), data, set(TOP_KEYS), required=("version", "keyframes"))
    if top is None:
        problems.raise_if_any()
    version = top.get("version", 1)
    if version not in VERSIONS or isinstance(version, bool):
        problems.add(("version",), f"expected the integer 1 or 2 (the versions this tool reads), found "
                     f"{found_text(version)}")
        version = max(VERSIONS)

    file = marks.file
    name = Path(file).stem if file not in ("-", "<string>") else "shot"
    if "name" in top:
        name = ch.text(("name",), top["name"]) or name

    origin = None
    if "origin" in top:
        o = ch.mapping(("origin",), top["origin"], {"lat", "lon", "alt"}, required=("lat", "lon"))
        if o is not None:
            lat = ch.number(("origin", "lat"), o.get("lat"), lo=-90, hi=90) if "lat" in o else None
            lon = ch.number(("origin", "lon"), o.get("lon"), lo=-180, hi=180) if "lon" in o else None
            alt = ch.number(("origin", "alt"), o.get("alt", 0.0), **_COORD)
            if None not in (lat, lon, alt):
                origin = Origin(lat, lon, alt)

    veh = _vehicle(ch, top.get("vehicle"))
    if vehicle is not None:
        veh = vehicle_mod.profile(vehicle)
    limits = _limits(ch, top.get("limits"), version)

    timing = Timing()
    if "timing" in top:
        timing = None
        t = ch.mapping(("timing",), top["timing"], {"dt", "start", "end"})
        if t is not None:
            dt = ch.number(("timing", "dt"), t.get("dt", 0.05), lo=0.005, hi=1.0)
            start = ch.choice(("timing", "start"), t.get("start", "rest"), ("rest", "free"))
            end = ch.choice(("timing", "end"), t.get("end", "rest"), ("rest", "free"))
            if None not in (dt, start, end):
                timing = Timing(dt=dt, start=start, end=end)

    wvals = dict(DEFAULT_WEIGHTS)
    if "weights" in top:
        w = ch.mapping(("weights",), top["weights"], set(DEFAULT_WEIGHTS))
        if w is not None:
            for key in DEFAULT_WEIGHTS:
                if key in w:
                    # No smoothness at all would leave the QP without curvature between keyframes.
                    lo = 1 / MAX_WEIGHT if key == "smoothness" else 0
                    v = ch.number(("weights", key), w[key], lo=lo, lo_open=key == "time", mag=MAX_WEIGHT)
                    if v is not None:
                        wvals[key] = v
    weights = Weights(**wvals)

    camera = None
    if veh is not None:
        camera = Camera(hfov=veh.camera_hfov, aspect=veh.camera_aspect)
    if "camera" in top:
        c = ch.mapping(("camera",), top["camera"], {"hfov", "aspect"})
        if c is not None:  # checked even when the vehicle, which gives the defaults, is not valid
            hfov = ch.number(("camera", "hfov"), c["hfov"], lo=0, lo_open=True, hi=179) if "hfov" in c else None
            aspect = ch.number(("camera", "aspect"), c["aspect"], lo=0, lo_open=True) if "aspect" in c else None
            if camera is not None:  # (a value that failed is reported: this camera is never used then)
                camera = Camera(math.radians(hfov) if hfov is not None else camera.hfov,
                                aspect if aspect is not None else camera.aspect)

    scene = _scene(ch, top.get("scene"), version, limits.clearance if limits is not None else DEFAULT_CLEARANCE)

    # One slot per keyframe in the file: None where it is not a mapping, NaN in what failed, so that the
    # checks across keyframes run on what is there (a shot with any problem is never built).
    slots: list[Keyframe | None] = []
    raw_kfs = top.get("keyframes")
    if "keyframes" in top:
        if not isinstance(raw_kfs, list) or len(raw_kfs) < 2:
            found = f"a list of {len(raw_kfs)}" if isinstance(raw_kfs, list) else found_text(raw_kfs)
            problems.add(("keyframes",), f"expected a list of at least 2 keyframes, found {found}")
        else:
            slots = [_keyframe(ch, i, raw) for i, raw in enumerate(raw_kfs)]
    for k in slots:
        if limits is not None and k is not None and np.all(np.isfinite(k.position)):
            why = _inside_envelope(limits, k.position)
            if why:
                problems.add(("keyframes", k.index, "position"), f"keyframe is {why}")
        if k is not None and np.all(np.isfinite(k.position)):
            why = _inside_object(scene, k.position)
            if why:
                problems.add(("keyframes", k.index, "position"), f"keyframe is {why}")
    if resolve_times and slots:
        check_times(slots, timing.min_gap if timing is not None else None, problems)
    problems.raise_if_any()
    limits, warnings = _simplified_fence(limits, slots)

    shot = Shot(name=name, file=file, vehicle=veh, limits=limits, timing=timing, weights=weights,
                camera=camera, keyframes=slots, origin=origin, scene=scene, version=version, raw=top, marks=marks,
                warnings=warnings)
    _resolve_angles(shot)
    if resolve_times:
        fill_times(shot)
    return shot


SOLID_KINDS = ("box", "cylinder")  # keep-out volumes in version 2
SCENE_KINDS = ("box", "cylinder", "point", "ground")


def _scene(ch: _Checker, value, version: int, clearance: float) -> list[SceneObject]:
    if value is None:
        return []
    if not isinstance(value, list):
        ch.p.add(("scene",), f"expected a list of objects, found {found_text(value)}")
        return []
    out = []
    for i, obj in enumerate(value):
        path = ("scene", i)
        m = ch.mapping(path, obj, {"name", "clearance", "keep_out", *SCENE_KINDS})
        if m is None:
            continue
        kinds = [k for k in SCENE_KINDS if k in obj]  # `ground: ~` is a ground of default size
        if len(kinds) != 1:
            ch.p.add(path, f"expected exactly one of {', '.join(SCENE_KINDS)}, found {len(kinds)}")
            continue
        kind = kinds[0]
        name = ch.text(path + ("name",), m["name"]) if "name" in m else f"{kind}{i + 1}"
        own = {}
        for key in ("clearance", "keep_out"):
            if key in m and kind not in SOLID_KINDS:
                ch.p.add(path + (key,), f"expected no {key} on a {kind} (points and the ground are for previews "
                         f"only; limits.min_altitude keeps the path off the ground)", key=True)
            elif key in m and _needs_version_2(ch, path + (key,), version, key):
                own[key] = ch.number(path + (key,), m[key], lo=0, **_COORD) if key == "clearance" else \
                    ch.boolean(path + (key,), m[key])
        if any(v is None for v in own.values()):
            continue
        solid = {"clearance": own.get("clearance", clearance), "keep_out": version >= 2 and own.get("keep_out", True)}
        if kind == "box":
            b = ch.mapping(path + ("box",), obj["box"], {"center", "size", "heading"}, required=("center", "size"))
            if b is None or "center" not in b or "size" not in b:
                continue
            c = ch.vector(path + ("box", "center"), b["center"], 3, "[east, north, up]", **_COORD)
            s = ch.vector(path + ("box", "size"), b["size"], 3, "[x, y, z] sizes", **_COORD)
            heading = 0.0
            if "heading" in b and _needs_version_2(ch, path + ("box", "heading"), version, "box heading"):
                heading = ch.number(path + ("box", "heading"), b["heading"])
            if s is not None and np.any(s <= 0):
                ch.p.add(path + ("box", "size"), f"expected positive sizes, found {s.tolist()}")
                continue
            if c is not None and s is not None and heading is not None:
                out.append(SceneObject("box", name, c, s, heading_rad=math.radians(heading), **solid))
        elif kind == "cylinder":
            if not _needs_version_2(ch, path + ("cylinder",), version, "cylinder"):
                continue
            cy = ch.mapping(path + ("cylinder",), obj["cylinder"], {"center", "radius", "height"},
                            required=("center", "radius", "height"))
            if cy is None or not {"center", "radius", "height"} <= set(cy):
                continue
            c = ch.vector(path + ("cylinder", "center"), cy["center"], 3, "[east, north, up]", **_COORD)
            r = ch.number(path + ("cylinder", "radius"), cy["radius"], lo=0, lo_open=True, **_COORD)
            h = ch.number(path + ("cylinder", "height"), cy["height"], lo=0, lo_open=True, **_COORD)
            if c is not None and r is not None and h is not None:
                out.append(SceneObject("cylinder", name, c, np.array([2 * r, 2 * r, h]), radius=r, **solid))
        elif kind == "point":
            c = ch.vector(path + ("point",), obj["point"], 3, "[east, north, up]", **_COORD)
            if c is not None:
                out.append(SceneObject("point", name, c))
        else:
            g = ch.mapping(path + ("ground",), m.get("ground", {}), {"size"})
            if g is None:
                continue
            s = ch.number(path + ("ground", "size"), g.get("size", 200.0), lo=0, lo_open=True, **_COORD)
            if s is not None:
                out.append(SceneObject("ground", name, np.zeros(3), np.array([s])))
    return out


def _keyframe(ch: _Checker, i: int, raw) -> Keyframe | None:
    """The keyframe with NaN in every number that failed (each failure reported); None when it is not
    a mapping."""
    path = ("keyframes", i)
    m = ch.mapping(path, raw, set(KEYFRAME_KEYS), required=("position",))
    if m is None:
        return None
    pos = ch.vector(path + ("position",), m["position"], 3, "[east, north, up] in metres", **_COORD) \
        if "position" in m else None
    heading = pitch = look_at = None
    if "look_at" in m:
        if "heading" in m or "pitch" in m:
            ch.p.add(path + ("look_at",), "expected either look_at or heading/pitch, found both")
        look_at = ch.vector(path + ("look_at",), m["look_at"], 3, "[east, north, up] in metres", **_COORD)
    elif "heading" not in m:
        ch.p.add(path, "expected a heading (pitch is optional, 0 by default) or a look_at point, found neither")
    if "heading" in m:
        heading = ch.number(path + ("heading",), m["heading"])
    if "pitch" in m or "look_at" not in m:
        pitch = ch.number(path + ("pitch",), m.get("pitch", 0.0), lo=-90, hi=90)
    time = ch.number(path + ("time",), m["time"], lo=0, mag=MAX_TIME_S, unit=" s") if "time" in m else None
    turn = ch.choice(path + ("turn",), m["turn"], ("cw", "ccw")) if "turn" in m else None
    hold = ch.number(path + ("hold",), m.get("hold", 0.0), lo=0, mag=MAX_TIME_S, unit=" s")
    weight = ch.number(path + ("weight",), m.get("weight", 1.0), lo=0, mag=MAX_KEYFRAME_WEIGHT)
    name = ch.text(path + ("name",), m["name"]) if "name" in m else None
    if look_at is not None and pos is not None and np.array_equal(look_at, pos):
        ch.p.add(path + ("look_at",), "expected a point other than the keyframe's position, found the position "
                 "itself (no direction to look in)")

    def rad(deg):
        return math.radians(deg) if deg is not None else math.nan

    return Keyframe(index=i, name=f"k{i + 1}" if name is None else name,
                    position=pos if pos is not None else np.full(3, math.nan),
                    heading_rad=rad(heading), pitch_rad=rad(pitch), time=time if time is not None else math.nan,
                    time_given=time is not None, hold=hold if hold is not None else math.nan,
                    weight=weight if weight is not None else math.nan, turn=turn, look_at=look_at)


def look_at_angles(position: np.ndarray, target: np.ndarray) -> tuple[float | None, float]:
    """Heading (None when the target is straight above or below) and pitch, radians."""
    d = np.asarray(target, float) - np.asarray(position, float)
    horiz = math.hypot(d[0], d[1])
    if horiz == 0 and d[2] == 0:
        return None, 0.0
    pitch = math.atan2(d[2], horiz)
    if abs(abs(pitch) - math.pi / 2) < NADIR_TOLERANCE:
        return None, pitch
    return math.atan2(d[0], d[1]), pitch


def _resolve_angles(shot: Shot) -> None:
    """look_at -> heading/pitch at that keyframe only, then unwrap headings along the shot."""
    raw_headings: list[float | None] = []
    for k in shot.keyframes:
        if k.look_at is not None:
            h, p = look_at_angles(k.position, k.look_at)
            k.pitch_rad = p
            raw_headings.append(h)
        else:
            raw_headings.append(k.heading_rad)
    # Nadir look_at: heading from the previous keyframe, the next one for the first, 0 if none.
    filled = list(raw_headings)
    for i, h in enumerate(filled):
        if h is None:
            prev = next((filled[j] for j in range(i - 1, -1, -1) if filled[j] is not None), None)
            nxt = next((raw_headings[j] for j in range(i + 1, len(filled)) if raw_headings[j] is not None), None)
            filled[i] = prev if prev is not None else (nxt if nxt is not None else 0.0)
    unwrapped = unwrap_headings(np.array(filled, dtype=float), [k.turn for k in shot.keyframes])
    for k, h in zip(shot.keyframes, unwrapped, strict=True):
        k.heading_rad = float(h)


def unwrap_headings(headings: np.ndarray, turns: list[str | None]) -> np.ndarray:
    """Consecutive headings joined the short way (an exact half turn goes clockwise), unless the later
    keyframe's `turn` forces cw or ccw. The first heading is wrapped to [0, 2 pi)."""
    two_pi = 2 * math.pi
    out = np.empty(len(headings))
    out[0] = headings[0] % two_pi
    for i in range(1, len(headings)):
        delta = (headings[i] - headings[i - 1]) % two_pi  # in [0, 2 pi)
        if turns[i] == "cw":
            pass
        elif turns[i] == "ccw":
            delta = delta - two_pi if delta > 0 else 0.0
        elif delta > math.pi + 1e-12:
            delta -= two_pi
        out[i] = out[i - 1] + delta
    return out


def segment_nominal_durations(shot: Shot) -> np.ndarray:
    """Cruise-pace duration of each segment, at least the minimum gap (the shot format's rule)."""
    p = np.array([k.position for k in shot.keyframes])
    h = np.array([k.heading_rad for k in shot.keyframes])
    pit = np.array([k.pitch_rad for k in shot.keyframes])
    v = shot.vehicle
    d = np.linalg.norm(np.diff(p, axis=0), axis=1) / v.cruise_speed
    dh = np.abs(np.diff(h)) / v.cruise_yaw_rate
    dp = np.abs(np.diff(pit)) / v.cruise_yaw_rate
    return np.maximum.reduce([d, dh, dp, np.full(len(d), shot.timing.min_gap)])


def check_times(kfs: list[Keyframe | None], gap: float | None, problems: Problems) -> None:
    """The shot format's rules for explicit keyframe times: the first at 0, then room for the minimum
    `gap` per segment and the holds. A keyframe that failed (None, or NaN in its time or hold) and an
    unknown gap leave out the checks that need them; a time that failed only joins two intervals, whose
    sum is still needed."""
    if kfs[0] is not None and kfs[0].time_given and kfs[0].time != 0:
        problems.add(("keyframes", 0, "time"), f"expected 0 (the first keyframe is the start), found {kfs[0].time:g}")
    if gap is None:
        return
    anchors = [0] + [i for i, k in enumerate(kfs[1:], 1) if k is not None and k.time_given]
    for a, b in zip(anchors, anchors[1:], strict=False):
        if any(k is None for k in kfs[a:b]):
            continue
        start = 0.0 if a == 0 else kfs[a].time
        holds = sum(kfs[j].hold for j in range(a, b))
        if not math.isfinite(holds):
            continue
        if kfs[b].time - start - holds < gap * (b - a) - 1e-9:
            need = "strictly increasing times" if kfs[b].time <= start else (
                f"at least {gap * (b - a) + holds:g} s after {kfs[a].label} at {start:g} s "
                f"(minimum gap {gap:g} s per segment, holds {holds:g} s)")
            problems.add(("keyframes", b, "time"), f"expected {need}, found {kfs[b].time:g}")


def fill_times(shot: Shot) -> None:
    """Fill missing keyframe times as the shot format says, between times that `check_times` passed;
    explicit times are never moved."""
    kfs = shot.keyframes
    gap = shot.timing.min_gap
    kfs[0].time = 0.0
    nominal = segment_nominal_durations(shot)
    anchors = [0] + [k.index for k in kfs[1:] if k.time_given]
    for a, b in zip(anchors, anchors[1:], strict=False):
        holds = sum(kfs[j].hold for j in range(a, b))
        available = kfs[b].time - kfs[a].time - holds
        share = nominal[a:b] * (available / nominal[a:b].sum())
        if np.any(share < gap):
            # Proportional sharing would squeeze a short segment below the minimum gap: give every
            # segment the gap and share only the spare time in proportion.
            share = gap + (available - gap * (b - a)) * nominal[a:b] / nominal[a:b].sum()
        for j in range(a + 1, b):
            kfs[j].time = kfs[j - 1].time + kfs[j - 1].hold + share[j - 1 - a]
    for j in range(anchors[-1] + 1, len(kfs)):
        kfs[j].time = kfs[j - 1].time + kfs[j - 1].hold + nominal[j - 1]


def load_shot(path: str | Path, text: str | None = None, vehicle: str | None = None) -> Shot:
    """Read, validate and resolve a shot file; `vehicle` names a profile to plan it for instead of the
    file's own."""
    file = str(path)
    if text is None:
        from wyfiwyg_cli.fileio import read_input
        from wyfiwyg_cli.textread import decode_utf8

        text = decode_utf8(read_input(path, "a shot file"), file)
    if not text.strip():
        raise InputError(f"{file}:1:1: the file is empty: expected a shot mapping with version and keyframes")
    data, marks = load_yaml(text, file)
    return parse_shot(data, marks, vehicle=vehicle)
