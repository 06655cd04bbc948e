"""Geometry of a shot's keep-out volumes (format version 2): boxes (turned about the vertical by their
heading) and vertical cylinders, each grown by its clearance. Shared by the optimiser, the checks, the
previews and the flight side (routes, fences, exports).

Every function is vectorised over points (the last axis has the objects). Distances are signed,
negative inside. Boxes and cylinders are convex, so the signed distance is convex along any straight
line: the closest approach of a straight leg is found by a golden-section search, exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.shotfile.types import SceneObject

# The keep-out measure (issue 13): a path is clear when it never comes closer to an object than its
# clearance less this.
CLEARANCE_TOLERANCE_M = 0.05
_GOLDEN = (math.sqrt(5) - 1) / 2
_SEARCH_STEPS = 60  # golden-section steps: the leg's length times 0.618^60 (1e-13 of it)


def keep_out(scene: list[SceneObject]) -> list[SceneObject]:
    """The objects the path keeps out of (a version 2 shot's boxes and cylinders not opted out)."""
    return [o for o in scene if o.keep_out]


def clearances(objects: list[SceneObject]) -> np.ndarray:
    return np.array([o.clearance for o in objects], dtype=float)


def _axes(obj: SceneObject) -> np.ndarray:
    """(2, 2) the box's x and y axes in east/north: heading turns its y axis clockwise from north."""
    c, s = math.cos(obj.heading_rad), math.sin(obj.heading_rad)
    return np.array([[c, -s], [s, c]])


@dataclass
class Nearest:
    """Per point and object: the signed distance to the object itself (not grown), the nearest point
    of its surface and the outward normal there. {x: normal . (x - point) >= 0} is a half-space that
    holds no part of the object (a supporting plane: the objects are convex)."""

    distance: np.ndarray  # (..., K)
    point: np.ndarray  # (..., K, 3)
    normal: np.ndarray  # (..., K, 3)


def _nearest_box(p: np.ndarray, obj: SceneObject) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    axes = _axes(obj)
    d = p - obj.center
    local = np.concatenate([d[..., :2] @ axes.T, d[..., 2:]], axis=-1)  # (x, y, z) in the box's frame
    half = obj.size / 2
    q = np.abs(local) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    deepest = q.max(axis=-1)
    inside = deepest < 0
    near = np.clip(local, -half, half)
    # Inside: the nearest face, its point straight out from p, its normal that face's axis.
    face = np.argmax(q, axis=-1)
    onface = np.take_along_axis(local, face[..., None], -1)[..., 0]
    side = np.where(onface >= 0, 1.0, -1.0)
    hit = np.arange(3) == face[..., None]
    near = np.where(inside[..., None] & hit, (side * np.take(half, face))[..., None], near)
    out_dir = local - near
    length = np.linalg.norm(out_dir, axis=-1, keepdims=True)
    normal = np.where(inside[..., None] | (length == 0), hit * side[..., None],
                      out_dir / np.where(length > 0, length, 1.0))
    dist = np.where(inside, deepest, outside)

    def world(v, offset):
        return np.concatenate([v[..., :2] @ axes + offset[:2], v[..., 2:] + offset[2]], axis=-1)

    return dist, world(near, obj.center), world(normal, np.zeros(3))


def _nearest_cylinder(p: np.ndarray, obj: SceneObject) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    d = p - obj.center
    rho = np.hypot(d[..., 0], d[..., 1])
    # On the axis every radial direction is nearest: take east.
    u = np.where(rho[..., None] > 0, d[..., :2] / np.where(rho > 0, rho, 1.0)[..., None], np.array([1.0, 0.0]))
    r, half_h = obj.radius, obj.size[2] / 2
    dr, dz = rho - r, np.abs(d[..., 2]) - half_h
    inside = (dr < 0) & (dz < 0)
    side = np.where(d[..., 2] >= 0, 1.0, -1.0)
    near_rho = np.where(inside & (dr >= dz), r, np.minimum(rho, r))
    near_z = np.where(inside & (dz > dr), side * half_h, np.clip(d[..., 2], -half_h, half_h))
    near = np.concatenate([near_rho[..., None] * u, near_z[..., None]], axis=-1)
    out_dir = np.concatenate([(rho - near_rho)[..., None] * u, (d[..., 2] - near_z)[..., None]], axis=-1)
    length = np.linalg.norm(out_dir, axis=-1, keepdims=True)
    radial = np.concatenate([u, np.zeros(u.shape[:-1] + (1,))], axis=-1)
    axial = np.zeros_like(radial)
    axial[..., 2] = side
    through_side = (dr >= dz)[..., None]
    normal = np.where(inside[..., None] | (length == 0), np.where(through_side, radial, axial),
                      out_dir / np.where(length > 0, length, 1.0))
    dist = np.where(inside, np.maximum(dr, dz), np.hypot(np.maximum(dr, 0), np.maximum(dz, 0)))
    return dist, near + obj.center, normal


_NEAREST = {"box": _nearest_box, "cylinder": _nearest_cylinder}


def nearest(points, objects: list[SceneObject]) -> Nearest:
    """Nearest surface points and normals of `objects` (boxes and cylinders) from (..., 3) points."""
    p = np.asarray(points, dtype=float)
    found = [_NEAREST[o.kind](p, o) for o in objects]
    if not found:
        return Nearest(np.zeros(p.shape[:-1] + (0,)), np.zeros(p.shape[:-1] + (0, 3)),
                       np.zeros(p.shape[:-1] + (0, 3)))
    dist, point, normal = zip(*found, strict=True)
    return Nearest(np.stack(dist, axis=-1), np.stack(point, axis=-2), np.stack(normal, axis=-2))


def support(obj: SceneObject, direction) -> float:
    """max over the object of direction . x: {x: d . x >= support} holds no part of it."""
    d = np.asarray(direction, dtype=float)
    if obj.kind == "cylinder":
        return float(d @ obj.center + obj.radius * math.hypot(d[0], d[1]) + obj.size[2] / 2 * abs(d[2]))
    along = np.concatenate([_axes(obj) @ d[:2], d[2:]])
    return float(d @ obj.center + np.abs(along) @ (obj.size / 2))


def signed_distance(points, objects: list[SceneObject], grown: bool = True) -> np.ndarray:
    """(..., K) signed distance from (..., 3) points to each object, grown by its clearance unless
    `grown` is false (negative inside). (nearest's distances without its (..., K, 3) points and normals:
    a finely sampled plan and many objects.)"""
    p = np.asarray(points, dtype=float)
    d = np.stack([_NEAREST[o.kind](p, o)[0] for o in objects], axis=-1) if objects else np.zeros(p.shape[:-1] + (0,))
    return d - clearances(objects) if grown else d


def bounds(objects: list[SceneObject]) -> np.ndarray:
    """(K, 2, 3) each object's axis-aligned bounding box: its lowest and highest east, north and up."""
    half = np.array([np.abs(_axes(o)).T @ (o.size[:2] / 2) if o.kind == "box" else np.full(2, o.radius)
                     for o in objects]).reshape(-1, 2)
    half = np.column_stack([half, [o.size[2] / 2 for o in objects]])
    center = np.array([o.center for o in objects], dtype=float).reshape(-1, 3)
    return np.stack([center - half, center + half], axis=1)


def box_gaps(lo: np.ndarray, hi: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(C, K) the distance between each of C boxes (corners lo and hi, (C, 3) each) and each of K boxes
    ((K, 2, 3), as bounds gives them): 0 where they meet. A lower bound of the distance between any
    two things they hold."""
    gap = np.maximum(np.maximum(boxes[None, :, 0] - hi[:, None], lo[:, None] - boxes[None, :, 1]), 0.0)
    return np.linalg.norm(gap, axis=-1)


def segment_distance(a, b, objects: list[SceneObject], grown: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The closest approach of each straight leg a -> b ((M, 3) each) to each object: (M, K) signed
    distances (grown by the clearance unless `grown` is false) and (M, K) where on the leg, 0 at a to
    1 at b."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    m, k = len(a), len(objects)
    lo, hi = np.zeros((m, k)), np.ones((m, k))
    leg = (b - a)[:, None, :]

    def f(s):  # the distance to object j at fraction s[:, j] of every leg
        pts = a[:, None, :] + s[..., None] * leg
        return np.stack([_NEAREST[o.kind](pts[:, j], o)[0] for j, o in enumerate(objects)], axis=-1) \
            if k else np.zeros((m, 0))

    x1, x2 = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(_SEARCH_STEPS):
        left = f1 <= f2  # the minimum of a convex function lies in [lo, x2]
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        x2n = np.where(left, x1, lo + _GOLDEN * (hi - lo))
        x1n = np.where(left, hi - _GOLDEN * (hi - lo), x2)
        fn = f(np.where(left, x1n, x2n))
        f2, f1 = np.where(left, f1, fn), np.where(left, fn, f2)
        x1, x2 = x1n, x2n
    s = (lo + hi) / 2
    # The ends themselves: a leg that starts at its closest point ends the search a hair inside.
    cand = np.stack([np.zeros((m, k)), s, np.ones((m, k))])
    vals = np.stack([f(c) for c in cand])
    best = np.argmin(vals, axis=0)
    dist = np.take_along_axis(vals, best[None], 0)[0]
    s = np.take_along_axis(cand, best[None], 0)[0]
    return (dist - clearances(objects) if grown else dist), s


@dataclass
class Approach:
    """The closest a path comes to the keep-out objects: to the object whose clearance it comes nearest
    to using up (the nearest object when all have the same clearance)."""

    object: SceneObject
    distance: float  # m from the object's surface (negative: inside it)
    margin: float  # m, distance - the object's clearance (negative: inside the clearance)
    point: np.ndarray  # (3,) where on the path
    index: int  # the point (legs=False) or the leg from point index to index + 1 (legs=True)
    fraction: float  # along that leg, 0 to 1 (0 for points)


def clips(approach: Approach | None) -> bool:
    """Whether a path's closest approach gives up more of an object's clearance than the keep-out
    measure allows."""
    return approach is not None and approach.margin < -CLEARANCE_TOLERANCE_M


def closest_approach(points, objects: list[SceneObject], legs: bool = True) -> Approach | None:
    """The closest approach of a path of (M, 3) points to `objects`, taking consecutive points as
    straight legs (the way a waypoint mission flies) or, with `legs=False`, the points alone (a
    finely sampled trajectory). None without objects."""
    p = np.asarray(points, dtype=float)
    if not objects or len(p) == 0:
        return None
    if legs and len(p) > 1:
        d, s = segment_distance(p[:-1], p[1:], objects, grown=False)
    else:
        d, s = signed_distance(p, objects, grown=False), np.zeros((len(p), len(objects)))
    margin = d - clearances(objects)
    i, j = np.unravel_index(int(np.argmin(margin)), margin.shape)
    at = p[i] + s[i, j] * (p[i + 1] - p[i]) if legs and len(p) > 1 else p[i]
    return Approach(objects[j], float(d[i, j]), float(margin[i, j]), at, int(i), float(s[i, j]))


def box_corners(obj: SceneObject, grow: float = 0.0) -> np.ndarray:
    """(8, 3) corners of a box (its extents grown by `grow` on every side), in the order of the bits
    of 0..7: bit 2 the x axis, bit 1 y, bit 0 z, set meaning the upper side."""
    bits = (np.arange(8)[:, None] >> np.array([2, 1, 0])) & 1
    local = (bits - 0.5) * (obj.size + 2 * grow)
    return np.concatenate([local[:, :2] @ _axes(obj) + obj.center[:2], local[:, 2:] + obj.center[2]], axis=1)


def footprint_points(obj: SceneObject, step: float) -> np.ndarray:
    """(P, 2) east/north points over a box's or cylinder's footprint: its outline and a lattice of
    `step` inside it (where the ground under it is looked up)."""
    ring = outline(obj)
    lo, hi = ring.min(axis=0), ring.max(axis=0)
    count = np.clip(np.ceil((hi - lo) / max(step, 1e-3)).astype(int) + 1, 2, 200)
    ee, nn = np.meshgrid(np.linspace(lo[0], hi[0], count[0]), np.linspace(lo[1], hi[1], count[1]))
    grid = np.column_stack([ee.ravel(), nn.ravel()])
    mid = float(obj.center[2]) if np.isfinite(obj.center[2]) else 0.0
    probe = SceneObject(obj.kind, obj.name, np.array([obj.center[0], obj.center[1], mid]),
                        np.array([obj.size[0], obj.size[1], 1.0]), obj.heading_rad, obj.radius)
    inside = signed_distance(np.column_stack([grid, np.full(len(grid), mid)]), [probe], grown=False)[:, 0] <= 0
    return np.vstack([ring, grid[inside], obj.center[None, :2]])


def outline(obj: SceneObject, grow: float = 0.0, arc_sides: int = 8) -> np.ndarray:
    """(P, 2) counter-clockwise east/north polygon holding the object's footprint grown by `grow`: a
    box's rectangle with rounded corners, a cylinder's circle, each arc of `arc_sides` sides per
    quarter turn drawn outside it (its sides touch the arc), so the polygon never cuts into the grown
    footprint (what an exclusion fence needs)."""
    step = (math.pi / 2) / arc_sides
    outer = grow / math.cos(step / 2)
    if obj.kind == "cylinder":
        theta = (np.arange(4 * arc_sides) + 0.5) * step
        radius = (obj.radius + grow) / math.cos(step / 2)
        return obj.center[:2] + radius * np.column_stack([np.cos(theta), np.sin(theta)])
    half = obj.size[:2] / 2
    quads = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])  # counter-clockwise, starting north-east
    pts = []
    for q, quad in enumerate(quads):
        theta = q * math.pi / 2 + (np.arange(arc_sides) + 0.5) * step
        # (Below a micrometre the arcs' vertices would coincide: the grown rectangle's corners then.)
        arc = np.column_stack([np.cos(theta), np.sin(theta)]) * outer if grow > 1e-6 else quad[None] * grow
        pts.append(quad * half + arc)
    local = np.vstack(pts)
    return local @ _axes(obj) + obj.center[:2]


def vertical_range(obj: SceneObject, grow: float = 0.0) -> tuple[float, float]:
    """The object's bottom and top heights grown by `grow`, m."""
    half = obj.size[2] / 2 + grow
    return float(obj.center[2] - half), float(obj.center[2] + half)
