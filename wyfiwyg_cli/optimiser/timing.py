"""Global time optimisation (the paper's eq. time_optimization): move keyframes in time so that the
motion is smooth over the whole shot.

    minimise over keyframe times   F(t) = f(t) + W T(t)

f(t) is the optimal value of the plan's QP for keyframe times t, T the duration, its position and
camera blocks (independent QPs) each priced relative to its value at the start times (Blend): summed in
SI units the camera's rotation hardly counted, and evening out the motion squeezed its turns. Keyframes keep their
order with at least the shot format's minimum gap; anchored keyframes (the first; the last with
--keep-duration; explicit times under `plan --optimize-time`) do not move.

Why f is smooth in t here: keyframe costs are evaluated at each keyframe's exact time on the ZOH
solution (qp.py), not at the nearest stage, so moving a keyframe by a millisecond moves f by a
millisecond's worth (rounding times to stages made f a staircase whose finite-difference slopes jumped
between -22 and 0). The stage count N is kept fixed during the search, so when T changes the stages
stretch continuously; the final plan is made on the contract's grid N = round(T / dt).

Gradient, from the one solve each step needs anyway (envelope theorem): at the optimum (x*, y*),
df/dtheta = dL/dtheta (x*, y*; theta). For an interior keyframe time only its own cost rows depend on
t_j, so the derivative is analytic: 2 w (r(t_j) - k_j) . r'(t_j) plus the same for the camera angles.
For the duration (last keyframe free) every matrix depends on the stage length; dL/dT at fixed
(x*, y*) is taken by central differences of the assembly only (no solves). `gradient="fd"` is the
paper's forward-difference gradient (one extra QP per keyframe per step), kept as check and baseline.

Search: on stages of at least SEARCH_DT; the free segment durations are parameterised so that every
point is feasible (a softmax per
group of segments between anchors, whose sum is fixed, and gap + exp(z) for segments after the last
anchor), and minimised by L-BFGS with its line search (scipy), warm-starting OSQP from the previous
solution and updating its data in place when the sparsity pattern is unchanged.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.base.errors import InfeasibleError, InputError, SolverError
from wyfiwyg_cli.optimiser import budget, model
from wyfiwyg_cli.optimiser.budget import stage_count
from wyfiwyg_cli.optimiser.plannable import precheck
from wyfiwyg_cli.optimiser.planner import PlanResult, Solved, plan_shot, solve_checked, trajectory_from_solution
from wyfiwyg_cli.optimiser.qp import Target, build_qp
from wyfiwyg_cli.shotfile.types import Shot

TIME_DECIMALS = 3  # written times are rounded to milliseconds; the "after" plan uses the rounded times
# The search runs on stages of at least this length (the final plans use the shot's own dt): keyframe
# times found at 0.1 s stages gave the same objective at 0.05 s within 0.01% on the bundled shots, at a
# fraction of the cost per step. None searches on the shot's own stages.
SEARCH_DT = 0.1
SEARCH_STAGES = 500  # and at most this many stages, so that a three-minute shot searches as fast as a 50 s one
# How much the camera counts against the position by default, each relative to its start: at 0.5 the
# position jerk falls by 43-65% and the angular jerk by 15-50% on uneven_coast, uneven_city and
# uneven_river (at 1, uneven_city's position jerk fell only 39%; the plain sum, None, raised the angular
# jerk by 24-228%).
CAMERA_WEIGHT = 0.5
# The search stops when an iteration improves F by less than this, relative: at 1e-5 the last
# half of uneven_coast's 28 solves gained 1e-5 in all (the jerks the same to three digits), and with
# the first step of unit length (_Param.bounds) its line search, fed gradients only as exact as the
# solver, took 50 solves to get there; at 1e-4, 12.
RTOL = 1e-4


@dataclass
class RetimeResult:
    shot: Shot
    before: PlanResult
    after: PlanResult
    iterations: int
    evaluations: int
    time_s: float
    stop_reason: str
    objective_before: float
    objective_after: float
    history: list[float] = field(default_factory=list)
    piqp_solves: int = 0  # of the solves (the search's and the plans before and after), those PIQP made

    def to_json(self) -> dict:
        return {
            "before": self.before.summary,
            "after": self.after.summary,
            "iterations": self.iterations,
            "time_s": self.time_s,
            "stop_reason": self.stop_reason,
            "keyframe_times_s": [float(t) for t in self.shot.times],
            "evaluations": self.evaluations,
            "piqp_solves": self.piqp_solves,
            "objective_before": self.objective_before,
            "objective_after": self.objective_after,
            "changed": self.changed,
        }

    @property
    def changed(self) -> bool:
        """Whether any keyframe time differs from the shot's own (given or filled in)."""
        return not np.array_equal(self.shot.times, self.before.shot.times)

    def change(self) -> str:
        """What the re-timing did, in one line for people."""
        if not self.changed:
            return f"no change ({self.stop_reason})"
        moved = np.abs(self.shot.times - self.before.shot.times)
        b, a = self.before.summary, self.after.summary
        return (f"moved {int(np.count_nonzero(moved))} of {len(moved)} keyframe times, by up to {moved.max():.3f} s; "
                f"duration {b['duration_s']:.2f} -> {a['duration_s']:.2f} s, jerk {b['mean_jerk_mps3']:.3f} -> "
                f"{a['mean_jerk_mps3']:.3f} m/s^3")


class _Param:
    """Free segment durations <-> unconstrained z. Groups of segments between two anchored keyframes
    keep their sum (softmax); segments after the last anchor are free (gap + exp(z))."""

    def __init__(self, shot: Shot, anchored: np.ndarray):
        self.shot = shot
        self.gap = shot.timing.min_gap
        self.holds = shot.holds
        t = shot.times
        self.d0 = np.diff(t) - self.holds[:-1]
        anchors = [int(i) for i in np.flatnonzero(anchored)]
        if anchors[0] != 0:
            raise ValueError("the first keyframe is always anchored")
        self.groups = []  # (first segment, last segment + 1, fixed sum or None)
        for a, b in zip(anchors, anchors[1:], strict=False):
            if b - a > 1:
                self.groups.append((a, b, float(self.d0[a:b].sum())))
        self.trailing = anchors[-1] if anchors[-1] < len(t) - 1 else None
        self.free_keyframes = ~anchored

    @property
    def size(self) -> int:
        n = sum(b - a for a, b, _ in self.groups)
        if self.trailing is not None:
            n += len(self.d0) - self.trailing
        return n

    def bounds(self) -> list[tuple[float | None, float | None]]:
        """Bounds on z: none on the softmax logits (taken relative to the largest, they cannot
        overflow); a free segment at most ten times its starting length plus 10 s (the time weight's
        pull is what stops it, this only keeps the line search's trial steps finite). No variable has
        both bounds: L-BFGS-B steps first by the whole gradient when every one is boxed, and the logits
        once had +-30: uneven_coast's first trial times were 0.2, 0.4, 0.6 s (four of its 28 solves far
        out of reach, PIQP's) and topdown's search took 45 solves; with a first step of unit length, 12
        and 11."""
        out: list[tuple[float | None, float | None]] = [(None, None)] * sum(b - a for a, b, _ in self.groups)
        if self.trailing is not None:
            out += [(None, math.log(10 * d + 10)) for d in self.d0[self.trailing:]]
        return out

    def z0(self) -> np.ndarray:
        z = []
        eps = 1e-6
        for a, b, total in self.groups:
            spare = total - (b - a) * self.gap
            z.append(np.log(np.maximum(self.d0[a:b] - self.gap, eps * max(spare, eps)) / max(spare, eps)))
        if self.trailing is not None:
            z.append(np.log(np.maximum(self.d0[self.trailing:] - self.gap, eps)))
        return np.concatenate(z) if z else np.zeros(0)

    def durations(self, z: np.ndarray) -> np.ndarray:
        d = self.d0.copy()
        i = 0
        for a, b, total in self.groups:
            n = b - a
            s = _softmax(z[i:i + n])
            d[a:b] = self.gap + (total - n * self.gap) * s
            i += n
        if self.trailing is not None:
            d[self.trailing:] = self.gap + np.exp(z[i:])
        return d

    def times(self, z: np.ndarray) -> np.ndarray:
        d = self.durations(z)
        return np.concatenate([[0.0], np.cumsum(d + self.holds[:-1])])

    def grad_z(self, z: np.ndarray, grad_d: np.ndarray) -> np.ndarray:
        out = []
        i = 0
        for a, b, total in self.groups:
            n = b - a
            s = _softmax(z[i:i + n])
            g = grad_d[a:b]
            out.append((total - n * self.gap) * s * (g - s @ g))
            i += n
        if self.trailing is not None:
            out.append(np.exp(z[i:]) * grad_d[self.trailing:])
        return np.concatenate(out) if out else np.zeros(0)


def _softmax(z):
    e = np.exp(z - z.max())
    return e / e.sum()


CAMERA_STATES = (model.PSI, model.OMEGA, model.PSI_G, model.PHI_G)
CAMERA_INPUTS = (model.M, model.UG_PSI, model.UG_PHI)


def _camera_rows(qp) -> tuple[np.ndarray, np.ndarray]:
    """Which cost rows and which constraint rows belong to the camera's angles (the rest to the
    position): the model's two blocks share no variable, cost or constraint, so the plan's QP is two
    independent QPs and its optimum their sum."""
    lay = qp.layout
    cols = np.zeros(lay.n_vars)
    cols[lay.x(np.arange(lay.stages + 1)[:, None], np.array(CAMERA_STATES)).ravel()] = 1.0
    cols[lay.u(np.arange(lay.stages)[:, None], np.array(CAMERA_INPUTS)).ravel()] = 1.0
    return abs(qp.cost_rows) @ cols > 0, abs(qp.A) @ cols > 0


@dataclass(frozen=True)
class Blend:
    """The time optimisation's price of the two blocks: f = position * f_position + camera * f_camera.
    Both are the plan's own costs (keyframes and jerk); what differs from the plan is only how much each
    block counts when times are traded, since at fixed times the blocks are solved independently."""

    position: float = 1.0
    camera: float = 1.0

    @classmethod
    def normalised(cls, parts: tuple[float, float], camera_weight: float) -> Blend:
        """Each block relative to its value at the start times, the camera's `camera_weight` times the
        position's, the total at the start times unchanged (so that weights.time keeps its meaning).
        SI units price a m/s^3 of the vehicle like 57 deg/s^3 of the camera: re-timing then traded the
        camera's rotation away for the position's smoothness. A block with no cost (a camera that
        never turns) leaves the plain sum."""
        f_pos, f_cam = parts
        total = f_pos + f_cam
        if min(f_pos, f_cam) <= 1e-9 * total:
            return cls()
        return cls(total / ((1 + camera_weight) * f_pos), camera_weight * total / ((1 + camera_weight) * f_cam))

    def parts(self, qp, x: np.ndarray) -> tuple[float, float]:
        cam, _ = _camera_rows(qp)
        r = qp.cost_rows @ x - qp.cost_target
        wr = qp.cost_weight * r * r
        return float(wr[~cam].sum()), float(wr[cam].sum())

    def objective(self, qp, x: np.ndarray) -> float:
        f_pos, f_cam = self.parts(qp, x)
        return self.position * f_pos + self.camera * f_cam

    def lagrangian(self, qp, sol) -> float:
        """L(x, y) of the blended problem, whose duals are the plan's scaled per block (OSQP's signs:
        y > 0 prices the upper bound, y < 0 the lower one)."""
        x, y = sol.x, sol.y
        bound = np.where(y > 0, qp.u, np.where(y < 0, qp.l, 0.0))
        _, cam = _camera_rows(qp)
        scaled = y * np.where(cam, self.camera, self.position)
        return self.objective(qp, x) + float(scaled @ (qp.A @ x - bound))


def _target_rate_gradient(shot: Shot, solved: Solved, times: np.ndarray, blend: Blend = Blend()) -> np.ndarray:
    """d f / d t_j for every keyframe, from the keyframe cost rows only (envelope theorem)."""
    raw = trajectory_from_solution(solved.qp, solved.solution, shot, times, simulate=False)
    targets: list[Target] = solved.qp.targets
    tt = np.array([tg.t for tg in targets])
    pose = raw.at_time(tt)
    w = shot.weights
    g = np.zeros(len(shot.keyframes))
    for n, tg in enumerate(targets):
        kw = tg.weight
        vel = pose.velocity[n]
        i = min(int(math.floor(tg.t / raw.dt + 1e-9)), raw.stages - 1)
        head_rate = pose.body_yaw_rate[n] + raw.gimbal_rates[i, 0]
        pitch_rate = raw.gimbal_rates[i, 1]
        turn = (pose.heading_rad[n] - tg.heading_rad) * head_rate + (pose.pitch_rad[n] - tg.pitch_rad) * pitch_rate
        g[tg.keyframe] += 2 * kw * (blend.position * w.position * (pose.position[n] - tg.position) @ vel
                                    + blend.camera * w.orientation * turn)
    return g


class _Objective:
    """F(z) and its gradient, caching the last solve for warm starts."""

    def __init__(self, shot: Shot, param: _Param, weight: float, gradient: str, backend: str,
                 camera_weight: float | None = None, search: budget.Search | None = None):
        self.shot = shot
        self.search = budget.Search(f"re-timing {shot.file}") if search is None else search
        # None: the plan's own sum; otherwise normalised at the first solve (the start times).
        self.camera_weight = camera_weight
        self.blend = Blend()
        self.param = param
        self.weight = weight
        self.gradient = gradient
        self.backend = backend
        self.stages = stage_count(shot.duration, shot.timing.dt)
        self.last: Solved | None = None
        self.last_grad: np.ndarray | None = None
        self.failed = 0
        self.evaluations = 0
        self.piqp_solves = 0
        self.history: list[float] = []

    def solve(self, times) -> Solved:
        self.search.charge(budget.shot_estimate(self.shot, self.stages))
        self.evaluations += 1
        solved = solve_checked(self.shot, times, self.stages, backend=self.backend, previous=self.last)
        self.piqp_solves += solved.solver.name == "piqp"
        if self.evaluations == 1 and self.camera_weight is not None:
            self.blend = Blend.normalised(Blend().parts(solved.qp, solved.solution.x), self.camera_weight)
        self.last = solved
        return solved

    def value(self, solved: Solved) -> float:
        return self.blend.objective(solved.qp, solved.solution.x)

    def duration(self, times) -> float:
        return float(times[-1] + self.shot.keyframes[-1].hold)

    def __call__(self, z):
        times = self.param.times(z)
        try:
            solved = self.solve(times)
        except (SolverError, InfeasibleError):
            if not self.history:
                raise
            # A trial point no solver can solve is a bad step, not the end: the line search backtracks.
            self.failed += 1
            return max(self.history) * 10 + 1e6, self.last_grad
        value = self.value(solved) + self.weight * self.duration(times)
        self.history.append(value)
        g_t = self.grad_times(times, solved)
        # t_j = sum_{k<j} (d_k + hold_k): dF/dd_k = sum_{j>k} dF/dt_j, and dT/dd_k = 1.
        g_d = np.cumsum(g_t[::-1])[::-1][1:] + self.weight
        self.last_grad = self.param.grad_z(z, g_d)
        return value, self.last_grad

    def grad_times(self, times, solved: Solved) -> np.ndarray:
        free = self.param.free_keyframes
        if self.gradient == "fd":
            base = self.value(solved)
            g = np.zeros(len(times))
            h = 1e-3
            for j in np.flatnonzero(free):
                tt = times.copy()
                tt[j] += h
                g[j] = (self.value(self.solve(tt)) - base) / h
            self.last = solved
            return g
        g = _target_rate_gradient(self.shot, solved, times, self.blend)
        last = len(times) - 1
        if free[last]:
            g[last] = self._duration_derivative(times, solved)
        g[~free] = 0.0
        return g


    def _duration_derivative(self, times, solved: Solved, h: float = 1e-4) -> float:
        """dL/dT at fixed (x*, y*) by central differences of the assembly. Where a hold's still stages
        shift across the grid the shape changes on one side: then one-sided against the solved QP, and
        if both sides change, a finite difference of re-solves."""
        sides = {}
        for sign in (1, -1):
            tt = times.copy()
            tt[-1] += sign * h
            qp = build_qp(self.shot, tt, self.stages, target_stages=solved.qp.target_stages)
            if qp.A.shape == solved.qp.A.shape:
                sides[sign] = self.blend.lagrangian(qp, solved.solution)
        if len(sides) == 2:
            return (sides[1] - sides[-1]) / (2 * h)
        base = self.blend.lagrangian(solved.qp, solved.solution)
        if sides:
            sign, value = next(iter(sides.items()))
            return sign * (value - base) / h
        tt = times.copy()
        tt[-1] += h
        value = self.value(self.solve(tt))
        self.last = solved
        return (value - self.value(solved)) / h


def optimize_times(shot: Shot, *, keep_duration: bool = False, time_weight: float | None = None,
                   anchored: np.ndarray | None = None, gradient: str = "envelope", max_iter: int = 60,
                   rtol: float = RTOL, backend: str = "auto", search_dt: float | None = SEARCH_DT,
                   tolerance_m: float = 0.5, tolerance_deg: float = 3.0,
                   camera_weight: float | None = CAMERA_WEIGHT) -> RetimeResult:
    """Re-time `shot`. `anchored` marks keyframes that keep their time (default: the first, and the
    last with keep_duration). `camera_weight`: how much the camera's cost counts against the
    position's, each relative to its value at the start times (None: the plan's own sum, in which the
    camera's rotation hardly counts). Returns the re-timed shot with its plan before and after."""
    from scipy.optimize import minimize

    t_start = time.perf_counter()
    search = budget.Search(f"re-timing {shot.file}")
    weight = shot.weights.time if time_weight is None else float(time_weight)
    if camera_weight is not None and not (math.isfinite(camera_weight) and camera_weight >= 0):
        raise InputError(f"--camera-weight: expected a number >= 0, found {camera_weight:g}")
    if not keep_duration and weight <= 0:
        raise InputError(f"--time-weight: expected a number > 0 (a zero weight lets the shot grow without end), "
                         f"found {weight:g}")
    precheck(shot)
    m = len(shot.keyframes)
    if anchored is None:
        anchored = np.zeros(m, bool)
        anchored[0] = True
        anchored[-1] = keep_duration
    anchored = np.asarray(anchored, bool).copy()
    anchored[0] = True
    param = _Param(shot, anchored)
    before = plan_shot(shot, tolerance_m=tolerance_m, tolerance_deg=tolerance_deg)
    if param.size == 0 or (param.trailing is None and all(b - a < 2 for a, b, _ in param.groups)):
        return RetimeResult(shot, before, before, 0, 0, time.perf_counter() - t_start,
                            "nothing to optimise: every keyframe time is fixed", before.summary["objective"],
                            before.summary["objective"], piqp_solves=piqp_plans(before))
    search_shot = shot
    if search_dt is not None:
        search_dt = max(search_dt, shot.duration / SEARCH_STAGES)
    if search_dt is not None and search_dt > shot.timing.dt:
        search_shot = dataclasses.replace(shot, timing=dataclasses.replace(shot.timing, dt=search_dt))
    obj = _Objective(search_shot, param, 0.0 if param.trailing is None else weight, gradient, backend,
                     camera_weight, search)
    try:
        res = minimize(obj, param.z0(), jac=True, method="L-BFGS-B", bounds=param.bounds(),
                       options={"maxiter": max_iter, "ftol": rtol, "gtol": 1e-8, "maxls": 10})
    except (SolverError, InfeasibleError) as exc:
        return _unchanged(shot, before, obj, t_start, f"the search grid's first solve failed ({exc.message})")
    if res.status == 1:
        reason = f"iteration cap ({max_iter}) reached"
    elif res.status == 0:
        reason = "relative improvement below tolerance" if "REDUCTION" in str(res.message) else "gradient ~ 0"
    else:
        reason = "line search could not improve further (objective flat at solver precision)"
    if obj.failed:
        reason += f"; {obj.failed} trial points could not be solved and were treated as bad steps"
    times = _rounded_times(param.times(res.x), shot, anchored)
    retimed = shot.with_times(times)
    search.charge(budget.shot_estimate(retimed))
    try:
        after = plan_shot(retimed, tolerance_m=tolerance_m, tolerance_deg=tolerance_deg)
    except (SolverError, InfeasibleError) as exc:
        return _unchanged(shot, before, obj, t_start, f"{reason}; the re-timed shot could not be planned on its "
                          f"own stages ({exc.message}): kept the original times", int(res.nit))
    objective_after = _value(after, obj) + obj.weight * retimed.duration
    objective_before = _value(before, obj) + obj.weight * shot.duration
    if objective_after > objective_before:
        # The search grid or the rounding can disagree with the shot's own grid near a flat optimum:
        # never hand back times that plan worse than the ones given.
        return _unchanged(shot, before, obj, t_start, f"{reason}; no improvement on the shot's own stages, "
                          "kept the original times", int(res.nit))
    return RetimeResult(retimed, before, after, int(res.nit), obj.evaluations, time.perf_counter() - t_start,
                        reason, objective_before, objective_after, obj.history,
                        obj.piqp_solves + piqp_plans(before, after))


def _unchanged(shot: Shot, before: PlanResult, obj: _Objective, t_start: float, reason: str,
               iterations: int = 0) -> RetimeResult:
    value = _value(before, obj) + obj.weight * shot.duration
    return RetimeResult(shot.with_times(shot.times), before, before, iterations, obj.evaluations,
                        time.perf_counter() - t_start, reason, value, value, obj.history,
                        obj.piqp_solves + piqp_plans(before))


def piqp_plans(*plans: PlanResult) -> int:
    """How many of these plans PIQP solved (the fallback)."""
    return sum(p.summary["solver"]["name"] == "piqp" for p in plans)


def _value(plan: PlanResult, obj: _Objective) -> float:
    """The search's objective (blended as it was) on a plan made on the shot's own stages."""
    return obj.blend.objective(plan.qp, plan.solution.x)


def _rounded_times(times: np.ndarray, shot: Shot, anchored: np.ndarray) -> np.ndarray:
    """Times rounded to milliseconds (what the re-timed file says), but for the file's own: an anchor
    the file gave keeps its exact value (an anchor it left untimed, the filled-in end of a shot kept at
    its duration, is rounded too). Rounding never breaks the minimum gap: forward, a free time moves up
    to the gap after its predecessor; backward, down to the gap before its successor."""
    scale = 10**TIME_DECIMALS
    anchored = anchored & np.array([k.time_given or k.index == 0 for k in shot.keyframes])
    out = np.where(anchored, shot.times, np.round(times * scale) / scale)
    gap = shot.timing.min_gap
    holds = shot.holds
    for j in range(1, len(out)):
        low = out[j - 1] + holds[j - 1] + gap
        if not anchored[j] and out[j] < low - 1e-12:
            out[j] = math.ceil(low * scale - 1e-9) / scale
    for j in range(len(out) - 2, 0, -1):
        high = out[j + 1] - holds[j] - gap
        if not anchored[j] and out[j] > high + 1e-12:
            out[j] = math.floor(high * scale + 1e-9) / scale
    return out


def optimize_untimed(shot: Shot, backend: str = "auto", tolerance_m: float = 0.5,
                     tolerance_deg: float = 3.0) -> RetimeResult:
    """`plan --optimize-time`: the keyframes the file gave no time are chosen by the optimisation;
    explicit times are anchors. A trailing untimed stretch trades duration with weights.time."""
    anchored = np.array([k.time_given for k in shot.keyframes])
    anchored[0] = True
    return optimize_times(shot, keep_duration=bool(anchored[-1]), anchored=anchored, backend=backend,
                          tolerance_m=tolerance_m, tolerance_deg=tolerance_deg)
