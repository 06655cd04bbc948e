"""The shot's limits as the vehicle's geofence: the fence polygon as inclusion vertices (5001), the
max_distance as an inclusion circle around the origin (5003), both in one inclusion group (the
vehicle must be inside all of them); the altitude band as the firmware's fence parameters, since the
FENCE mission type has no altitude item, with ArduPilot's FENCE_TYPE bits for what was uploaded.

Keep-out objects become exclusion zones: a box its footprint's rectangle (5002, four vertices:
ArduPilot's fence storage holds 84 points on a Pixhawk), a cylinder a circle (5004), each grown by
half the object's clearance, so that a flight that keeps the clearance stays well outside. An
exclusion zone has no height (AC_PolyFence_loader::breached tests only the horizontal position), so
an object the flight passes over, or beside closer than its clearance, is left out (and said).
"""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.base.geo import enu_to_geodetic
from wyfiwyg_cli.mission.items import FRAME_GLOBAL, MissionItem

NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
NAV_FENCE_CIRCLE_INCLUSION = 5003
NAV_FENCE_CIRCLE_EXCLUSION = 5004
EXCLUSION_GROW = 0.5  # of the object's clearance
PATH_STEP_M = 0.5  # the flight's legs are judged at points this far apart

# Altitude band -> parameters (metres): min, max. PX4 has only a ceiling (above home).
ALTITUDE_PARAMS = {"ardupilot": ("FENCE_ALT_MIN", "FENCE_ALT_MAX"), "px4": (None, "GF_MAX_VER_DIST")}


def _densified(path: np.ndarray) -> np.ndarray:
    """(N, 3) points along the straight legs of `path`, at most PATH_STEP_M apart."""
    path = np.asarray(path, float)
    if len(path) < 2:
        return path
    steps = np.maximum(1, np.ceil(np.linalg.norm(np.diff(path, axis=0), axis=1) / PATH_STEP_M)).astype(int)
    pieces = [a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a)
              for a, b, n in zip(path[:-1], path[1:], steps, strict=True)]
    return np.vstack([*pieces, path[-1:]])


def exclusions(objects: list, paths: list) -> tuple[list, list[str]]:
    """The keep-out objects that can be exclusion zones for a flight along `paths` (polylines of (N, 3)
    ENU points), and why each other one cannot."""
    from wyfiwyg_cli.mission.route import object_words
    from wyfiwyg_cli.shotfile.scene import signed_distance

    points = np.vstack([_densified(p) for p in paths]) if paths else np.zeros((0, 3))
    kept, notes = [], []
    for obj in objects:
        level = points.copy()
        level[:, 2] = obj.center[2]  # at its mid-height the distance is the horizontal one
        near = float(np.min(signed_distance(level, [obj], grown=False), initial=math.inf))
        if near >= obj.clearance - 1e-6:
            kept.append(obj)
        else:
            how = "over" if near < 0 else f"{near:.1f} m beside"
            notes.append(f"{object_words(obj)} is no exclusion fence: the flight passes {how} it (a fence "
                         f"zone has no height; clearance {obj.clearance:g} m)")
    return kept, notes


def exclusion_items(objects: list, origin) -> list[MissionItem]:
    from wyfiwyg_cli.shotfile.scene import outline

    items = []
    for obj in objects:
        grow = EXCLUSION_GROW * obj.clearance
        if obj.kind == "cylinder":
            lat, lon, _ = enu_to_geodetic(np.array([*obj.center[:2], 0.0]), origin)
            # Stored as a float (AC_PolyFence_loader): to the centimetre, rounded out.
            radius = math.ceil((obj.radius + grow) * 100) / 100
            items.append(MissionItem(NAV_FENCE_CIRCLE_EXCLUSION, FRAME_GLOBAL, (radius, 0, 0, 0),
                                     x=float(lat), y=float(lon)))
            continue
        ring = outline(obj, grow, arc_sides=1)  # the grown rectangle's corners
        lat, lon, _ = enu_to_geodetic(np.column_stack([ring, np.zeros(len(ring))]), origin)
        items += [MissionItem(NAV_FENCE_POLYGON_VERTEX_EXCLUSION, FRAME_GLOBAL, (float(len(ring)), 0, 0, 0),
                              x=float(a), y=float(b)) for a, b in zip(lat, lon, strict=True)]
    return items


def fence_items(limits, origin, excluded: list = ()) -> list[MissionItem]:
    """The inclusion items of the limits, then the exclusion zones of the `excluded` keep-out objects."""
    items = []
    if limits.fence is not None:
        ring = np.asarray(limits.fence, float)
        lat, lon, _ = enu_to_geodetic(np.column_stack([ring, np.zeros(len(ring))]), origin)
        items += [MissionItem(NAV_FENCE_POLYGON_VERTEX_INCLUSION, FRAME_GLOBAL, (float(len(ring)), 0, 0, 0),
                              x=float(a), y=float(b)) for a, b in zip(np.atleast_1d(lat), np.atleast_1d(lon),
                                                                       strict=True)]
    if limits.max_distance is not None:
        items.append(MissionItem(NAV_FENCE_CIRCLE_INCLUSION, FRAME_GLOBAL, (float(limits.max_distance), 0, 0, 0),
                                 x=origin.lat, y=origin.lon))
    return items + exclusion_items(list(excluded), origin)


# ArduPilot's FENCE_TYPE bits: the fence items and the band are enforced only with their bit set.
FENCE_TYPE_MAX_ALT, FENCE_TYPE_POLYGON, FENCE_TYPE_MIN_ALT = 1, 4, 8
ARDUCOPTER_FENCE_TYPE = 7  # its default: max altitude, circle around home, polygon


def ardupilot_fence_type(current: int, params: dict[str, float], has_items: bool) -> int:
    """FENCE_TYPE with the bits of what is uploaded (polygons and circles are both "polygon" fences)."""
    wanted = FENCE_TYPE_POLYGON if has_items else 0
    if "FENCE_ALT_MAX" in params:
        wanted |= FENCE_TYPE_MAX_ALT
    if "FENCE_ALT_MIN" in params:
        wanted |= FENCE_TYPE_MIN_ALT
    return current | wanted


def altitude_params(limits, firmware: str) -> dict[str, float]:
    low, high = ALTITUDE_PARAMS.get(firmware, (None, None))
    out = {}
    if low is not None and limits.min_altitude > 0:
        out[low] = float(limits.min_altitude)
    if high is not None:
        out[high] = float(limits.max_altitude)
    return out


def upload_fence(link, limits, origin, timeouts=None, excluded: list = ()) -> dict:
    """Upload and verify the fence items (with the `excluded` objects' zones), then set and read back
    the altitude parameters."""
    from wyfiwyg_cli.base.errors import LinkError
    from wyfiwyg_cli.mavlink import mission
    from wyfiwyg_cli.mavlink.state import read_param, set_param

    items = fence_items(limits, origin, excluded)
    if not items:
        # An empty upload would clear whatever fence the vehicle has: leave it alone instead.
        return {"fence_items": 0, "fence_params": {}}
    mission.upload_verified(link, items, mission.FENCE, timeouts or mission.Timeouts())
    wanted = altitude_params(limits, link.firmware)
    if link.firmware == "ardupilot":
        current = read_param(link, "FENCE_TYPE", retries=0)
        current = ARDUCOPTER_FENCE_TYPE if current is None else int(current)
        wanted["FENCE_TYPE"] = float(ardupilot_fence_type(current, wanted, True))
    params = {}
    for name, value in wanted.items():
        stored = set_param(link, name, value)
        if stored is None:
            raise LinkError(f"fence: the vehicle did not confirm {name} = {value:g}")
        if abs(stored - value) > 1e-3 * max(1.0, abs(value)):
            raise LinkError(f"fence: {name} reads back {stored:g}, {value:g} was sent")
        params[name] = stored
    summary = {"fence_items": len(items), "fence_params": params}
    if link.firmware == "ardupilot":
        # Not switched on here: enabling a fence is the pilot's call (it can block arming on the ground).
        enabled = read_param(link, "FENCE_ENABLE", retries=0)
        summary["fence_enabled"] = None if enabled is None else bool(enabled)
    return summary
