"""The ground as a hard limit of the plan, where a shot has a terrain model (wyfiwyg_cli.terrain).

The ground is not convex, so it cannot be one set of rows. Each node of the QP gets a floor instead:
the highest ground within a disc around where that node was (the reference path first, then the last
solve) plus `limits.ground_clearance`, as a lower bound of its altitude; and, with
`limits.max_above_ground`, a ceiling: the lowest ground in the disc plus that height. A disc holds the
node's share of the stage on either side and a margin for how far the next solve may move it, so a
plan whose nodes stay inside their discs keeps the clearance at every node and between them. After
each solve the plan is measured at SAMPLES_PER_STAGE points a stage, bilinearly on the model (as its
verification measures it); where it came closer than the clearance (its nodes having moved past
their margins), the floors are taken again around the new path with wider margins, and the same QP
(the same rows, new bounds) is solved warm. The bounds are
conservative by at most the ground's slope times the disc's radius (a few metres on a hillside).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base import progress
from wyfiwyg_cli.base.errors import InfeasibleError

SAMPLES_PER_STAGE = 10
TOLERANCE_M = 0.05  # the clearance a plan may miss by: the solver's own accuracy, not the model's
FIRST_MARGIN_M = 3.0  # how far the first solve may move a node from the reference path
ROUNDS = 8
GROUP = "ground clearance"


@dataclass
class Floors:
    """Bounds on each node's `up`."""

    lower: np.ndarray  # (n + 1,) m, ENU up
    upper: np.ndarray  # (n + 1,) m, ENU up (inf without max_above_ground)


def _stencil(radius: float, step: float) -> np.ndarray:
    """Offsets of a square lattice of `step` inside a disc of `radius` (with its centre and rim)."""
    k = max(1, math.ceil(radius / step))
    g = np.arange(-k, k + 1) * (radius / k)
    ee, nn = np.meshgrid(g, g)
    inside = ee ** 2 + nn ** 2 <= radius ** 2 * (1 + 1e-9)
    rim = np.linspace(0, 2 * math.pi, 16, endpoint=False)
    return np.vstack([np.column_stack([ee[inside], nn[inside]]), radius * np.column_stack([np.cos(rim), np.sin(rim)])])


def floors(shot, east_north: np.ndarray, margin: np.ndarray) -> Floors:
    """The bounds of each node around `east_north` (n + 1, 2), holding for a move of `margin`."""
    terrain = shot.terrain
    half_stage = np.zeros(len(east_north))
    step = np.linalg.norm(np.diff(east_north, axis=0), axis=1) / 2
    half_stage[:-1] = step
    half_stage[1:] = np.maximum(half_stage[1:], step)
    radius = half_stage + margin
    lo = np.empty(len(east_north))
    hi = np.empty(len(east_north))
    # Nodes share a stencil per radius bucket: the radii vary little along a shot.
    spacing = float(terrain.spacing)
    bucket = np.ceil(radius / (spacing / 2)).astype(int)
    for b in np.unique(bucket):
        idx = np.flatnonzero(bucket == b)
        off = _stencil(max(b, 1) * spacing / 2, spacing / 2)
        pts = east_north[idx, None, :] + off[None]
        h = terrain.height(pts[..., 0], pts[..., 1])
        lo[idx] = h.max(axis=1)
        hi[idx] = h.min(axis=1)
    limits = shot.limits
    lower = lo - shot.ground_alt + limits.ground_clearance
    upper = (hi - shot.ground_alt + limits.max_above_ground if limits.max_above_ground is not None
             else np.full(len(lo), np.inf))
    return Floors(lower, upper)


def first_floors(shot, reference_east_north: np.ndarray) -> Floors:
    return floors(shot, reference_east_north, np.full(len(reference_east_north), FIRST_MARGIN_M))


def height_above(shot, p: np.ndarray) -> np.ndarray:
    """How far ENU points (..., 3) are above the shot's terrain model, metres."""
    return shot.terrain.above(p, shot.ground_alt)


def clearance_along(shot, traj) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, ENU positions and heights above the ground at SAMPLES_PER_STAGE points a stage."""
    t = np.arange(traj.stages * SAMPLES_PER_STAGE + 1) * (traj.dt / SAMPLES_PER_STAGE)
    p = traj.at_time(t).position
    return t, p, height_above(shot, p)


def _settled(shot, traj) -> bool:
    """Whether the plan keeps the clearance (and max_above_ground) as measured on the model: what its
    verification checks, whatever its nodes' discs were."""
    _, _, above = clearance_along(shot, traj)
    too_high = (shot.limits.max_above_ground is not None
                and above.max() > shot.limits.max_above_ground + TOLERANCE_M)
    return bool(above.min() >= shot.limits.ground_clearance - TOLERANCE_M and not too_high)


ROUNDS_TASK = "ground rounds"  # what the progress line says (the planner ends it)


def floors_bind(qp) -> bool:
    """Whether the QP's reference path, around which build_qp took the first floors, is below one of
    them or above a ceiling: then the plan rests on them."""
    rows = qp.row_group == qp.groups.index(GROUP)
    up = _nodes(qp)[:, 2]
    return bool(np.any(up < qp.l[rows]) or np.any(up > qp.u[rows]))


def solve_above(shot, qp, solve):
    """Solve `qp` (built with the ground's rows, one per node) in rounds until the plan keeps the
    ground clearance; `solve(qp, previous)` is one solve with the scene's objects kept out."""
    rows = np.flatnonzero(qp.row_group == qp.groups.index(GROUP))
    # build_qp took the first floors around the reference path, FIRST_MARGIN_M wide
    centres = _nodes(qp)[:, :2]
    margin = np.full(len(centres), FIRST_MARGIN_M)
    previous = None
    for done in range(ROUNDS):
        progress.report(ROUNDS_TASK, done + 1, ROUNDS)
        solved = solve(qp, previous)
        if _settled(shot, solved.trajectory):
            return solved
        nodes = _nodes(qp, solved.solution.x)[:, :2]
        margin = np.maximum(2 * margin, np.linalg.norm(nodes - centres, axis=1) + 1.0)
        fl = floors(shot, nodes, margin)
        qp.l[rows], qp.u[rows], centres = fl.lower, fl.upper, nodes
        previous = solved
    t, p, above = clearance_along(shot, solved.trajectory)
    worst = int(np.argmin(above))
    raise InfeasibleError(
        f"the plan could not keep limits.ground_clearance {shot.limits.ground_clearance:g} m over the terrain "
        f"in {ROUNDS} rounds: {above[worst]:.1f} m above the ground at t = {t[worst]:.2f} s "
        f"(east {p[worst, 0]:.0f} m, north {p[worst, 1]:.0f} m)")


def _nodes(qp, x: np.ndarray | None = None) -> np.ndarray:
    """Each node's ENU position in the solution `x` (the QP's reference guess by default)."""
    x = qp.x_ref if x is None else x
    return x[qp.layout.x(np.arange(qp.layout.stages + 1)[:, None], np.arange(3)[None])]


def summary_figures(traj, shot) -> dict:
    """The plan's lowest and highest height above the ground, and where the lowest is."""
    if shot.terrain is None:
        return {}
    t, p, above = clearance_along(shot, traj)
    worst = int(np.argmin(above))
    return {"terrain": shot.terrain.description, "min_ground_clearance_m": float(above[worst]),
            "min_ground_clearance_t_s": float(t[worst]),
            "min_ground_clearance_at_m": [float(p[worst, 0]), float(p[worst, 1])],
            "max_above_ground_m": float(above.max()),
            "keyframe_above_ground_m": [float(a) for a in keyframe_heights(shot)]}


def keyframe_heights(shot) -> np.ndarray:
    """Each keyframe's height above the model's ground, metres."""
    return height_above(shot, np.array([k.position for k in shot.keyframes]))
