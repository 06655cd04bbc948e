"""Shot -> checked Trajectory: build the QP, solve it, forward-simulate, check, summarise."""

from __future__ import annotations

import math
import shlex
import time
from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.base import progress
from wyfiwyg_cli.base.diagnostics import Coded
from wyfiwyg_cli.base.errors import InfeasibleError, SolverError
from wyfiwyg_cli.optimiser import metrics, model
from wyfiwyg_cli.optimiser.plannable import precheck
from wyfiwyg_cli.optimiser.qp import QP, build_qp
from wyfiwyg_cli.optimiser.reach import beyond_gimbal, segment_bounds
from wyfiwyg_cli.optimiser.solver import PiqpSolver, Solution, Solver
from wyfiwyg_cli.optimiser.trajectory import Trajectory
from wyfiwyg_cli.shotfile.types import Shot

DEFAULT_TOLERANCE_M, DEFAULT_TOLERANCE_DEG = 0.5, 3.0  # what counts as a keyframe missed, unless asked otherwise

BOUND_TOLERANCE = 1e-3  # of each bound's range, on the forward-simulated states (CLI contract)
_NOT_LIMITS = ("dynamics", "rest and holds")


@dataclass
class PlanResult:
    shot: Shot
    trajectory: Trajectory
    summary: dict
    warnings: list[str] = field(default_factory=list)
    qp: QP | None = None
    solution: Solution | None = None
    notes: list[str] = field(default_factory=list)  # what loading a plan file did not check, and why


def trajectory_from_solution(qp: QP, sol: Solution, shot: Shot, times=None, simulate: bool = True) -> Trajectory:
    """The forward simulation of the solved inputs from the solved initial state (dynamics exact), or
    with `simulate=False` the solver's own states (what the envelope gradient differentiates)."""
    lay = qp.layout
    n = lay.stages
    u = sol.x[lay.n_states:].reshape(n, model.NU)
    veh = shot.vehicle
    if simulate:
        x = model.simulate(sol.x[: model.NX], u, qp.dt, veh.mass, veh.yaw_inertia)
    else:
        x = sol.x[: lay.n_states].reshape(n + 1, model.NX)
    times = shot.times if times is None else times
    return Trajectory(
        t=np.arange(n + 1) * qp.dt,
        position=x[:, model.R], velocity=x[:, model.V], body_heading_rad=x[:, model.PSI],
        body_yaw_rate=x[:, model.OMEGA], gimbal_yaw_rad=x[:, model.PSI_G], gimbal_pitch_rad=x[:, model.PHI_G],
        force=u[:, model.F], yaw_torque=u[:, model.M], gimbal_rates=u[:, [model.UG_PSI, model.UG_PHI]],
        mass=veh.mass, yaw_inertia=veh.yaw_inertia,
        keyframe_times=np.asarray(times, float), keyframe_names=[k.name for k in shot.keyframes],
    )


def stacked(traj: Trajectory) -> np.ndarray:
    x = np.column_stack([traj.position[:, 0], traj.position[:, 1], traj.position[:, 2], traj.body_heading_rad,
                         traj.velocity, traj.body_yaw_rate, traj.gimbal_yaw_rad, traj.gimbal_pitch_rad])
    u = np.column_stack([traj.force, traj.yaw_torque, traj.gimbal_rates])
    return np.concatenate([x.ravel(), u.ravel()])


def bound_excess(qp: QP, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Each constraint row's distance past its nearer bound as a fraction of the row's range (<= 0
    means within), and that range."""
    ax = qp.A @ stacked(traj)
    finite_range = np.where(np.isfinite(qp.u - qp.l), qp.u - qp.l, 0.0)
    mag = np.maximum.reduce([finite_range, np.where(np.isfinite(qp.u), np.abs(qp.u), 0),
                             np.where(np.isfinite(qp.l), np.abs(qp.l), 0), np.ones_like(qp.u)])
    return np.maximum(ax - qp.u, qp.l - ax) / mag, mag


def check_bounds(qp: QP, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Raise SolverError if the simulated trajectory breaks a bound by more than 1e-3 of its range.
    Returns each row's slack to its nearer bound as a fraction of the range (<= 0 means touching)."""
    over, mag = bound_excess(qp, traj)
    bad = over > BOUND_TOLERANCE
    if np.any(bad):
        worst = int(np.argmax(over))
        raise SolverError(
            f"the solved trajectory breaks the {qp.groups[qp.row_group[worst]]} bound by "
            f"{over[worst]:.2%} of its range at t = {qp.row_time[worst]:.2f} s (solver inaccuracy)"
        )
    return over, mag


def binding_limits(qp: QP, sol: Solution, over: np.ndarray, lo: float, hi: float,
                   among: tuple[str, ...] | None = None) -> list[str]:
    """The limits touched between times lo and hi (a stage either side), the most binding (the largest
    duals) first."""
    names = np.array(qp.groups)[qp.row_group]
    window = ((over > -BOUND_TOLERANCE) & (qp.u > qp.l) & ~np.isin(names, _NOT_LIMITS)
              & (qp.row_time >= lo - qp.dt) & (qp.row_time <= hi + qp.dt))
    if among is not None:
        window &= np.isin(names, among)
    if not np.any(window):
        return []
    score = np.bincount(qp.row_group[window], weights=np.abs(sol.y[window]) + 1e-12, minlength=len(qp.groups))
    return [qp.groups[i] for i in np.argsort(-score, kind="stable") if score[i] > 0]


def _limit_warnings(qp: QP, sol: Solution, traj: Trajectory, shot: Shot, errs, tol_m, tol_deg,
                    over: np.ndarray) -> list[str]:
    from wyfiwyg_cli.optimiser import keepout

    warnings = []
    touching = (over > -BOUND_TOLERANCE) & (qp.u > qp.l)
    times = shot.times
    missed = missed_mask(errs, tol_m, tol_deg)
    bounds = segment_bounds(shot) if missed.any() else []
    held = {k.index for k, _, _ in keepout.unreachable_keyframes(shot, tol_m)} if missed.any() else set()
    for k in shot.keyframes:
        if not missed[k.index]:
            continue
        pos_err = errs["position_m"][k.index]
        h_err = math.degrees(errs["heading_rad"][k.index])
        p_err = math.degrees(errs["pitch_rad"][k.index])
        lo = times[k.index - 1] if k.index > 0 else 0.0
        hi = times[k.index + 1] if k.index + 1 < len(times) else traj.duration
        pitch_only = p_err > tol_deg and not (pos_err > tol_m or h_err > tol_deg)
        binding = binding_limits(qp, sol, over, lo, hi + k.hold,
                                 ("gimbal pitch range", "gimbal pitch rate") if pitch_only else None)
        if binding:
            # An object kept out holds the path off where it is, and the vehicle's limits bind on the
            # way round it: the object is the cause (a wall the ceiling leaves no way over).
            binding.sort(key=lambda name: keepout.group_object(shot, name) is None)
            blocker = keepout.group_object(shot, binding[0])
            note = keepout.over_needs(shot, blocker) if blocker is not None else ""
            why = f"held back by the {binding[0]} limit" + (f": {note}" if note else "")
        else:
            why = "no limit is active: the smoothness weight outweighs it (raise its weight)"
        hint = "" if k.index in held else _time_hint(shot, k, bounds, tol_deg)  # (no timing reaches it)
        warnings.append(Coded(
            "keyframe-missed", f"{Missed(k.index, k.label, pos_err, h_err, p_err).words()} (tolerance {tol_m:g} m, "
            f"{tol_deg:g} deg): {why}{hint}", ("keyframes", k.index),
        ))
    for gi, name in enumerate(qp.groups):
        if name in _NOT_LIMITS:
            continue
        rows = (qp.row_group == gi) & touching
        if np.any(rows):
            spans = episodes(qp.row_time[rows], qp.dt)
            listed = ", ".join(f"{a:.2f}-{b:.2f}" for a, b in spans[:MAX_EPISODES])
            more = f" and {len(spans) - MAX_EPISODES} more times" if len(spans) > MAX_EPISODES else ""
            warnings.append(Coded("limit-touched", f"limit touched: {name} at t = {listed} s{more}"))
    return warnings


MAX_EPISODES = 6  # listed per limit in a warning


def _time_hint(shot: Shot, k, bounds: list[tuple[float, str]], tol_deg: float) -> str:
    """What time would reach a missed keyframe, without solving: the segments beside it at their
    stop-to-stop time (reach.py) where theirs is shorter, and the command that fits the timing."""
    if beyond_gimbal(shot, k, tol_deg):
        return ""  # no time reaches it
    times, holds, keyframes = shot.times, shot.holds, shot.keyframes
    longer = []
    for i in (k.index - 1, k.index):
        if 0 <= i < len(bounds):
            asked = times[i + 1] - times[i] - holds[i]
            if math.isfinite(bounds[i][0]) and bounds[i][0] > asked:
                # rounded up, so that the time quoted is as safe as the bound
                longer.append(f"{keyframes[i].name} -> {keyframes[i + 1].name} in "
                              f"{math.ceil(bounds[i][0] * 10) / 10:.1f} s (asked {asked:.1f} s)")
    fix = f"`wyfiwyg plan {shlex.quote(shot.file)} --fit-timing` plans at the nearest timing that does"
    if not longer:
        return f"; a longer time may reach it: {fix}"
    return f"; {' and '.join(longer)} would reach it: {fix}"


def episodes(times: np.ndarray, dt: float) -> list[tuple[float, float]]:
    """The separate stretches of time in `times` (stage times; a gap of more than one stage splits
    them): a limit held before a hold and again after it is two episodes, not one from start to end."""
    t = np.unique(times)
    breaks = np.flatnonzero(np.diff(t) > 1.5 * dt)
    return [(float(a), float(b)) for a, b in zip(np.r_[t[0], t[breaks + 1]], np.r_[t[breaks], t[-1]], strict=True)]


def _limits_in_force(shot: Shot) -> list[str]:
    lim, veh = shot.limits, shot.vehicle
    out = [f"limits.min_altitude {lim.min_altitude:g} m", f"limits.max_altitude {lim.max_altitude:g} m"]
    if lim.fence is not None:
        out.append(f"limits.fence ({len(lim.fence)} points)")
    if lim.max_distance is not None:
        out.append(f"limits.max_distance {lim.max_distance:g} m")
    out.append(f"vehicle thrust {veh.min_thrust:.3g}..{veh.max_thrust:.3g} N for a hover of {veh.mass * model.G:.3g} N")
    if shot.timing.start == "rest" or shot.timing.end == "rest":
        out.append(f"timing start {shot.timing.start}, end {shot.timing.end}")
    return out


@dataclass
class Solved:
    """One checked solve: the QP, its solution, the simulated trajectory and how long it took."""

    qp: QP
    solution: Solution
    trajectory: Trajectory
    slack: np.ndarray  # per constraint row, distance past the bound as a fraction of its range
    build_time: float
    solver: object  # kept for warm-started re-solves with the same sparsity
    fallbacks: int = 0  # consecutive solves of a search, up to this one, that OSQP's attempt did not make
    keep_out: object = None  # keepout.Clear: the rounds that kept the scene's objects out, when it has any

    @property
    def elapsed(self) -> float:
        """Assembly, setup and solve, with the keep-out rounds before the last."""
        earlier = self.keep_out.time if self.keep_out is not None else 0.0
        return earlier + self.build_time + self.solution.setup_time + self.solution.solve_time


def solve_checked(shot: Shot, times=None, stages: int | None = None, backend: str = "auto",
                  previous: Solved | None = None) -> Solved:
    """Assemble, solve and verify; with keep-out objects in the scene, in rounds (wyfiwyg_cli.optimiser.keepout),
    and with a terrain model, in rounds that keep the ground clearance (wyfiwyg_cli.optimiser.ground)."""
    t0 = time.perf_counter()
    qp = build_qp(shot, times, stages)
    build_time = time.perf_counter() - t0
    times = shot.times if times is None else times
    if shot.terrain is None:
        return _solve_scene(shot, qp, times, backend, previous, build_time)
    from wyfiwyg_cli.optimiser import ground

    # Where the floors bind (the reference path is under one, or a round came below the clearance), an
    # inequality has a dual at OSQP's probe: its attempt would only cost its setup (a fifth of a 180 s
    # plan over ridges). PIQP solves those rounds from the start, as it does keep-out rounds.
    resting = backend == "auto" and ground.floors_bind(qp)

    def solve(q, last):
        return _solve_scene(shot, q, times, "piqp" if resting or (backend == "auto" and last) else backend,
                            last or previous, build_time)

    with progress.span(ground.ROUNDS_TASK):
        return ground.solve_above(shot, qp, solve)


def _solve_scene(shot: Shot, qp: QP, times, backend: str, previous: Solved | None, build_time: float) -> Solved:
    """One solve of `qp`, in rounds that keep the scene's objects out where it has any."""
    from wyfiwyg_cli.shotfile import scene

    every = scene.keep_out(shot.scene)
    if not every:
        return solve_qp(qp, shot, times, backend, previous, build_time=build_time)
    from wyfiwyg_cli.optimiser import keepout

    same_grid = previous is not None and previous.qp.layout.stages == qp.layout.stages
    objects = keepout.reachable(shot, every, times, previous if same_grid else None)

    # Keep-out rows that hold the plan off an object take OSQP hundreds or thousands of iterations,
    # warm-started or not, and leave its polish failing (as a fence the plan leans on does); PIQP
    # solves them in 15-20.
    rounds_backend = "piqp" if backend == "auto" else backend

    def solve(q, last, warm):
        if q is qp:
            return solve_qp(q, shot, times, backend, last, warm, build_time)
        return solve_qp(q, shot, times, rounds_backend, last, warm)

    while True:
        if objects:
            with progress.span(keepout.ROUNDS_TASK):
                solved = keepout.solve_clear(shot, objects, qp, solve, previous)
        else:  # every object too far to reach
            solved = solve_qp(qp, shot, times, backend, previous, build_time=build_time)
        # A plan that strayed from its keyframes towards objects left out: again, with them.
        kept = {id(o) for o in objects}
        strayed = keepout.near_path(solved.trajectory, [o for o in every if id(o) not in kept])
        if not strayed:
            return solved
        objects = objects + strayed


def solve_qp(qp: QP, shot: Shot, times, backend: str = "auto", previous: Solved | None = None,
             warm: Solution | None = None, build_time: float = 0.0) -> Solved:
    """Solve an assembled QP and verify. With "auto", OSQP first (updated in place and warm-started from
    `previous`, or from `warm`, when the sparsity pattern is unchanged), PIQP when OSQP does not converge
    within its iteration cap or its solution fails the bound check. In a search, after n fallbacks in a
    row OSQP is tried again only when n is a power of two: where a limit binds for long, every attempt
    fails (time optimisation of uneven_city at 7 m/s: 33 of 33), and the attempts cost a third of the
    search."""
    fallbacks = previous.fallbacks if previous is not None else 0
    if backend == "osqp" or (backend == "auto" and fallbacks & (fallbacks - 1) == 0):
        try:
            solver = previous.solver if previous is not None else None
            if warm is None and previous is not None:
                warm = previous.solution
            if isinstance(solver, Solver) and solver.can_update(qp):
                solver.update(qp)
                solver.setup_time = 0.0
            else:
                solver = Solver(qp)
            sol = solver.solve(warm, refine=backend == "osqp")
            if backend == "osqp" or sol.raw.get("trusted"):
                traj = trajectory_from_solution(qp, sol, shot, times)
                slack, _ = check_bounds(qp, traj)
                return Solved(qp, sol, traj, slack, build_time, solver)
        except InfeasibleError:
            if backend == "osqp":
                raise
        except SolverError:
            if backend == "osqp":
                raise
    try:
        solver = previous.solver if previous is not None else None
        if isinstance(solver, PiqpSolver) and solver.can_update(qp):
            solver.update(qp)  # (keep-out rounds: the same rows with new planes)
        else:
            solver = PiqpSolver(qp)
        sol = solver.solve()
    except SolverError:
        # Badly conditioned problems (keyframes far out of reach in little time) can exhaust PIQP's
        # iterations where OSQP, run to eps 1e-6 without an iteration cap that matters, converges.
        solver = Solver(qp)
        sol = solver.solve(refine=True)
    traj = trajectory_from_solution(qp, sol, shot, times)
    slack, _ = check_bounds(qp, traj)
    return Solved(qp, sol, traj, slack, build_time, solver, fallbacks + 1)


def plan_shot(shot: Shot, tolerance_m: float = DEFAULT_TOLERANCE_M, tolerance_deg: float = DEFAULT_TOLERANCE_DEG,
              backend: str = "auto") -> PlanResult:
    from wyfiwyg_cli.optimiser import ground, keepout

    precheck(shot)
    try:
        solved = solve_checked(shot, backend=backend)
    except InfeasibleError as exc:
        raise InfeasibleError(f"{shot.file}: {exc.message}; the limits in force: {', '.join(_limits_in_force(shot))}") \
            from None
    qp, sol, traj = solved.qp, solved.solution, solved.trajectory
    errs = metrics.keyframe_errors(traj, shot)
    warnings = shot.warnings + keepout.keyframe_warnings(shot, errs)
    warnings += _limit_warnings(qp, sol, traj, shot, errs, tolerance_m, tolerance_deg, solved.slack)
    warnings += keepout.crossing_warnings(traj, shot)
    if sol.status != "solved":
        warnings.append(Coded("solver-status", f"the solver reported '{sol.status}'"))
    summary = {
        "name": shot.name,
        "file": shot.file,
        "duration_s": traj.duration,
        "dt_s": qp.dt,
        "stages": qp.layout.stages,
        "keyframe_times_s": [float(t) for t in shot.times],
        "keyframe_tolerance_m": tolerance_m,
        "keyframe_tolerance_deg": tolerance_deg,
        **metrics.summary_figures(traj, shot),
        **keepout.summary_figures(traj, shot),
        **ground.summary_figures(traj, shot),
        "solve_time_s": solved.elapsed,
        "solver": {"name": solved.solver.name, "status": sol.status, "iterations": sol.iterations},
        "objective": sol.objective,
        "warnings": warnings,
    }
    return PlanResult(shot=shot, trajectory=traj, summary=summary, warnings=warnings, qp=qp, solution=sol)


@dataclass(frozen=True)
class Missed:
    """A keyframe the plan misses beyond its tolerance, and by how much."""

    index: int
    label: str  # keyframes[i] (name)
    position_m: float
    heading_deg: float
    pitch_deg: float

    def words(self) -> str:
        return (f"{self.label} missed by {self.position_m:.2f} m, heading {self.heading_deg:.1f} deg, "
                f"pitch {self.pitch_deg:.1f} deg")


def keyframe_tolerance(summary: dict) -> tuple[float, float]:
    """The tolerance a plan was made with (m, deg): its summary's, or the defaults for a plan file
    written before plans recorded it."""
    return (float(summary.get("keyframe_tolerance_m", DEFAULT_TOLERANCE_M)),
            float(summary.get("keyframe_tolerance_deg", DEFAULT_TOLERANCE_DEG)))


def missed_keyframes(result: PlanResult, tolerance_m: float | None = None,
                     tolerance_deg: float | None = None) -> list[Missed]:
    """The keyframes `result` misses beyond a tolerance, by default the one the plan was made with
    (the one its warnings and `plan --strict` judged it by)."""
    own_m, own_deg = keyframe_tolerance(result.summary)
    tol_m = own_m if tolerance_m is None else tolerance_m
    tol_deg = own_deg if tolerance_deg is None else tolerance_deg
    errs = metrics.keyframe_errors(result.trajectory, result.shot)
    missed = missed_mask(errs, tol_m, tol_deg)
    return [Missed(k.index, k.label, float(errs["position_m"][k.index]), math.degrees(errs["heading_rad"][k.index]),
                   math.degrees(errs["pitch_rad"][k.index]))
            for k in result.shot.keyframes if missed[k.index]]


def missed_mask(errs: dict, tol_m: float, tol_deg: float) -> np.ndarray:
    """Per keyframe: farther than the tolerance in position, heading or pitch."""
    tol = math.radians(tol_deg)
    return (errs["position_m"] > tol_m) | (errs["heading_rad"] > tol) | (errs["pitch_rad"] > tol)
