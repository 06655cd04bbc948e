"""Routes for the legs the plan does not cover, past a version 2 shot's keep-out objects (each grown by
its clearance): the approach from take-off to the first pose, and the autopilot's return home (RTL).

The approach climbs at the start, crosses at one altitude and descends onto the first pose, as the
autopilot flies a take-off then waypoints. Each crossing altitude (the first pose's, and each object's
grown top) below the ceiling gets its shortest way around the objects that reach that high (over the
corners of their grown footprints, inside the fence); the shortest of these routes is flown: over a
low wall, around a tall tower. Both ends are points the vehicle is at anyway: where one is already
inside an object's clearance (a take-off beside a wall), the route keeps from that object the distance
it has there instead.

Over a terrain model (`ground`: the shot) the crossing is also at least `limits.ground_clearance`
above the model's highest ground under its level legs (the highest node of each grid cell they
cross, so at most the slope times a grid step too high): the climb and
the descent are vertical, at the take-off point and over the first pose, which the plan keeps above
the clearance, so the level legs are what the ground can meet. Raising the crossing can bring
objects into its way, so the ground's floor is taken again for the corners it then turns round.

ArduCopter's RTL (ModeRTL::compute_return_target) climbs where it is to max(RTL_ALT, its altitude),
capped near home by RTL_CONE_SLOPE (default 3: at most 3 m up per metre from home, never below the
altitude it is at), flies straight home at that altitude and descends there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.shotfile import scene

SAME_POINT_M = 0.05  # m: two route points closer than this are one (no leg between them)
CLEAR_M = 1e-6  # a leg that touches a grown volume (the route's own crossing altitude) is clear
# A vehicle on the ground reports its height only to about this: PX4 SIH said -0.1 m at its home, and
# one standing at the foot of an object drawn from the ground then seemed under it, its climb refused.
STANDING_M = 0.25
AROUND_MARGIN_M = 0.1  # a way around keeps this much more than the clearance (its legs run along it)
RTL_CONE_SLOPE = 3.0  # ArduCopter's default (RTL_CONE_SLOPE_DEFAULT)
RTL_MIN_CONE_SLOPE = 0.5  # ArduCopter flies no cone below this (config.h)
# m above home; PX4: a multicopter's (rc.mc_defaults sets 30 over the parameter's own 60, as PX4 SITL reports)
RTL_DEFAULTS = {"ardupilot": ("RTL_ALT", 15.0), "px4": ("RTL_RETURN_ALT", 30.0)}


def object_words(obj) -> str:
    return f"scene {obj.kind} '{obj.name}'"


@dataclass(frozen=True)
class Route:
    """(K, 3) ENU vertices, K >= 4: the start, the top of the climb there, the crossing's corners (around
    objects) at `cruise` m, its end above the end, the end (legs may have no length); `blocked` why it
    cannot be flown (None when it can); `over` the objects the crossing altitude was raised for,
    `around` those it turns around."""

    points: np.ndarray
    cruise: float
    blocked: str | None = None
    over: tuple = ()
    around: tuple = ()
    inside: tuple = ()  # objects holding the start, left out: the vehicle is there, the scene is wrong there

    @property
    def via(self) -> np.ndarray:
        """The vertices after the climb's top that a mission flies as waypoints before the end."""
        descends = np.linalg.norm(self.points[-2] - self.points[-1]) >= SAME_POINT_M
        return self.points[2:-1] if descends else self.points[2:-2]


def _vertices(start: np.ndarray, end: np.ndarray, cruise: float, corners=np.zeros((0, 2))) -> np.ndarray:
    level = np.column_stack([corners, np.full(len(corners), cruise)])
    return np.vstack([start, [start[0], start[1], cruise], level, [end[0], end[1], cruise], end])


def holding(objects: list, point) -> tuple:
    """The objects (not grown) that hold or touch `point` ((3,)): where the vehicle is, or its home, an
    object can only be a drawing that is wrong there (the tower the take-off is drawn in, the roof it
    took off from), not kept out of."""
    if not objects:
        return ()
    p = np.asarray(point, float)
    d = scene.signed_distance(np.array([p, p + [0.0, 0.0, STANDING_M]]), objects, grown=False)
    return tuple(o for o, dist in zip(objects, np.min(d, axis=0), strict=True) if dist <= CLEAR_M)


def over_start(objects: list, point) -> tuple:
    """The objects (not grown) right above `point` ((3,)): their footprint over it, their bottom above
    it. A vehicle there cannot climb, and unlike an object holding it, one over it is no wrong drawing
    to leave out: a roof, or a building standing on a ground the drawing puts higher than the vehicle's."""
    p = np.asarray(point, float)
    out = []
    for o in objects:
        bottom = scene.vertical_range(o)[0]
        if bottom > p[2] + STANDING_M and scene.signed_distance(np.array([[p[0], p[1], bottom + 1e-3]]), [o],
                                                             grown=False)[0, 0] <= CLEAR_M:
            out.append(o)
    return tuple(out)


def keeps(objects: list, at) -> np.ndarray:
    """(..., K) the distance a path must keep from each object: its clearance, or less where the point
    of `at` ((..., 3), where the vehicle is anyway) is already closer."""
    return np.minimum(scene.clearances(objects), scene.signed_distance(np.asarray(at, float), objects, grown=False))


def _margins(points: np.ndarray, objects: list, keep: np.ndarray) -> np.ndarray:
    """(K,) each object's smallest distance from the straight legs, less what they must keep."""
    d, _ = scene.segment_distance(points[:-1], points[1:], objects, grown=False)
    return np.min(d, axis=0) - keep


def _inside(xy: np.ndarray, halfplanes) -> np.ndarray:
    if halfplanes is None or not len(halfplanes[1]):
        return np.ones(len(xy), bool)
    g, h = halfplanes
    return np.all(xy @ g.T <= h + 1e-9, axis=1)


def _around(start, end, objects: list, keep: np.ndarray, cruise: float, halfplanes):
    """(C, 2) the corners of the shortest crossing at `cruise` from above `start` to above `end` that
    keeps clear of `objects` and inside `halfplanes` (the fence), or None: a shortest path over the
    corners of the objects' grown footprints (a visibility graph; the fence is convex, so legs
    between points inside it stay inside)."""
    from scipy.sparse.csgraph import csgraph_from_dense, dijkstra

    ranges = [scene.vertical_range(o, k) for o, k in zip(objects, keep, strict=True)]
    near = [j for j, (low, high) in enumerate(ranges) if low < cruise < high]
    corners = [scene.outline(objects[j], keep[j] + AROUND_MARGIN_M, arc_sides=2) for j in near]
    nodes = np.vstack([start[:2], end[:2], *corners])
    level = np.column_stack([nodes, np.full(len(nodes), cruise)])
    ok = _inside(nodes, halfplanes) & np.all(scene.signed_distance(level, objects, grown=False) - keep >= -CLEAR_M,
                                             axis=1)
    ok[:2] = True  # where the vehicle climbs to and descends from anyway
    idx = np.flatnonzero(ok)
    i, j = np.triu_indices(len(idx), 1)
    a, b = idx[i], idx[j]
    d, _ = scene.segment_distance(level[a], level[b], objects, grown=False)
    clear = np.all(d - keep >= -CLEAR_M, axis=1)
    length = np.full((len(nodes), len(nodes)), np.inf)
    step = np.linalg.norm(nodes[a] - nodes[b], axis=1)
    length[a[clear], b[clear]] = length[b[clear], a[clear]] = step[clear]
    dist, back = dijkstra(csgraph_from_dense(length, null_value=np.inf), indices=0, return_predecessors=True)
    if not math.isfinite(dist[1]):
        return None
    path, k = [], back[1]
    while k > 0:
        path.append(nodes[k])
        k = back[k]
    return np.array(path[::-1]).reshape(-1, 2)


def along_legs(points: np.ndarray, step: float) -> np.ndarray:
    """(M, d) points along the straight legs between consecutive (K, d) `points`, at most `step` apart
    horizontally (where a terrain model is looked up: half its grid step)."""
    p = np.asarray(points, float)
    a, b = p[:-1], p[1:]
    longest = float(np.max(np.linalg.norm(b[:, :2] - a[:, :2], axis=1), initial=0.0))
    s = np.linspace(0.0, 1.0, max(2, math.ceil(longest / step) + 1))
    return (a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]).reshape(-1, p.shape[1])


def ground_floor(level: np.ndarray, ground) -> float:
    """The lowest altitude (`up`) at which straight level legs through the (C, 2) east/north points
    keep `ground.limits.ground_clearance` above `ground.terrain` (-inf without a model)."""
    terrain = getattr(ground, "terrain", None)
    if terrain is None:
        return -math.inf
    step = float(terrain.spacing)
    pts = along_legs(level, step / 2)
    # The nodes of the grid cells under the legs: the bilinear ground of a cell is never above its highest
    # node, where samples along a leg could pass beside a peak.
    g = terrain.grid_extent
    i = np.floor((pts[:, 0] - terrain.east0) / step)[:, None] + np.array([0, 1, 0, 1])
    j = np.floor((pts[:, 1] - terrain.north0) / step)[:, None] + np.array([0, 0, 1, 1])
    e = np.clip(terrain.east0 + step * i, g.east_min, g.east_max)
    n = np.clip(terrain.north0 + step * j, g.north_min, g.north_max)
    return float(np.max(terrain.height(e, n))) - ground.ground_alt + ground.limits.ground_clearance


def _over_ground(start, end, objects, keep, cruise: float, halfplanes, ground):
    """(cruise, corners) of the crossing at `cruise` or higher that keeps the ground clearance
    (corners None: no way round the objects at that altitude)."""
    for _ in range(4):  # a higher crossing meets other objects: their corners, then the ground under them
        corners = _around(start, end, objects, keep, cruise, halfplanes) if objects else np.zeros((0, 2))
        if corners is None:
            return cruise, None
        floor = ground_floor(np.vstack([start[:2], corners, end[:2]]), ground)
        if floor <= cruise + CLEAR_M:
            return cruise, corners
        cruise = floor
    return cruise, corners


def _ground_words(cruise: float, ceiling: float) -> str:
    return (f"the approach must cross at {cruise:.1f} m to keep limits.ground_clearance above the terrain model's "
            f"ground, above max_altitude {ceiling:g} m")


def route_to(start, end, objects: list, ceiling: float = math.inf, halfplanes=None, ground=None) -> Route:
    """The approach from `start` to `end` past the keep-out `objects` (but those holding the start): at
    the lowest cost (length) of the crossing altitudes (the end's, and each object's grown top) below
    `ceiling`, over the objects in the way and around the others, inside `halfplanes` ((G, h):
    G @ [e, n] <= h, the fence), and over `ground` (the shot, with its terrain model) by its clearance."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    base = float(end[2])
    inside = holding(objects, start)
    objects = [o for o in objects if all(o is not i for i in inside)]
    if not objects:
        cruise, _ = _over_ground(start, end, [], None, base, halfplanes, ground)
        return Route(_vertices(start, end, cruise), cruise,
                     _ground_words(cruise, ceiling) if cruise > ceiling + CLEAR_M else None, inside=inside)
    keep = np.min(keeps(objects, np.array([start, end])), axis=0)
    tops = np.array([scene.vertical_range(o, max(k, 0.0))[1] for o, k in zip(objects, keep, strict=True)])
    candidates = [base] + sorted(float(t) for t in set(tops.tolist()) if t > base)
    straight = _margins(_vertices(start, end, base), objects, keep)
    in_way = [j for j, m in enumerate(straight) if m < -CLEAR_M]
    best = None
    lowest = None  # the lowest crossing over the ground, where every one is above the ceiling
    for candidate in (c for c in candidates if c <= ceiling + CLEAR_M):
        cruise, corners = _over_ground(start, end, objects, keep, candidate, halfplanes, ground)
        if corners is None:
            continue
        if cruise > ceiling + CLEAR_M:
            lowest = cruise if lowest is None else min(lowest, cruise)
            continue
        points = _vertices(start, end, cruise, corners)
        if np.any(_margins(points, objects, keep) < -CLEAR_M):
            continue  # the climb or the descent
        cost = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
        if best is None or cost < best[0]:
            best = (cost, points, cruise)
    if best is not None:
        _, points, cruise = best
        under = [j for j in in_way if tops[j] <= cruise + CLEAR_M]
        return Route(points, cruise, None, tuple(objects[j] for j in under),
                     tuple(objects[j] for j in in_way if j not in under), inside)
    if lowest is not None:
        return Route(_vertices(start, end, lowest), lowest, _ground_words(lowest, ceiling), (), (), inside)
    # None below the ceiling: say what the crossing over them would need.
    above = over_start(objects, start)
    if above:
        gap = scene.vertical_range(above[0])[0] - float(start[2])
        return Route(_vertices(start, end, base), base,
                     f"the vehicle is {gap:.1f} m below {object_words(above[0])}, inside its footprint: its climb "
                     "would pass through it, so the flight is refused (of an object standing on the ground, the "
                     "vehicle is inside: its ground is lower than the shot's there); move the vehicle, or the "
                     "object", above, (), inside)
    for cruise in candidates:
        points = _vertices(start, end, cruise)
        margin = _margins(points, objects, keep)
        if np.all(margin >= -CLEAR_M):
            top = objects[int(np.argmin(np.abs(tops - cruise)))]
            return Route(points, cruise, f"the approach must climb to {cruise:.1f} m to pass over {object_words(top)} "
                                         f"(its top and clearance), above max_altitude {ceiling:g} m, and no way "
                                         "around it stays inside the fence", tuple(objects[j] for j in in_way), (),
                         inside)
    j = int(np.argmin(margin))
    return Route(points, candidates[-1], f"no altitude takes the approach clear of {object_words(objects[j])}: "
                                         f"its climb or descent passes {-margin[j]:.1f} m inside its clearance",
                 (objects[j],), (), inside)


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
    if cone_slope >= RTL_MIN_CONE_SLOPE:
        dist = np.hypot(p[:, 0] - home[0], p[:, 1] - home[1])
        target = np.minimum(target, np.maximum(dist * cone_slope, up))
    return np.maximum(target, up)


def _crossing(points: np.ndarray, home: np.ndarray, objects: list, altitude: np.ndarray,
              keep: np.ndarray) -> np.ndarray:
    """(M, K) whether the straight return at `altitude` (above home) from each point comes within an
    object's clearance (or closer than the point already is): the climb there, then the leg home."""
    z = home[2] + altitude
    top = np.column_stack([points[:, :2], z])
    homes = np.column_stack([np.tile(home[:2], (len(points), 1)), z])
    climb, _ = scene.segment_distance(points, top, objects, grown=False)
    across, _ = scene.segment_distance(top, homes, objects, grown=False)
    return np.minimum(climb, across) - keep < -CLEAR_M


def rtl(points, home, objects: list, rtl_alt: float, cone_slope: float = RTL_CONE_SLOPE) -> Return:
    """Whether an RTL from every point of `points` ((M, 3) ENU) to `home` ((3,) ENU) at `rtl_alt` (m
    above home) clears `objects` (but those holding home), and if not the RTL_ALT that would."""
    p = np.asarray(points, float)
    home = np.asarray(home, float)
    inside = holding(objects, home)
    objects = [o for o in objects if all(o is not i for i in inside)]
    if not objects or not len(p):
        return Return(False)
    alt = return_altitudes(p, home, rtl_alt, cone_slope)
    keep = keeps(objects, p)
    hit = _crossing(p, home, objects, alt, keep)
    bad = np.any(hit, axis=1)
    if not np.any(bad):
        return Return(False)
    first = int(np.argmax(bad))
    tops = np.array([scene.vertical_range(o, o.clearance)[1] for o in objects]) - home[2]
    # The lowest altitude above each blocked point's objects: raised past every object it then meets.
    need = alt[bad].copy()
    q = p[bad]
    for _ in range(len(objects)):
        meets = _crossing(q, home, objects, need, keep[bad])
        if not np.any(meets):
            break
        need = np.maximum(need, np.max(np.where(meets, tops[None, :] + CLEAR_M, -np.inf), axis=1))
    needed = float(np.max(need))
    capped = bool(np.any(return_altitudes(q, home, needed, cone_slope) < need - CLEAR_M))
    return Return(True, first, objects[int(np.argmax(hit[first]))], needed, capped)
