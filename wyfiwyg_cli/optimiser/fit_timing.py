"""The nearest feasible timing (`optimize-time --feasible`, `plan --fit-timing`): every keyframe time is
a wish, moved as little as possible so that every keyframe is reached within the tolerance.

Measure: the distance of the segment durations (holds kept) from those asked, sqrt(sum (d_i - d0_i)^2).
Search, each probe one plan on the shot's own stages:
1. per segment: the segments next to a missed keyframe get the stop-to-stop time (reach.py) where
   theirs is shorter, then grow by half while a keyframe beside them is still missed; then each grown
   segment in turn is shrunk back as far as the keyframes stay reached (its asked time if that
   reaches, else bisection to 10 ms or 0.5 %);
2. the uniform stretch of every segment by one factor, the least that reaches (bisection); only the
   factors that could be nearer than step 1's answer are tried, usually one probe.
The nearer of the two is returned, so the answer is never farther from the asked timing than a
uniform stretch of the whole shot. More time is assumed never to lose a keyframe once reached (the
limits are on speeds, forces and rates); the final plan checks the answer.

A keyframe that no time can reach is exit 2 before any search: a pitch beyond the gimbal's range, a
position deeper inside an object's clearance than the tolerance (a keyframe outside the fence, the
altitude band or the distance limit is refused when the file is read).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base.errors import InfeasibleError, InputError, ResultError, SolverError
from wyfiwyg_cli.optimiser import budget, metrics
from wyfiwyg_cli.optimiser.plannable import precheck
from wyfiwyg_cli.optimiser.planner import (
    PlanResult,
    Solved,
    binding_limits,
    bound_excess,
    missed_mask,
    plan_shot,
    solve_checked,
)
from wyfiwyg_cli.optimiser.reach import segment_bounds, unreachable_words
from wyfiwyg_cli.optimiser.timing import TIME_DECIMALS, piqp_plans
from wyfiwyg_cli.shotfile.types import Shot

GROWTH = 1.5
MAX_GROWTH = 100.0  # times the asked duration: beyond that, no timing is said to reach the keyframe
RESOLUTION_S = 0.01
RESOLUTION_REL = 0.005


@dataclass
class Segment:
    first: str
    last: str
    asked_s: float
    needed_s: float
    why: str  # the limits that bind in it at the time needed, most binding first; "" when unchanged

    def to_json(self) -> dict:
        return {"from": self.first, "to": self.last, "asked_s": self.asked_s, "needed_s": self.needed_s,
                "why": self.why}


@dataclass
class FitResult:
    shot: Shot
    before: PlanResult
    after: PlanResult
    segments: list[Segment]
    method: str  # "unchanged", "per segment" or "uniform stretch"
    distance_s: float
    uniform_distance_s: float | None  # None where the uniform stretch was shown farther without solving it
    solves: int
    piqp_solves: int  # of those, the ones PIQP made
    time_s: float

    @property
    def changed(self) -> bool:
        return self.method != "unchanged"

    def to_json(self) -> dict:
        return {"before": self.before.summary, "after": self.after.summary, "method": self.method,
                "segments": [s.to_json() for s in self.segments], "distance_s": self.distance_s,
                "uniform_distance_s": self.uniform_distance_s, "keyframe_times_s": [float(t) for t in self.shot.times],
                "solves": self.solves, "piqp_solves": self.piqp_solves, "time_s": self.time_s,
                "changed": self.changed}

    def change(self) -> str:
        if not self.changed:
            return "no change: every keyframe is reached at the times asked"
        longer = [s for s in self.segments if s.needed_s > s.asked_s]
        return (f"{len(longer)} of {len(self.segments)} segments lengthened ({self.method}), duration "
                f"{self.before.summary['duration_s']:.2f} -> {self.after.summary['duration_s']:.2f} s")

    def table(self) -> str:
        lines = [f"{'segment':32} {'asked s':>8} {'needed s':>9}  why"]
        for s in self.segments:
            lines.append(f"{s.first + ' -> ' + s.last:32} {s.asked_s:>8.3f} {s.needed_s:>9.3f}  {s.why}")
        return "\n".join(lines)


def unreachable(shot: Shot, tolerance_m: float, tolerance_deg: float) -> None:
    """InputError naming each keyframe that no timing can reach, and the limit or the object."""
    bad = unreachable_words(shot, tolerance_m, tolerance_deg)
    if bad:
        raise InputError(f"{shot.file}: no timing reaches every keyframe: {'; '.join(bad)}")


class _Probe:
    """Whether a timing reaches every keyframe, one checked solve per new timing (warm-started)."""

    def __init__(self, shot: Shot, tolerance_m: float, tolerance_deg: float, backend: str, search: budget.Search):
        self.shot, self.tol_m, self.tol_deg, self.backend = shot, tolerance_m, tolerance_deg, backend
        self.search = search
        self.last: Solved | None = None
        self.seen: dict[bytes, np.ndarray] = {}
        self.solves = 0
        self.piqp_solves = 0

    def missed(self, durations: np.ndarray) -> np.ndarray:
        key = durations.tobytes()
        if key not in self.seen:
            self.solves += 1
            retimed = self.shot.with_times(times_for(self.shot, durations))
            self.search.charge(budget.shot_estimate(retimed))
            try:
                self.last = solve_checked(retimed, backend=self.backend, previous=self.last)
                self.piqp_solves += self.last.solver.name == "piqp"
                errs = metrics.keyframe_errors(self.last.trajectory, retimed)
                self.seen[key] = missed_mask(errs, self.tol_m, self.tol_deg)
            except (SolverError, InfeasibleError):
                self.seen[key] = np.ones(len(self.shot.keyframes), bool)
        return self.seen[key]

    def reaches(self, durations: np.ndarray) -> bool:
        return not self.missed(durations).any()


def times_for(shot: Shot, durations: np.ndarray) -> np.ndarray:
    """Keyframe times from segment durations (the holds kept), as written: to the microsecond of the
    sums of millisecond durations, so that planning the written file probes the same shot."""
    return np.round(np.concatenate([[shot.times[0]], shot.times[0] + np.cumsum(durations + shot.holds[:-1])]), 6)


def _ms_up(d: np.ndarray | float):
    scale = 10**TIME_DECIMALS
    return np.ceil(np.asarray(d) * scale - 1e-6) / scale


def _beside(missed: np.ndarray) -> np.ndarray:
    """Per segment: whether a keyframe at either end of it is missed."""
    return missed[:-1] | missed[1:]


def _shrink(probe: _Probe, d: np.ndarray, lo: float, i: int) -> np.ndarray:
    """Segment i as short as it can be between lo (which did not reach) and d[i] (which did)."""
    hi = float(d[i])
    while hi - lo > max(RESOLUTION_S, RESOLUTION_REL * hi):
        mid = float(_ms_up((lo + hi) / 2))
        if mid >= hi:
            break
        trial = d.copy()
        trial[i] = mid
        if probe.reaches(trial):
            hi = mid
        else:
            lo = mid
    out = d.copy()
    out[i] = hi
    return out


def _per_segment(probe: _Probe, d0: np.ndarray, missed: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    d = d0.copy()
    grow = _beside(missed)
    d[grow] = np.maximum(d[grow], _ms_up(np.where(np.isfinite(bounds), bounds, d)[grow]))
    if np.array_equal(d, d0):
        d[grow] = _ms_up(d[grow] * GROWTH)
    while not probe.reaches(d):
        grow = _beside(probe.missed(d))
        if not grow.any() or np.any(d[grow] > MAX_GROWTH * d0[grow]):
            raise _NoTiming(probe.missed(d))
        d[grow] = _ms_up(d[grow] * GROWTH)
    # Shrink the most stretched first: it has the most to give back.
    for i in sorted(np.flatnonzero(d > d0), key=lambda i: -d[i] / d0[i]):
        trial = d.copy()
        trial[i] = d0[i]
        d = trial if probe.reaches(trial) else _shrink(probe, d, float(d0[i]), int(i))
    return d


def _uniform(probe: _Probe, d0: np.ndarray, most: float) -> float | None:
    """The least stretch factor up to `most` that reaches every keyframe (None: none does)."""
    if not probe.reaches(_ms_up(d0 * most)):
        return None
    lo, hi = 1.0, most
    while (hi - lo) > RESOLUTION_REL:
        mid = (lo + hi) / 2
        if probe.reaches(_ms_up(d0 * mid)):
            hi = mid
        else:
            lo = mid
    return hi


class _NoTiming(Exception):
    def __init__(self, missed: np.ndarray):
        self.missed = missed


def fit_timing(shot: Shot, tolerance_m: float = 0.5, tolerance_deg: float = 3.0, backend: str = "auto") -> FitResult:
    """The timing nearest the shot's own at which every keyframe is reached within the tolerance."""
    t_start = time.perf_counter()
    search = budget.Search(f"fitting the timing of {shot.file}")
    precheck(shot)
    unreachable(shot, tolerance_m, tolerance_deg)
    before = plan_shot(shot, tolerance_m=tolerance_m, tolerance_deg=tolerance_deg, backend=backend)
    d0 = np.diff(shot.times) - shot.holds[:-1]
    missed = missed_mask(metrics.keyframe_errors(before.trajectory, shot), tolerance_m, tolerance_deg)
    if not missed.any():
        return FitResult(shot, before, before, _segments(shot, d0, d0, before), "unchanged", 0.0, 0.0, 1,
                         piqp_plans(before), time.perf_counter() - t_start)
    probe = _Probe(shot, tolerance_m, tolerance_deg, backend, search)
    probe.seen[d0.tobytes()] = missed
    bounds = np.array([b for b, _ in segment_bounds(shot)])
    try:
        d = _per_segment(probe, d0, missed, bounds)
    except _NoTiming as exc:
        labels = ", ".join(k.label for k in shot.keyframes if exc.missed[k.index])
        raise ResultError(f"{shot.file}: no timing up to {MAX_GROWTH:g} times the segments asked reaches "
                          f"{labels}: {'; '.join(before.warnings[:3])}") from None
    distance = float(np.linalg.norm(d - d0))
    # A uniform stretch by s is (s - 1) |d0| away: only the factors below 1 + distance / |d0| can be nearer.
    most = 1 + distance / float(np.linalg.norm(d0))
    factor = _uniform(probe, d0, most * (1 - 1e-9)) if most > 1 + RESOLUTION_REL else None
    uniform_distance = None
    method = "per segment"
    if factor is not None:
        uniform = _ms_up(d0 * factor)
        uniform_distance = float(np.linalg.norm(uniform - d0))
        if uniform_distance < distance:
            d, distance, method = uniform, uniform_distance, "uniform stretch"
    retimed = shot.with_times(times_for(shot, d))
    search.charge(budget.shot_estimate(retimed))
    after = plan_shot(retimed, tolerance_m=tolerance_m, tolerance_deg=tolerance_deg, backend=backend)
    return FitResult(retimed, before, after, _segments(shot, d0, d, after), method, distance, uniform_distance,
                     probe.solves + 2, probe.piqp_solves + piqp_plans(before, after), time.perf_counter() - t_start)


def _segments(shot: Shot, d0: np.ndarray, d: np.ndarray, plan: PlanResult) -> list[Segment]:
    out = []
    qp, sol = plan.qp, plan.solution
    over, _ = bound_excess(qp, plan.trajectory)
    times = plan.shot.times
    for i, (a, b) in enumerate(zip(shot.keyframes, shot.keyframes[1:], strict=False)):
        why = ""
        if d[i] > d0[i]:
            binding = binding_limits(qp, sol, over, times[i] + a.hold, times[i + 1])
            why = ", ".join(binding[:2]) if binding else "the smoothness the plan prices (no limit binds)"
        out.append(Segment(a.name, b.name, float(d0[i]), float(d[i]), why))
    return out

