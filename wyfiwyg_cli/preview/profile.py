"""The side view of a plan: its height along the horizontal path, the ground under it, the clearance
band over that ground, the keep-out objects it passes over and each keyframe's height above the
ground. Heights are metres above the take-off point without a terrain model (the ground is then that
flat plane, 0), metres AMSL with one. Shared by the shot sheet's panel and the watch page."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Passed:
    """A keep-out object the path passes over (or through): along the path from `start` to `end` (m),
    standing from `bottom` to `top` (m, the profile's frame); `clearance` grows it."""

    name: str
    start: float
    end: float
    bottom: float
    top: float
    clearance: float


@dataclass(frozen=True)
class Profile:
    distance: np.ndarray  # (N+1,) m along the horizontal path at each stage boundary
    height: np.ndarray  # (N+1,) the path's height, m
    ground: np.ndarray  # (N+1,) the ground under it, m (0 without a model)
    clearance: float | None  # limits.ground_clearance with a model, else None
    amsl: bool  # heights AMSL (a model) or above the take-off point
    model: str | None  # the model's file name
    keyframe_distance: np.ndarray  # (K,) m along the path where each keyframe is delivered
    keyframe_height: np.ndarray  # (K,) m, the keyframe as asked
    keyframe_above_ground: np.ndarray  # (K,) m above the ground under the asked keyframe
    passed: tuple[Passed, ...]


def side_view(result) -> Profile:
    from pathlib import Path

    from wyfiwyg_cli.shotfile import scene

    traj, shot = result.trajectory, result.shot
    p = traj.position
    distance = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1))])
    asked = np.array([k.position for k in shot.keyframes], float)
    terrain = shot.terrain
    if terrain is None:
        base, ground, under = 0.0, np.zeros(len(p)), np.zeros(len(asked))
    else:
        base = float(shot.ground_alt)
        ground = np.asarray(terrain.height(p[:, 0], p[:, 1]), float)
        under = np.asarray(terrain.height(asked[:, 0], asked[:, 1]), float)
    passed = []
    for obj in scene.keep_out(shot.scene):
        # Over its footprint grown by its clearance: the horizontal distance, at the object's own height.
        level = np.column_stack([p[:, :2], np.full(len(p), obj.center[2])])
        over = scene.signed_distance(level, [obj])[:, 0] <= 0
        bottom, top = scene.vertical_range(obj)
        for i, j in _runs(over):
            passed.append(Passed(obj.name, float(distance[i]), float(distance[j]), bottom + base, top + base,
                                 obj.clearance))
    return Profile(
        distance=distance, height=p[:, 2] + base, ground=ground,
        clearance=shot.limits.ground_clearance if terrain is not None else None, amsl=terrain is not None,
        model=None if terrain is None else Path(terrain.source or terrain.description).name,
        keyframe_distance=np.interp(traj.keyframe_times, traj.t, distance),
        keyframe_height=asked[:, 2] + base, keyframe_above_ground=asked[:, 2] + base - under,
        passed=tuple(passed))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))
