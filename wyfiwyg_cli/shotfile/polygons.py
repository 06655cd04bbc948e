"""Convex polygons as half-planes G @ [e, n] <= h: one definition of every horizontal envelope (the
fence, the distance 16-gon) and of the optimiser's polygonal force and speed bounds, with the tests a
fence must pass (convex, counter-clockwise, not wound twice)."""

from __future__ import annotations

import math

import numpy as np

POLYGON_SIDES = 16  # horizontal force, speed and distance bounds: inscribed regular 16-gon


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


def signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def is_convex(poly: np.ndarray) -> bool:
    edge = np.roll(poly, -1, axis=0) - poly
    cross = edge[:, 0] * np.roll(edge, -1, axis=0)[:, 1] - edge[:, 1] * np.roll(edge, -1, axis=0)[:, 0]
    return bool(np.all(cross > -1e-9 * np.max(np.abs(cross))))


def self_crossing(poly: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]] | None:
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
