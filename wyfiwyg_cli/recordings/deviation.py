"""How far a flown recording strayed from its plan, after finding when the plan started in the log
(or being told):

- position and camera-angle error at equal shot time (the plan's t against the log's offset + t);
- the distance to the planned path: for each flown sample of the shot (from its start in the log to
  its arrival, see below), the shortest distance to the plan's path as a polyline in space, whatever
  the time: how well the flight kept to the line, however late it was;
- the flown duration of the shot: from the plan's start in the log (the offset) to the first time
  after it that the vehicle comes within ARRIVAL_RADIUS of the plan's final position and stays there
  SETTLE_S (or until the log ends) past the time the warped match below puts the plan's end, plus
  the time the plan itself spends inside that radius at its end (so that a flight on time takes the
  plan's duration; a slower flight's last metre counts at the plan's pace).

The start is fitted in two steps. Dynamic time warping matches the whole plan's path to the log's in
order but at any pace: a mission that takes four times as long, stopping at each waypoint, still
matches where it started, where comparing at equal times would slide the plan into the middle of
the flight. Then least squares at the plan's time step refines it: over the whole plan at equal
times when the warped pace is the plan's (within ON_TIME: a streamed flight keeps the plan's clock),
else over the plan's head (its first quarter, at least HEAD_MIN_S) with a pace fitted too, and from
there, for a flight within NEAR_TIME of the plan's pace, over the whole plan at equal times again: the
best start offset, which equal shot time means.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.optimiser.trajectory import Trajectory
from wyfiwyg_cli.recordings.track import Recording

COARSE_RATE = 2.0  # Hz, plan samples matched by the time warping
ALIGN_RATE = 4.0  # Hz, log samples matched by it: finer than the plan's, so a slower flight is matched
NEAR_TIE_M, NEAR_TIE_FRACTION = 0.1, 0.1  # per plan sample, and of the best: a match this close is a tie
ON_TIME = 1.1  # a warped pace within this factor of the plan's: the flight kept the plan's clock
NEAR_TIME = 1.25  # within this factor, the start is still the best one at the plan's clock
HEAD_FRACTION, HEAD_MIN_S = 0.25, 5.0  # the part of the plan fitted with a pace
REFINE_S, PACE_RANGE = 5.0, 2.0  # the refinement's search: s either side of the warped start, pace factor
ARRIVAL_RADIUS = 1.0  # m from the plan's final position: arrived
SETTLE_S = 2.0  # s to stay within it
MIN_COVERAGE = 0.5  # of the plan's duration: less than this is warned about
MAX_KEYFRAME_LINES = 40  # keyframe lines in the plot: more would hide the curves
CHUNK_ELEMENTS = 250_000  # (offset, plan sample) pairs evaluated at once: a few MB per array


@dataclass
class Deviation:
    t: np.ndarray  # (K,) s, plan time of each compared sample
    position_error: np.ndarray  # (K,) m, 3D distance
    heading_error: np.ndarray  # (K,) rad, log minus plan, wrapped to [-pi, pi)
    pitch_error: np.ndarray  # (K,) rad, log minus plan
    offset: float  # s: the plan's t = 0 is this recording time
    fitted: bool  # the offset was searched, not given
    coverage: float  # fraction of the plan's duration the log covers
    path_t: np.ndarray  # (L,) s after the offset, of the flown samples of the shot
    path_distance: np.ndarray  # (L,) m, shortest distance of each to the planned path
    path_nearest: np.ndarray  # (L, 3) m, the nearest point of the path
    path_nearest_t: np.ndarray  # (L,) s, plan time of that point
    duration: float | None  # s the flight took for the shot (None: it never settled at the end)


def _wrap(a):
    return (np.asarray(a, float) + math.pi) % (2 * math.pi) - math.pi


def angle_errors(heading, pitch, plan_heading, plan_pitch) -> tuple[np.ndarray, np.ndarray]:
    """Log minus plan. Past nadir (or zenith) a camera's angles have two spellings, (h, p) and
    (h + 180 deg, -180 deg - p), which point it the same way: a gimbal at its -90 deg stop on a vehicle
    that pitches nose-down reads as pitch -87 deg and the heading turned round. The spelling nearer
    the plan's is the one compared."""
    dh, dp = _wrap(heading - plan_heading), pitch - plan_pitch
    flipped_p = np.where(pitch < 0, -math.pi - pitch, math.pi - pitch)
    dh2, dp2 = _wrap(heading + math.pi - plan_heading), flipped_p - plan_pitch
    use = dh2 ** 2 + dp2 ** 2 < dh ** 2 + dp ** 2
    return np.where(use, dh2, dh), np.where(use, dp2, dp)


def _mean_square(
    traj: Trajectory, rec: Recording, t: np.ndarray, offsets: np.ndarray, pace: float = 1.0
) -> np.ndarray:
    """Mean squared position error (m^2) of the log at offset + t / pace against the plan at plan
    times `t`, per offset; in chunks of offsets, so that memory stays bounded for long flights."""
    plan = traj.at_time(t).position
    step = max(1, CHUNK_ELEMENTS // len(t))
    out = np.empty(len(offsets))
    for i in range(0, len(offsets), step):  # a few chunks, each vectorised
        lt = t / pace + offsets[i : i + step, None]
        d2 = sum((np.interp(lt, rec.t, rec.position[:, k]) - plan[:, k]) ** 2 for k in range(3))
        out[i : i + step] = d2.mean(axis=-1)
    return out


def _warped_match(traj: Trajectory, rec: Recording) -> tuple[float, float]:
    """Recording times at which the plan's start and end are matched: subsequence dynamic time
    warping of the plan's path against the log's (Euclidean distances, steps along either or both).
    A flight that repeats itself (an orbit) matches at several places: of the matches about as good
    as the best, the one that starts earliest (both start at take-off after cleaning)."""
    n = max(2, int(traj.duration * COARSE_RATE) + 1)
    plan = traj.at_time(np.linspace(0.0, traj.duration, n)).position
    lt = np.arange(rec.t[0], rec.t[-1] + 0.5 / ALIGN_RATE, 1.0 / ALIGN_RATE)
    flown = np.column_stack([np.interp(lt, rec.t, rec.position[:, k]) for k in range(3)])
    rows = np.arange(n)
    cost, start = np.full(n, np.inf), np.zeros(n, int)
    end_cost, end_start = np.empty(len(lt)), np.empty(len(lt), int)
    for j in range(len(lt)):  # one pass per log sample, vectorised over the plan
        c = np.linalg.norm(plan - flown[j], axis=1)
        # Arrive from the previous log sample: the plan advanced one sample (diagonal) or not.
        diag = np.concatenate([[0.0], cost[:-1]])
        from_diag = diag <= cost
        before = np.where(from_diag, diag, cost)
        came = np.where(from_diag, np.concatenate([[j], start[:-1]]), start)
        came[0] = j  # the plan may start at any log sample
        a = c + before
        # Then advance along the plan at this log sample (a faster flight): a min-plus scan.
        acc = np.cumsum(c)
        v = a - acc
        best = np.maximum.accumulate(np.where(v <= np.minimum.accumulate(v), rows, 0))
        cost, start = acc + v[best], came[best]
        end_cost[j], end_start[j] = cost[-1], start[-1]
    padded = np.concatenate([[np.inf], end_cost, [np.inf]])
    minima = np.flatnonzero((end_cost <= padded[:-2]) & (end_cost <= padded[2:]))
    low = end_cost.min()
    good = minima[end_cost[minima] <= low + max(NEAR_TIE_M * n, NEAR_TIE_FRACTION * low)]
    j = good[np.argmin(end_start[good])]
    return float(lt[end_start[j]]), float(lt[j])


def _refine(traj: Trajectory, rec: Recording, t: np.ndarray, start: float, pace: float | None) -> float:
    """The offset (near `start`) of least mean squared error at plan times `t`: at the plan's pace
    (None), or at a pace searched too, from `pace`. A grid first (the error's valley runs
    diagonally in offset and pace), then Nelder-Mead from its best point."""
    from scipy.optimize import minimize

    offsets = start + np.linspace(-REFINE_S, REFINE_S, 81)
    paces = [1.0] if pace is None else pace * PACE_RANGE ** np.linspace(-1.0, 1.0, 17)
    grid = np.array([_mean_square(traj, rec, t, offsets, k) for k in paces])
    k, i = np.unravel_index(int(np.argmin(grid)), grid.shape)
    step = offsets[1] - offsets[0]

    def score(x: np.ndarray) -> float:
        return float(_mean_square(traj, rec, t, x[:1], math.exp(x[1]) if len(x) > 1 else 1.0)[0])

    x0 = [offsets[i]] if pace is None else [offsets[i], math.log(paces[k])]
    simplex = np.vstack([x0, np.diag(np.full(len(x0), step)) + x0])
    best = minimize(score, x0, method="Nelder-Mead", options={"initial_simplex": simplex, "xatol": 1e-4})
    return float(best.x[0])


def fit_offset(traj: Trajectory, rec: Recording, match: tuple[float, float] | None = None) -> float:
    """The recording time at which the plan starts: matched by time warping (`match`, the warped
    start and end, when known), then refined (see the module's docstring)."""
    duration = traj.duration
    start, end = match or _warped_match(traj, rec)
    pace = duration / max(end - start, 1.0 / ALIGN_RATE)
    if 1.0 / ON_TIME <= pace <= ON_TIME:
        return _refine(traj, rec, np.linspace(0.0, duration, max(2, int(duration / traj.dt) + 1)), start, None)
    head = min(duration, max(HEAD_MIN_S, HEAD_FRACTION * duration))
    start = _refine(traj, rec, np.linspace(0.0, head, max(2, int(head / traj.dt) + 1)), start, pace)
    if not 1.0 / NEAR_TIME <= pace <= NEAR_TIME:
        return start
    # Nearly on time (a mission that kept the plan's pace but for its corners): the best start at the
    # plan's own clock near there, which equal shot time is measured by; the head alone, slow where
    # the engine accelerates, would put it seconds early.
    return _refine(traj, rec, np.linspace(0.0, duration, max(2, int(duration / traj.dt) + 1)), start, None)


def path_distance(traj: Trajectory, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per point, the shortest distance (m) to the plan's path (the polyline through its stage
    positions), the nearest point of the path and its plan time. Exact: only the segments whose
    midpoint lies within the distance to the nearest vertex plus half the longest segment can be
    nearer, found with k-d trees, so long plans cost no more than short ones per point."""
    from scipy.spatial import cKDTree

    points = np.asarray(points, float).reshape(-1, 3)
    a = traj.position[:-1]
    seg = traj.position[1:] - a
    length2 = np.einsum("ij,ij->i", seg, seg)
    if not len(points) or not len(a):
        return np.zeros(len(points)), np.tile(traj.position[0], (len(points), 1)), np.zeros(len(points))
    bound, _ = cKDTree(traj.position).query(points)
    near = cKDTree(a + seg / 2).query_ball_point(points, bound + 0.5 * math.sqrt(length2.max()) + 1e-9)
    which = np.repeat(np.arange(len(points)), [len(c) for c in near])
    cand = np.concatenate([np.asarray(c, int) for c in near])
    along = np.einsum("ij,ij->i", points[which] - a[cand], seg[cand]) / np.where(length2[cand] > 0, length2[cand], 1)
    along = np.clip(along, 0.0, 1.0)
    foot = a[cand] + along[:, None] * seg[cand]
    dist = np.linalg.norm(points[which] - foot, axis=1)
    order = np.lexsort((dist, which))  # by point, nearest first
    first = order[np.concatenate([[True], np.diff(which[order]) > 0])]
    return dist[first], foot[first], traj.t[cand[first]] + along[first] * np.diff(traj.t)[cand[first]]


def _crossing(t0: float, t1: float, d0: float, d1: float, radius: float) -> float:
    """When the distance, linear from d0 at t0 to d1 at t1, crosses `radius`."""
    return t1 if d0 == d1 else t0 + (t1 - t0) * (d0 - radius) / (d0 - d1)


def flown_duration(traj: Trajectory, rec: Recording, offset: float, matched_end: float) -> float | None:
    """Seconds the flight took for the shot (the rule in the module's docstring), or None when it
    never settles at the plan's end. The entry that counts is the one the vehicle stays in past
    `matched_end` (where the warped match puts the plan's end): a pass near the final position
    earlier in the shot, or the start of a closed path, is not the arrival."""
    end = traj.position[-1]
    plan_d = np.linalg.norm(traj.position - end, axis=1)
    out = np.flatnonzero(plan_d > ARRIVAL_RADIUS)
    if not len(out):
        return None  # the plan never leaves its end: a hover has no arrival
    k = out[-1]
    tail = traj.duration - _crossing(traj.t[k], traj.t[k + 1], plan_d[k], plan_d[k + 1], ARRIVAL_RADIUS)
    after = rec.t >= offset
    t, d = rec.t[after], np.linalg.norm(rec.position[after] - end, axis=1)
    inside = d <= ARRIVAL_RADIUS
    for i in np.flatnonzero(inside[1:] & ~inside[:-1]) + 1:  # each entry into the radius
        leaves = np.flatnonzero(~inside[i:])
        if not len(leaves) or t[i + leaves[0]] >= max(matched_end, t[i]) + SETTLE_S:
            return _crossing(t[i - 1], t[i], d[i - 1], d[i], ARRIVAL_RADIUS) - offset + tail
    return None


def deviation(traj: Trajectory, rec: Recording, offset: float | None = None, rate: float = 10.0) -> Deviation:
    if not rec.timed:
        raise InputError(
            f"{rec.file}: a mission without times cannot be compared with a plan; give a flown log"
        )
    fitted = offset is None
    match = _warped_match(traj, rec)
    if fitted:
        offset = fit_offset(traj, rec, match)
    t = np.arange(0.0, traj.duration + 1e-9, 1.0 / rate)
    inside = (t + offset >= rec.t[0]) & (t + offset <= rec.t[-1])
    for a, b in rec.gaps:  # nothing was measured there: interpolating across would invent the flight
        inside &= (t + offset <= a) | (t + offset >= b)
    if inside.sum() < 2:
        raise InputError(
            f"{rec.file}: the log ({rec.duration:.1f} s) does not overlap the plan "
            f"({traj.duration:.1f} s) at an offset of {offset:.2f} s"
        )
    t = t[inside]
    pose = traj.at_time(t)
    pos, heading, pitch = rec.interpolate(t + offset)
    duration = flown_duration(traj, rec, offset, match[1])
    shot = (rec.t >= offset) & (rec.t <= offset + (traj.duration if duration is None else duration))
    dist, nearest, nearest_t = path_distance(traj, rec.position[shot])
    heading_error, pitch_error = angle_errors(heading, pitch, pose.heading_rad, pose.pitch_rad)
    return Deviation(
        t=t,
        position_error=np.linalg.norm(pos - pose.position, axis=1),
        heading_error=heading_error,
        pitch_error=pitch_error,
        offset=float(offset),
        fitted=fitted,
        coverage=_coverage(traj.duration, rec, offset),
        path_t=rec.t[shot] - offset,
        path_distance=dist,
        path_nearest=nearest,
        path_nearest_t=nearest_t,
        duration=duration,
    )


def _coverage(duration: float, rec: Recording, offset: float) -> float:
    """Fraction of the plan's time at which the log has samples (its span less its gaps)."""
    if duration <= 0:
        return 1.0
    lo, hi = max(0.0, rec.t[0] - offset), min(duration, rec.t[-1] - offset)
    missing = sum(max(0.0, min(hi, b - offset) - max(lo, a - offset)) for a, b in rec.gaps)
    return max(0.0, hi - lo - missing) / duration


def _stat(t: np.ndarray, err: np.ndarray, traj: Trajectory, scale: float, where=None, where_t=None) -> dict:
    """rms and max of `err` (times `scale`), when and where the max is: by default the plan's pose
    at that time, else the given points (and their plan times, for the nearest keyframe)."""
    if not len(err):
        return {"rms": None, "max": None, "max_at_s": None, "max_near_keyframe": None, "max_where": None}
    i = int(np.argmax(np.abs(err)))
    names = traj.keyframe_names
    at = t[i] if where_t is None else where_t[i]
    near = None
    if len(traj.keyframe_times) and names:
        near = names[int(np.argmin(np.abs(np.asarray(traj.keyframe_times) - at)))]
    place = traj.at_time(t[i]).position if where is None else where[i]
    return {
        "rms": float(np.sqrt(np.mean(err**2)) * scale),
        "max": float(np.abs(err[i]) * scale),
        "max_at_s": float(t[i]),
        "max_near_keyframe": near,
        "max_where": [float(x) for x in place],
    }


def summary(dev: Deviation, traj: Trajectory, rec: Recording) -> dict:
    flown = dev.duration
    return {
        "log": rec.file,
        "format": rec.format,
        "offset_s": dev.offset + rec.log_start,
        "offset_fitted": dev.fitted,
        "compared_s": dev.coverage * traj.duration,
        "coverage": dev.coverage,
        "samples": len(dev.t),
        "angle_source": rec.angle_source,
        "position_error_m": _stat(dev.t, dev.position_error, traj, 1.0),
        "heading_error_deg": _stat(dev.t, dev.heading_error, traj, 180.0 / math.pi),
        "pitch_error_deg": _stat(dev.t, dev.pitch_error, traj, 180.0 / math.pi),
        "path_distance_m": _stat(dev.path_t, dev.path_distance, traj, 1.0, dev.path_nearest, dev.path_nearest_t),
        "duration_s": {
            "plan": traj.duration,
            "flown": flown,
            "ratio": None if flown is None or traj.duration <= 0 else flown / traj.duration,
            "arrival_radius_m": ARRIVAL_RADIUS,
            "settle_s": SETTLE_S,
        },
        "notes": rec.notes,
    }


def plot(dev: Deviation, traj: Trajectory, title: str, path, dpi: float = 100):
    """Position error, distance to the path and angle error against plan time, keyframes, the plan's
    end and the flight's arrival marked; PNG or SVG by the suffix."""
    from pathlib import Path

    from wyfiwyg_cli.preview.plots import new_figure, save_figure

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg"):
        raise InputError(
            f"--plot: {path}: expected a .png or .svg file name, found {path.suffix or 'no suffix'}"
        )
    fig = new_figure((10.0, 6.0), dpi)
    ax_p, ax_a = fig.subplots(2, 1, sharex=True)
    ax_p.plot(dev.t, dev.position_error, color="#1f77b4", label="position at equal time")
    ax_p.plot(dev.path_t, dev.path_distance, color="#9467bd", label="distance to the path")
    ax_p.set_ylabel("position error (m)")
    ax_a.plot(dev.t, np.degrees(dev.heading_error), color="#d62728", label="heading")
    ax_a.plot(dev.t, np.degrees(dev.pitch_error), color="#2ca02c", label="pitch")
    ax_a.set_ylabel("angle error (deg, log - plan)")
    ax_a.set_xlabel("plan time (s)")
    if len(traj.keyframe_times) <= MAX_KEYFRAME_LINES:  # more would hide the curves
        for ax in (ax_p, ax_a):
            for kt in traj.keyframe_times:
                ax.axvline(kt, color="0.6", linestyle=":", linewidth=0.8)
    ends = [(traj.duration, "0.3", f"plan ends ({traj.duration:.1f} s)")]
    if dev.duration is not None:
        ends.append((dev.duration, "#ff7f0e", f"flight arrives ({dev.duration:.1f} s)"))
    for at, color, label in ends:
        for ax in (ax_p, ax_a):
            ax.axvline(at, color=color, linestyle="--", linewidth=1.0, label=label if ax is ax_p else None)
    ax_p.legend(loc="upper right")
    ax_a.legend(loc="upper right")
    ax_p.set_title(title)
    return save_figure(fig, path, fmt)
