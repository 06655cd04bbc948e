"""Routes for the legs the plan does not cover, over a version 2 shot's keep-out objects (each grown by
its clearance): the approach from take-off to the first pose, and the autopilot's return home (RTL).

The approach climbs at the start, crosses at one altitude and descends onto the first pose, as the
autopilot flies a take-off then waypoints: its crossing altitude is the lowest of the first pose's
and the grown tops of the objects below which the three legs stay clear. Both ends are points the
vehicle is at anyway: where one is already inside an object's clearance (a take-off beside a wall),
the route keeps from that object the distance it has there instead.

ArduCopter's RTL (ModeRTL::compute_return_target) climbs where it is to max(RTL_ALT, its altitude),
capped near home by RTL_CONE_SLOPE (default 3: at most 3 m up per metre from home, never below the
altitude it is at), flies straight home at that altitude and descends there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli import scene

SAME_POINT_M = 0.05
CLEAR_M = 1e-6  # a leg that touches a grown volume (the route's own crossing altitude) is clear
RTL_CONE_SLOPE = 3.0  # ArduCopter's default (RTL_CONE_SLOPE_DEFAULT)
RTL_DEFAULTS = {"ardupilot": ("RTL_ALT", 15.0), "px4": ("RTL_RETURN_ALT", 60.0)}  # m above home


def object_words(obj) -> str:
    return f"scene {obj.kind} '{obj.name}'"


@dataclass(frozen=True)
class Route:
    """(4, 3) ENU vertices: the start, the top of the climb there, the end of the crossing above the
    end, the end (legs may have no length); `cruise` the crossing altitude, m; `blocked` why it cannot
    be flown (None when it can); `over` the objects the crossing altitude was raised for."""

    points: np.ndarray
    cruise: float
    blocked: str | None = None
    over: tuple = ()

    @property
    def via(self) -> np.ndarray:
        """The vertices between the climb's top and the end that a mission flies as waypoints."""
        descends = np.linalg.norm(self.points[2] - self.points[3]) >= SAME_POINT_M
        return self.points[2:3] if descends else np.zeros((0, 3))


def _vertices(start: np.ndarray, end: np.ndarray, cruise: float) -> np.ndarray:
    return np.array([start, [start[0], start[1], cruise], [end[0], end[1], cruise], end])


def keeps(objects: list, at) -> np.ndarray:
    """(..., K) the distance a path must keep from each object: its clearance, or less where the point
    of `at` ((..., 3), where the vehicle is anyway) is already closer."""
    return np.minimum(scene.clearances(objects), scene.signed_distance(np.asarray(at, float), objects, grown=False))


def _margins(points: np.ndarray, objects: list, keep: np.ndarray) -> np.ndarray:
    """(K,) each object's smallest distance from the straight legs, less what they must keep."""
    d, _ = scene.segment_distance(points[:-1], points[1:], objects, grown=False)
    return np.min(d, axis=0) - keep


def over(start, end, objects: list, ceiling: float = math.inf) -> Route:
    """The approach from `start` to `end` over `objects` (keep-out), below `ceiling` where it can."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    base = float(end[2])
    if not objects:
        return Route(_vertices(start, end, base), base)
    keep = np.min(keeps(objects, np.array([start, end])), axis=0)
    tops = np.array([scene.vertical_range(o, max(k, 0.0))[1] for o, k in zip(objects, keep, strict=True)])
    candidates = [base] + sorted(float(t) for t in set(tops.tolist()) if t > base)
    first = None
    for cruise in candidates:
        points = _vertices(start, end, cruise)
        margin = _margins(points, objects, keep)
        first = margin if first is None else first
        if np.all(margin >= -CLEAR_M):
            raised = tuple(o for o, m in zip(objects, first, strict=True) if m < -CLEAR_M)
            blocked = None
            if cruise > ceiling + CLEAR_M:
                top = objects[int(np.argmin(np.abs(tops - cruise)))]
                blocked = (f"the approach must climb to {cruise:.1f} m to pass over {object_words(top)} (its top "
                           f"and clearance), above max_altitude {ceiling:g} m")
            return Route(points, cruise, blocked, raised)
    j = int(np.argmin(margin))
    return Route(points, candidates[-1], f"no altitude takes the approach clear of {object_words(objects[j])}: "
                                         f"its climb or descent passes {-margin[j]:.1f} m inside its clearance",
                 (objects[j],))


@dataclass(frozen=True)
class Return:
    """How an RTL from a set of points clears the keep-out objects."""

    blocked: bool
    index: int = -1  # the first point whose return is blocked
    object: object = None  # what it would cross
    needed: float = 0.0  # m above home: the return altitude (RTL_ALT) all the points' returns need
    capped: bool = False  # the cone keeps some return lower than that, whatever RTL_ALT is


def return_altitudes(points, home, rtl_alt: float, cone_slope: float = RTL_CONE_SLOPE) -> np.ndarray:
    """(M,) the altitude above home an RTL from each point returns at (ArduCopter's rule)."""
    p = np.asarray(points, float)
    up = p[:, 2] - home[2]
    target = np.maximum(rtl_alt, up)
    if cone_slope > 0:
        dist = np.hypot(p[:, 0] - home[0], p[:, 1] - home[1])
        target = np.minimum(target, np.maximum(dist * cone_slope, up))
    return np.maximum(target, up)


def _crossing(points: np.ndarray, home: np.ndarray, objects: list, altitude: np.ndarray) -> np.ndarray:
    """(M, K) whether the straight return at `altitude` (above home) from each point comes within an
    object's clearance (or closer than the point already is): the climb there, then the leg home."""
    z = home[2] + altitude
    top = np.column_stack([points[:, :2], z])
    homes = np.column_stack([np.tile(home[:2], (len(points), 1)), z])
    climb, _ = scene.segment_distance(points, top, objects, grown=False)
    across, _ = scene.segment_distance(top, homes, objects, grown=False)
    return np.minimum(climb, across) - keeps(objects, points) < -CLEAR_M


def rtl(points, home, objects: list, rtl_alt: float, cone_slope: float = RTL_CONE_SLOPE) -> Return:
    """Whether an RTL from every point of `points` ((M, 3) ENU) to `home` ((3,) ENU) at `rtl_alt` (m
    above home) clears `objects`, and if not the RTL_ALT that would."""
    p = np.asarray(points, float)
    home = np.asarray(home, float)
    if not objects or not len(p):
        return Return(False)
    alt = return_altitudes(p, home, rtl_alt, cone_slope)
    hit = _crossing(p, home, objects, alt)
    bad = np.any(hit, axis=1)
    if not np.any(bad):
        return Return(False)
    first = int(np.argmax(bad))
    tops = np.array([scene.vertical_range(o, o.clearance)[1] for o in objects]) - home[2]
    # The lowest altitude above each blocked point's objects: raised past every object it then meets.
    need = alt[bad].copy()
    q = p[bad]
    for _ in range(len(objects)):
        meets = _crossing(q, home, objects, need)
        if not np.any(meets):
            break
        need = np.maximum(need, np.max(np.where(meets, tops[None, :] + CLEAR_M, -np.inf), axis=1))
    needed = float(np.max(need))
    capped = bool(np.any(return_altitudes(q, home, needed, cone_slope) < need - CLEAR_M))
    return Return(True, first, objects[int(np.argmax(hit[first]))], needed, capped)
