"""A fence of many vertices as a polygon of a few dozen sides inside it: every fence side is a half-plane
at every stage of the QP (a 10 000-vertex fence ran for 18 minutes and crashed the solver), so a longer
fence is replaced, once, by the hull of some of its vertices, which for a convex polygon lies inside it.

Vertices go one at a time, the one whose removal cuts least deep into the fence given first, never
one whose removal would leave a keyframe outside (so a few more sides may remain); then the vertices
kept slide along the fence to even out how deep their sides cut.
"""

from __future__ import annotations

import heapq

import numpy as np

MAX_FENCE_SIDES = 32
RELAX_ROUNDS = 2
_KEYFRAME_TOLERANCE_M = 1e-7  # below the shot's envelope check (1e-6 m), so a kept keyframe passes it
_CHUNK = 1 << 20  # array elements per block where keyframes meet fence sides


def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to segments a-b, broadcast over all but the last axis (east, north)."""
    ab, ap = b - a, p - a
    s = np.clip(np.sum(ap * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(ap - s[..., None] * ab, axis=-1)


def _outside(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How far p lies right of (outside, for a counter-clockwise polygon) the line a -> b, broadcast."""
    ab, ap = b - a, p - a
    return (ab[..., 1] * ap[..., 0] - ab[..., 0] * ap[..., 1]) / np.linalg.norm(ab, axis=-1)


def depth(given: np.ndarray, inner: np.ndarray) -> float:
    """How far inside `given` the convex polygon `inner` (within it) reaches at most: the largest
    distance from a vertex of `given` to `inner` (a convex polygon's farthest point is a vertex)."""
    d = segment_distance(given[:, None], inner[None], np.roll(inner, -1, axis=0)[None])
    return float(np.max(np.min(d, axis=1)))


def _slack(keep_inside: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Each point's distance inside the fence's nearest side line."""
    from wyfiwyg_cli.shotfile.polygons import polygon_halfplanes

    g, h = polygon_halfplanes(poly)
    step = max(1, _CHUNK // len(poly))
    return np.concatenate([np.min(h - keep_inside[i:i + step] @ g.T, axis=1)
                           for i in range(0, len(keep_inside), step)] or [np.zeros(0)])


def simplify(poly: np.ndarray, keep_inside: np.ndarray | None = None,
             max_sides: int = MAX_FENCE_SIDES) -> np.ndarray:
    """A convex polygon with at most `max_sides` of the vertices of the counter-clockwise convex `poly`
    (in their order), and with every point of `keep_inside` (inside `poly`) still inside it."""
    n = len(poly)
    if n <= max_sides:
        return poly
    points = np.zeros((0, 2)) if keep_inside is None else np.asarray(keep_inside, float)[:, :2]
    # A removal that cuts c deep cuts off only points less than c inside the fence: only those need testing.
    slack = _slack(points, poly)
    order = np.argsort(slack)
    points, slack = points[order], slack[order]
    prev, nxt = np.roll(np.arange(n), 1), np.roll(np.arange(n), -1)

    def near(c: float) -> np.ndarray:
        return points[: np.searchsorted(slack, c + _KEYFRAME_TOLERANCE_M, side="right")]

    def chord(a: int, b: int) -> float:
        """How deep the chord from vertex a to b cuts into the fence given (inf: past a keyframe)."""
        between = poly[(a + 1 + np.arange((b - a - 1) % n)) % n]
        c = float(np.max(segment_distance(between, poly[a], poly[b]))) if len(between) else 0.0
        return np.inf if np.any(_outside(near(c), poly[a], poly[b]) > _KEYFRAME_TOLERANCE_M) else c

    # The first chords each skip one vertex: all at once.
    costs = segment_distance(poly, poly[prev], poly[nxt])
    close = near(float(np.max(costs)))
    step = max(1, _CHUNK // n)
    for k in range(0, len(close), step):
        cut = np.any(_outside(close[k:k + step, None], poly[prev][None], poly[nxt][None]) > _KEYFRAME_TOLERANCE_M,
                     axis=0)
        costs[cut] = np.inf
    costs = costs.tolist()
    heap = [(c, i) for i, c in enumerate(costs)]
    heapq.heapify(heap)
    alive = np.ones(n, bool)
    left = n
    while left > max_sides and heap:
        c, i = heapq.heappop(heap)
        if not alive[i] or c != costs[i]:
            continue  # an entry from before a neighbour went
        if c == np.inf:
            break
        alive[i] = False
        left -= 1
        a, b = prev[i], nxt[i]
        nxt[a], prev[b] = b, a
        for j in (a, b):
            costs[j] = chord(prev[j], nxt[j])
            heapq.heappush(heap, (costs[j], j))
    return poly[np.sort(_relax(np.flatnonzero(alive).tolist(), chord, n))]


def _relax(kept: list[int], chord, n: int, rounds: int = RELAX_ROUNDS) -> list[int]:
    """Slide each kept vertex along the fence between its neighbours to where the deeper of its two
    chords is least (one deepens as the other gets shallower: a ternary search), `rounds` times over.
    Greedy removal leaves chords of two lengths; this evens them out: a 10 000-vertex circle's 32
    sides cut 0.98 m deep from greedy removal, 0.58 m after two rounds (the regular 32-gon: 0.48 m)."""
    for _ in range(rounds):
        for k in range(len(kept)):
            a, b = kept[k - 1], kept[(k + 1) % len(kept)]

            def worst(j: int, a=a, b=b) -> float:
                return max(chord(a, (a + j) % n), chord((a + j) % n, b))

            lo, hi = 1, (b - a) % n - 1
            while hi - lo > 2:
                m1, m2 = lo + (hi - lo) // 3, hi - (hi - lo) // 3
                lo, hi = (lo, m2) if worst(m1) < worst(m2) else (m1, hi)
            best = min(range(lo, hi + 1), key=worst)
            if worst(best) < worst((kept[k] - a) % n):  # (never onto a chord past a keyframe)
                kept[k] = (a + best) % n
    return kept
