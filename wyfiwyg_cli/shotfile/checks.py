"""Validation of a shot file's sections, one message per problem: `FILE:LINE:COL: key.path: expected …,
found …`, every problem at once (docs/shot-format.md says what each key takes)."""

from __future__ import annotations

import difflib
import math
from dataclasses import replace

import numpy as np

from wyfiwyg_cli.base.diagnostics import CODES, Coded, Diagnostic, of_error
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.shotfile import fence as fence_mod
from wyfiwyg_cli.shotfile import scene as scene_mod
from wyfiwyg_cli.shotfile import vehicle as vehicle_mod
from wyfiwyg_cli.shotfile.polygons import (
    is_convex,
    polygon_halfplanes,
    regular_polygon_halfplanes,
    self_crossing,
    signed_area,
)
from wyfiwyg_cli.shotfile.types import (
    DEFAULT_CLEARANCE,
    DEFAULT_MAX_ABOVE_GROUND,
    MAX_COORDINATE_M,
    MAX_KEYFRAME_WEIGHT,
    MAX_MAGNITUDE,
    MAX_TIME_S,
    SCENE_KINDS,
    SOLID_KINDS,
    Keyframe,
    Limits,
    SceneObject,
)
from wyfiwyg_cli.shotfile.yamlmarks import Marks

COORD_LIMITS = {"mag": MAX_COORDINATE_M, "unit": " m"}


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
                    out += f" ({short_text(self.names.get(p, f'k{p + 1}'))})"
            else:
                out += f".{short_text(p)}" if out else short_text(p)
        return out or "(top level)"

    def add(self, path, message: str, key: bool = False, code: str = "invalid-value") -> None:
        self.at(self.marks.position(path, key=key), path, message, code)

    def at(self, position: tuple[int, int], path, message: str, code: str = "invalid-value") -> None:
        line, col = position
        self.found.append((position, Diagnostic(code, "error", message, self.marks.file, line, col,
                                                self.path_str(path))))

    def diagnostic(self, text: str) -> Diagnostic:
        """A warning's or note's record: at its key path's mark when it has one (`Coded`), else the file."""
        path, code = getattr(text, "path", ()), getattr(text, "code", "bad-input")
        line, col = self.marks.position(path) if path else (None, None)
        return Diagnostic(code, CODES[code][0], str(text), self.marks.file, line, col,
                          self.path_str(path) if path else None)

    def include(self, path, exc: InputError) -> None:
        """Another file's problems (a profile file's), each at its own place, listed where `path` is in
        this file; a problem without a place is this key's."""
        position = self.marks.position(path)
        for d in of_error(exc):
            if d.line is None:
                d = Diagnostic(d.code, "error", d.message, self.marks.file, *position, self.path_str(path))
            self.found.append((position, d))

    @property
    def diagnostics(self) -> list[Diagnostic]:
        """By line and column; problems at one place in the order they were found."""
        return [d for _, d in sorted(self.found, key=lambda f: f[0])]

    @property
    def lines(self) -> list[str]:
        return [f"{d.file}:{d.line}:{d.column}: {d.key}: {d.message}" if d.key else f"{d.file}:{d.line}:{d.column}: "
                f"{d.message}" for d in self.diagnostics]

    def raise_if_any(self) -> None:
        if self.found:
            lines = self.lines
            raise InputError(lines[0], problems=lines, diagnostics=self.diagnostics)


def shot_diagnostics(shot, texts) -> list[Diagnostic]:
    """The records of a shot's warnings or notes, each at the line of the key it is about."""
    problems = Problems(shot.marks, {k.index: k.name for k in shot.keyframes})
    return [problems.diagnostic(text) for text in texts]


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
        return f"the text {short_text(value)!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def short_text(text, n: int = 60) -> str:
    """A key, name or text from a file, cut to `n` characters for a message."""
    text = str(text)
    return text if len(text) <= n else text[: n - 3] + "..."


def num_text(value: float) -> str:
    """A number as the file gave it, unless that takes more than 20 characters (a 300-digit integer)."""
    text = repr(value)
    if len(text) <= 20:
        return text
    return f"{float(value):.6g}" if abs(value) < 1e300 else f"an integer of {len(text.lstrip('-'))} digits"


def is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class Checker:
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
                self.p.add(tuple(path) + (key,), f"unknown key '{short_text(key)}'{hint}", key=True,
                           code="unknown-key")
        for key in required:
            if key not in value:
                self.p.add(path, f"expected the key '{key}', found none", code="missing-key")
        return {k: v for k, v in value.items() if v is not None or k in required}

    def number(self, path, value, *, lo=None, hi=None, lo_open=False, integer=False, what="a number",
               mag=MAX_MAGNITUDE, unit=""):
        """A finite number within [lo, hi] (lo excluded if lo_open) and within +-mag (in `unit`)."""
        if not is_num(value) or (integer and not isinstance(value, int)):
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


TOP_KEYS = ("version", "name", "origin", "vehicle", "limits", "timing", "weights", "keyframes", "camera", "scene",
            "terrain")
KEYFRAME_KEYS = ("position", "heading", "pitch", "look_at", "time", "turn", "hold", "weight", "name", "above_ground")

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


def read_vehicle(ch: Checker, value, path=("vehicle",), extra_keys=frozenset(),
                 lookup=None) -> vehicle_mod.Vehicle | None:
    """A vehicle mapping at `path`, or a profile's name: a built-in, or what `lookup(name)` finds (it
    raises an InputError for no profile, or for a profile file's problems)."""
    profiles = vehicle_mod.PROFILES
    if value is None:
        return profiles["default"]
    if isinstance(value, str):
        try:
            veh = lookup(value) if lookup is not None else profiles.get(value)
        except InputError as exc:
            ch.p.include(path, exc)
            return None
        if veh is None:
            ch.p.add(path, vehicle_mod.unknown_profile(value), code="unknown-profile")
        return veh
    m = ch.mapping(path, value, set(vehicle_mod.FILE_KEYS) | {"base"} | set(extra_keys))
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
        if key not in vehicle_mod.FILE_KEYS:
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


def read_limits(ch: Checker, value, version: int, terrain: bool = False) -> Limits | None:
    """With a terrain model the altitude band defaults to no band at all (a valley or a hillside is
    below or above the take-off point), and the ground's clearance and max_above_ground bound the plan."""
    path = ("limits",)
    band = (-MAX_COORDINATE_M, MAX_COORDINATE_M) if terrain else (0.0, 120.0)
    ground = {"max_above_ground": DEFAULT_MAX_ABOVE_GROUND} if terrain else {}
    if value is None:
        return Limits(min_altitude=band[0], max_altitude=band[1], **ground)
    m = ch.mapping(path, value, {"min_altitude", "max_altitude", "fence", "max_distance", "clearance",
                                 "ground_clearance", "max_above_ground"})
    if m is None:
        return None
    clearance = DEFAULT_CLEARANCE
    if "clearance" in m:
        clearance = read_clearance(ch, path + ("clearance",), m["clearance"], version)
    for key in ("ground_clearance", "max_above_ground"):
        if key in m:
            if not terrain:
                ch.p.add(path + (key,), f"{key} needs a terrain model (terrain: PATH, or --terrain)", key=True,
                         code="needs-terrain")
                continue
            ground[key] = ch.number(path + (key,), m[key], lo=0, lo_open=key == "max_above_ground",
                                    **COORD_LIMITS)
    if any(v is None for v in ground.values()):
        return None
    lo = ch.number(path + ("min_altitude",), m.get("min_altitude", band[0]), **COORD_LIMITS)
    hi = ch.number(path + ("max_altitude",), m.get("max_altitude", band[1]), **COORD_LIMITS)
    if lo is not None and hi is not None and lo >= hi:
        ch.p.add(path, f"limits leave no feasible trajectory: min_altitude {lo:g} >= max_altitude {hi:g}",
                 code="infeasible-limits")
    dist = None
    if "max_distance" in m:
        dist = ch.number(path + ("max_distance",), m["max_distance"], lo=0, lo_open=True, **COORD_LIMITS)
    fence = None
    if "fence" in m:
        raw = m["fence"]
        if not isinstance(raw, list) or len(raw) < 3:
            ch.p.add(path + ("fence",),
                     f"expected a polygon of at least 3 [east, north] points, found {found_text(raw)}")
            return None
        pts = [ch.vector(path + ("fence", i), p, 2, "an [east, north] point", **COORD_LIMITS)
               for i, p in enumerate(raw)]
        if any(p is None for p in pts):
            return None
        fence = np.array(pts)
        # A ring closed by repeating its first point (as GeoJSON and KML write polygons), or a point
        # given twice, is the same polygon: drop the repeats rather than make zero-length edges.
        keep = np.linalg.norm(fence - np.roll(fence, 1, axis=0), axis=1) > 1e-9
        fence, index = fence[keep], np.flatnonzero(keep)
        if len(fence) < 3:
            ch.p.add(path + ("fence",), f"expected at least 3 distinct [east, north] points, found {len(fence)}",
                     code="bad-polygon")
            return None
        area = signed_area(fence)
        if abs(area) < 1e-6:
            ch.p.add(path + ("fence",), "expected a polygon with an area, found a degenerate one", code="bad-polygon")
            return None
        if area < 0:
            fence, index = fence[::-1].copy(), index[::-1]
        if not is_convex(fence):
            ch.p.add(path + ("fence",), "expected a convex polygon, found a non-convex one", code="bad-polygon")
            return None
        crossing = self_crossing(fence)
        if crossing is not None:
            (a, b), (c, d) = (index[list(e)] for e in crossing)
            ch.p.add(path + ("fence",), f"expected a simple convex polygon, found one that crosses itself: the "
                     f"edge fence[{a}]-fence[{b}] meets fence[{c}]-fence[{d}] (a star, or a ring wound twice)",
                     code="bad-polygon")
            return None
    if lo is None or hi is None or lo >= hi or (dist is None and "max_distance" in m) or clearance is None:
        return None
    return Limits(min_altitude=lo, max_altitude=hi, fence=fence, max_distance=dist, clearance=clearance, **ground)


def needs_version_2(ch: Checker, path, version: int, what: str) -> bool:
    """False (and a problem reported) when a version 1 file uses a version 2 key."""
    if version >= 2:
        return True
    ch.p.add(path, f"{what} needs version: 2 (version 1 scenes are for previews only and have no {what})", key=True,
             code="needs-version-2")
    return False


def read_clearance(ch: Checker, path, value, version: int) -> float | None:
    if not needs_version_2(ch, path, version, "clearance"):
        return None
    return ch.number(path, value, lo=0, **COORD_LIMITS)


def inside_object(scene: list[SceneObject], p: np.ndarray) -> str | None:
    """Which keep-out object holds a position (None when none does): the optimiser can only pull a
    keyframe out of an object's clearance, not out of the object itself."""
    objects = scene_mod.keep_out(scene)
    if not objects:
        return None
    d = scene_mod.signed_distance(p[None], objects, grown=False)[0]
    inside = int(np.argmin(d))
    if d[inside] >= 0:
        return None
    return (f"inside scene {objects[inside].kind} '{short_text(objects[inside].name)}' ({-d[inside]:.3g} m deep), a "
            f"keep-out volume (move the keyframe out, or give the object keep_out: false)")


def simplified_fence(limits: Limits, keyframes: list[Keyframe]) -> tuple[Limits, list[str]]:
    """The limits with a fence of more than MAX_FENCE_SIDES sides replaced by one of at most that many
    inside it, holding the keyframes (the polygon every later step uses), and the warning that says so."""
    if limits.fence is None or len(limits.fence) <= fence_mod.MAX_FENCE_SIDES:
        return limits, []
    inner = fence_mod.simplify(limits.fence, np.array([k.position for k in keyframes]))
    if len(inner) == len(limits.fence):  # every vertex holds a keyframe in: the budget judges its size
        return limits, []
    return replace(limits, fence=inner), [Coded(
        "fence-simplified", f"fence simplified from {len(limits.fence)} to {len(inner)} sides, up to "
        f"{fence_mod.depth(limits.fence, inner):.3g} m inside the fence given", ("limits", "fence"))]


def inside_envelope(limits: Limits, p: np.ndarray) -> str | None:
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


def read_scene(ch: Checker, value, version: int, clearance: float, terrain: bool = False) -> list[SceneObject]:
    """The scene's objects; a box or cylinder standing on the ground (center [e, n], above_ground)
    needs a terrain model (`terrain`), which places it when the shot is loaded."""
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
            elif key in m and needs_version_2(ch, path + (key,), version, key):
                own[key] = ch.number(path + (key,), m[key], lo=0, **COORD_LIMITS) if key == "clearance" else \
                    ch.boolean(path + (key,), m[key])
        if any(v is None for v in own.values()):
            continue
        solid = {"clearance": own.get("clearance", clearance), "keep_out": version >= 2 and own.get("keep_out", True)}
        if kind == "box":
            b = ch.mapping(path + ("box",), obj["box"], {"center", "size", "heading", "above_ground"},
                           required=("center", "size"))
            if b is None or "center" not in b or "size" not in b:
                continue
            c, solid["above_ground"] = _centre(ch, path + ("box",), b, terrain)
            s = ch.vector(path + ("box", "size"), b["size"], 3, "[x, y, z] sizes", **COORD_LIMITS)
            heading = 0.0
            if "heading" in b and needs_version_2(ch, path + ("box", "heading"), version, "box heading"):
                heading = ch.number(path + ("box", "heading"), b["heading"])
            if s is not None and np.any(s <= 0):
                ch.p.add(path + ("box", "size"), f"expected positive sizes, found {s.tolist()}")
                continue
            if c is not None and s is not None and heading is not None:
                out.append(SceneObject("box", name, c, s, heading_rad=math.radians(heading), **solid))
        elif kind == "cylinder":
            if not needs_version_2(ch, path + ("cylinder",), version, "cylinder"):
                continue
            cy = ch.mapping(path + ("cylinder",), obj["cylinder"], {"center", "radius", "height", "above_ground"},
                            required=("center", "radius", "height"))
            if cy is None or not {"center", "radius", "height"} <= set(cy):
                continue
            c, solid["above_ground"] = _centre(ch, path + ("cylinder",), cy, terrain)
            r = ch.number(path + ("cylinder", "radius"), cy["radius"], lo=0, lo_open=True, **COORD_LIMITS)
            h = ch.number(path + ("cylinder", "height"), cy["height"], lo=0, lo_open=True, **COORD_LIMITS)
            if c is not None and r is not None and h is not None:
                out.append(SceneObject("cylinder", name, c, np.array([2 * r, 2 * r, h]), radius=r, **solid))
        elif kind == "point":
            c = ch.vector(path + ("point",), obj["point"], 3, "[east, north, up]", **COORD_LIMITS)
            if c is not None:
                out.append(SceneObject("point", name, c))
        else:
            g = ch.mapping(path + ("ground",), m.get("ground", {}), {"size"})
            if g is None:
                continue
            s = ch.number(path + ("ground", "size"), g.get("size", 200.0), lo=0, lo_open=True, **COORD_LIMITS)
            if s is not None:
                out.append(SceneObject("ground", name, np.zeros(3), np.array([s])))
    return out


def on_the_ground(ch: Checker, path: tuple, m: dict, key: str, what: str) -> tuple[np.ndarray | None, float | None]:
    """`m[key]` as [east, north, up], or as [east, north] with `above_ground` beside it in `m` (NaN up:
    the terrain model places it); the number of above_ground or None."""
    raw = m[key]
    if isinstance(raw, list) and len(raw) == 2 and "above_ground" in m:
        v = ch.vector(path + (key,), raw, 2, "[east, north] in metres", **COORD_LIMITS)
        above = ch.number(path + ("above_ground",), m["above_ground"], **COORD_LIMITS)
        return (np.append(v, math.nan) if v is not None else None), above
    if "above_ground" in m:
        ch.p.add(path + ("above_ground",), f"expected {what} of two numbers [east, north] with above_ground, found "
                 + (found_text(raw) if not isinstance(raw, list) else f"a list of {len(raw)} numbers"), key=True)
    return ch.vector(path + (key,), raw, 3, "[east, north, up] in metres", **COORD_LIMITS), None


def _centre(ch: Checker, path: tuple, body: dict, terrain: bool) -> tuple[np.ndarray | None, float | None]:
    centre, above = on_the_ground(ch, path, body, "center", "a center")
    if above is not None and not terrain:
        ch.p.add(path + ("above_ground",), "above_ground needs a terrain model (terrain: PATH in the shot, or "
                 "--terrain PATH)", key=True)
    return centre, above


def _look_at(ch: Checker, path: tuple, raw) -> tuple[np.ndarray | None, float | None]:
    """look_at: [east, north, up], or {position: [east, north], above_ground: m} on the terrain model."""
    if not isinstance(raw, dict):
        return ch.vector(path, raw, 3, "[east, north, up] in metres", **COORD_LIMITS), None
    m = ch.mapping(path, raw, {"position", "above_ground"}, required=("position", "above_ground"))
    if m is None or not {"position", "above_ground"} <= set(m):
        return None, None
    return on_the_ground(ch, path, m, "position", "a position")


def read_keyframe(ch: Checker, i: int, raw) -> Keyframe | None:
    """The keyframe with NaN in every number that failed (each failure reported); None when it is not
    a mapping."""
    path = ("keyframes", i)
    m = ch.mapping(path, raw, set(KEYFRAME_KEYS), required=("position",))
    if m is None:
        return None
    pos, above_ground = on_the_ground(ch, path, m, "position", "a position") if "position" in m else (None, None)
    heading = pitch = look_at = look_at_above = None
    if "look_at" in m:
        if "heading" in m or "pitch" in m:
            ch.p.add(path + ("look_at",), "expected either look_at or heading/pitch, found both")
        look_at, look_at_above = _look_at(ch, path + ("look_at",), m["look_at"])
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
                    weight=weight if weight is not None else math.nan, turn=turn, look_at=look_at,
                    above_ground=above_ground, look_at_above_ground=look_at_above)


def check_times(kfs: list[Keyframe | None], gap: float | None, problems: Problems) -> None:
    """The shot format's rules for explicit keyframe times: the first at 0, then room for the minimum
    `gap` per segment and the holds. A keyframe that failed (None, or NaN in its time or hold) and an
    unknown gap leave out the checks that need them; a time that failed only joins two intervals, whose
    sum is still needed."""
    if kfs[0] is not None and kfs[0].time_given and kfs[0].time != 0:
        problems.add(("keyframes", 0, "time"), f"expected 0 (the first keyframe is the start), found {kfs[0].time:g}",
                     code="keyframe-times")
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
            problems.add(("keyframes", b, "time"), f"expected {need}, found {kfs[b].time:g}", code="keyframe-times")
