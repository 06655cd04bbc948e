"""Keep-out volumes in the optimiser: sequential convex rounds of separating half-planes.

Keeping a clearance from an object is not a convex constraint, so each round linearises it at the
last plan. For every stage near an object, at the stage's start and middle, the plane that supports
the object at its point nearest the plan (scene.nearest) gives one row

    n . p(tau) >= n . q + clearance + MARGIN,   p(tau) = r_i + v_i tau + (F_i / m + g) tau^2 / 2,

exact on the ZOH solution and linear in the stage's state and input. The plane holds no part of the
object (it is convex), so a plan meeting the rows keeps the clearance at those times; planes taken
again at the new plan let it slide along the object to where it costs least. A few rounds, each
warm-started from the last, and re-using the solver's factorisation while the near stages stay the
same (rows keep their place and sparsity; only their numbers change).

Where the plan runs through an object the nearest faces can flip from sample to sample (in at the
front, out at the back), and between two objects their planes can push opposite ways: such a
stretch leaves all its objects by one plane (over, under, beside, or along a box's side), the one
that moves it least within the altitude limits (over or under only with room for MARGIN inside
them). The first round linearises at the plan without
keep-out (the answer when it keeps every clearance) or, in time optimisation, starts from the
previous solve's rows. Rounds end when the plan keeps every clearance and planes taken again would
gain little (SETTLED). A round whose rows no plan can meet is retried asking part of the way, then
with one plane per stretch; a plan that still cannot keep an object's clearance is an input error
naming it (exit 2).

The check is the continuous trajectory at SAMPLES times the stage rate.

Only the objects a plan can reach take part (reachable: farther from two keyframes than the vehicle
flies between them), and a plan that strays to another, missing its keyframes, is made again with it
(near_path): a scene of thousands of objects far from the path costs nothing.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from wyfiwyg_cli.base import progress
from wyfiwyg_cli.base.diagnostics import Coded
from wyfiwyg_cli.base.errors import InfeasibleError, InputError, SolverError
from wyfiwyg_cli.optimiser import model
from wyfiwyg_cli.shotfile import scene
from wyfiwyg_cli.shotfile.types import SceneObject, Shot

SAMPLES = 10  # per stage, where the plan is checked (the measure of the shot format)
MARGIN = 0.01  # m beyond the clearance each row asks for, so that the path between rows keeps it
TOLERANCE = 0.02  # m a sample may come inside the clearance before a round adds rows at its time
BAND = 3.0  # m beyond the clearance within which a stage gets rows
MAX_ROUNDS = 8
SETTLED = 0.02  # of the cost: a plan that planes taken again would improve by less is the last
PARTIAL = 0.3  # of the way a round asks for again when the full rows leave no plan
FACING = 0.5  # a box side whose normal is within 60 deg of a stretch's direction of travel faces it
STRAY = 10.0  # m a plan is taken to pass from its keyframes, in judging which objects it can reach
CHUNK = 50  # stages per box around the path, in judging which objects it comes near


@dataclass
class Slots:
    """Where rows go: per row, the stage, the time in it and the object (stable across rounds)."""

    stage: np.ndarray
    tau: np.ndarray
    obj: np.ndarray

    def keys(self) -> set:
        return set(zip(self.stage.tolist(), np.round(self.tau, 9).tolist(), self.obj.tolist(), strict=True))

    @classmethod
    def of(cls, keys) -> Slots:
        k = sorted(keys)
        return cls(*(np.array([x[c] for x in k], dtype=float if c == 1 else int).reshape(-1) for c in range(3)))


@dataclass
class Clear:
    """The keep-out outcome of a solve (Solved.keep_out)."""

    rounds: int
    slots: Slots
    time: float  # s spent in rounds before the last solve (their builds and solves)
    planes: tuple = ()  # (normals, offsets) of its rows
    objects: tuple = ()  # the objects its slots' indices refer to (those near enough to the plan)


def sample_times(traj) -> np.ndarray:
    """SAMPLES times per stage, both ends included."""
    return np.arange(traj.stages * SAMPLES + 1) * (traj.dt / SAMPLES)


@dataclass
class _Sampled:
    """A plan sampled finely, with each sample's distance beyond each object's clearance."""

    traj: object
    t: np.ndarray
    position: np.ndarray
    margin: np.ndarray  # (M, K)

    @classmethod
    def of(cls, traj, objects) -> _Sampled:
        t = sample_times(traj)
        p = traj.at_time(t).position
        return cls(traj, t, p, scene.signed_distance(p, objects))


def _slots_near(seen: _Sampled, objects, dt, n, earlier: Slots | None) -> Slots:
    """Rows at each stage's start and middle (and the end) for stages near an object, plus rows at
    the worst sample of each stage that came inside a clearance; with those of earlier rounds."""
    m = seen.margin
    keys = earlier.keys() if earlier is not None else set()
    per_stage = m[:-1].reshape(n, SAMPLES, len(objects))
    near = np.argwhere(per_stage.min(axis=1) < BAND)
    for i, j in near.tolist():
        keys.add((i, 0.0, j))
        keys.add((i, round(dt / 2, 9), j))
    if np.any(m[-1] < BAND):
        for j in np.flatnonzero(m[-1] < BAND).tolist():
            keys.add((n - 1, round(dt, 9), j))
    worst = per_stage.argmin(axis=1)
    for i, j in np.argwhere(per_stage.min(axis=1) < -TOLERANCE).tolist():
        keys.add((i, round(worst[i, j] * dt / SAMPLES, 9), j))
    return Slots.of(keys)


def _directions(objects, run: np.ndarray, shot: Shot) -> np.ndarray:
    """Unit normals of the planes by which a stretch of path through `objects` may leave them all on
    one side: over, under (unless the altitude limits forbid it for one of them), beside (across the
    stretch's direction of travel, either way) and a box's own sides."""
    lo = min(scene.vertical_range(o, o.clearance)[0] for o in objects)
    hi = max(scene.vertical_range(o, o.clearance)[1] for o in objects)
    out = []
    # Over or under only with room for the rows' MARGIN inside the altitude band: a plane that asks
    # for more than the band allows leaves no plan (the ground under an object whose grown bottom
    # touches min_altitude, a ceiling within a centimetre of a wall's grown top).
    if hi + MARGIN <= shot.limits.max_altitude:
        out.append([0.0, 0.0, 1.0])
    if lo - MARGIN >= shot.limits.min_altitude:
        out.append([0.0, 0.0, -1.0])
    chord = run[-1, :2] - run[0, :2]
    length = np.linalg.norm(chord)
    if length > 1e-9:
        side = np.array([-chord[1], chord[0]]) / length
        out += [[*side, 0.0], [*(-side), 0.0]]
    for o in objects:
        if o.kind == "box":
            axes = scene._axes(o)
            # Not the faces it comes in by or goes out by: those would need it ahead of (or behind)
            # where the plan just before (or after) is held.
            out += [[*a, 0.0] for a in (axes[0], -axes[0], axes[1], -axes[1])
                    if length <= 1e-9 or abs(a @ chord) < FACING * length]
    return np.array(out).reshape(-1, 3)


def _stretches(seen: _Sampled, objects, clear: np.ndarray, every: bool = False):
    """Stretches of the sampled plan inside a clearance that nearest-point planes may not lead out
    (all of them with `every`): inside an object (whose nearest faces flip, in at the front and out at
    the back), or inside two clearances whose planes push opposite ways. Yields each one's samples
    and its objects' indices."""
    m = seen.margin
    # With `every`, also the samples short of the rows' MARGIN: a plan squeezed between an object's
    # grown top and a ceiling less than MARGIN above it leaves by another plane (_directions), as a
    # whole, not by rows over the top that the ceiling leaves no room for.
    inside = m < (MARGIN if every else 0.0)
    edges = np.flatnonzero(np.diff(np.r_[0, inside.any(axis=1).astype(int), 0]))
    if every and len(edges) > 2:
        # Stretches less than a second apart leave by one plane together: planes of neighbouring
        # objects that push opposite ways within a second can leave no plan.
        gap = (edges[2::2] - edges[1:-1:2]) * (seen.t[1] - seen.t[0]) < 1.0
        keep = np.ones(len(edges), bool)
        keep[1:-1:2] = keep[2::2] = ~gap
        edges = edges[keep]
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        deep = every or np.any(m[a:b] + clear < 0)
        if not deep and np.any(inside[a:b].sum(axis=1) >= 2):
            both = inside[a:b].sum(axis=1) >= 2
            normals = scene.nearest(seen.position[a:b][both], objects).normal  # (S, K, 3)
            pushed = np.where(inside[a:b][both][..., None], normals, 0.0).sum(axis=1)
            # Opposite pushes cancel: their sum is shorter than the longest of them.
            deep = np.any(np.linalg.norm(pushed, axis=1) < 1 - 1e-9)
        if deep:
            # With the objects beside it, so that it does not leave one for another's clearance.
            yield slice(a, b), np.flatnonzero((m[a:b] < BAND).any(axis=0))


def _planes(seen: _Sampled, objects, slots: Slots, shot: Shot,
            every: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per slot: the normal, the plane's offset (n . x >= offset keeps the clearance) and the slot's
    current n . p - offset (negative: short of the clearance). With `every`, each stretch inside a
    clearance leaves by one plane, not only those that need it."""
    when = slots.stage * seen.traj.dt + slots.tau
    p = seen.traj.at_time(when).position
    near = scene.nearest(p, objects)
    k = np.arange(len(p))
    normal = near.normal[k, slots.obj]
    base = np.einsum("si,si->s", normal, near.point[k, slots.obj])
    clear = scene.clearances(objects)
    for run, objs in _stretches(seen, objects, clear, every):
        # One normal for the whole stretch and its objects: the one that needs the least push.
        pos = seen.position[run]
        normals = _directions([objects[j] for j in objs], pos, shot)
        if len(normals) == 0:
            continue
        support = np.array([[scene.support(objects[j], nv) for j in objs] for nv in normals])
        # (normals, samples, objects): how far each plane would move each sample of the stretch
        push = (support + clear[objs])[:, None, :] - (pos @ normals.T).T[:, :, None]
        best = int(np.argmin(push.max(axis=(1, 2))))
        t0, t1 = seen.t[run][[0, -1]]
        for col, j in enumerate(objs):
            rows = (slots.obj == j) & (when >= t0 - 1e-9) & (when <= t1 + 1e-9)
            normal[rows], base[rows] = normals[best], support[best, col]
    offset = base + clear[slots.obj] + MARGIN
    return normal, offset, np.einsum("si,si->s", normal, p) - offset


def _rows(qp, slots: Slots, normal: np.ndarray, mass: float):
    """The rows n . (r_i + v_i tau + F_i tau^2 / (2 m)), all nine entries stored (zeros too) so that
    the sparsity pattern depends on the slots only."""
    import scipy.sparse as sp  # here: the memory estimate of `validate` uses this module, not its rows

    lay = qp.layout
    s = len(slots.stage)
    cols = np.concatenate([lay.x(slots.stage[:, None], np.arange(3)), lay.x(slots.stage[:, None], 4 + np.arange(3)),
                           lay.u(slots.stage[:, None], np.arange(3))], axis=1)
    tau = slots.tau[:, None]
    vals = np.concatenate([normal, normal * tau, normal * tau**2 / (2 * mass)], axis=1)
    return sp.csr_matrix((vals.ravel(), (np.repeat(np.arange(s), 9), cols.ravel())), shape=(s, lay.n_vars))


def with_rows(base, slots: Slots, normal, offset, objects, mass):
    """The QP with keep-out rows appended (a group per object, named in limit warnings)."""
    import scipy.sparse as sp

    lower = offset - normal @ model.GRAVITY * slots.tau**2 / 2
    groups = list(base.groups)
    group_of = []
    for o in objects:
        name = f"keep-out '{o.name}'"
        if name not in groups:
            groups.append(name)
        group_of.append(groups.index(name))
    return replace(
        base, A=sp.vstack([base.A, _rows(base, slots, normal, mass)], format="csc"),
        l=np.concatenate([base.l, lower]), u=np.concatenate([base.u, np.full(len(lower), np.inf)]),
        row_group=np.concatenate([base.row_group, np.array(group_of, int)[slots.obj]]),
        row_time=np.concatenate([base.row_time, slots.stage * base.dt]), groups=groups)


def _warm(last, n_base: int, n_rows: int):
    """The last solution as a warm start: its keep-out rows' duals when they are the same rows, none
    for new ones; only its plan when its other rows differ (a hold over one more stage)."""
    sol = last.solution
    rows = len(last.keep_out.slots.stage) if last.keep_out is not None else 0
    if len(sol.y) - rows != n_base:
        return replace(sol, y=np.zeros(0))
    if rows == n_rows:
        return sol
    return replace(sol, y=np.concatenate([sol.y[:n_base], np.zeros(n_rows)]))


ROUNDS_TASK = "keep-out rounds"  # what the progress line says (the planner ends it)


def solve_clear(shot: Shot, objects: list[SceneObject], base, solve, previous=None):
    """Rounds of `solve(qp, last_solved, warm_solution)` on the QP `base` with keep-out rows until the
    plan keeps every clearance and has settled. They start from the plan without keep-out rows,
    which is the answer when it keeps every clearance already, or, given `previous` (a Solved of the
    same stages: time optimisation) that needed rows, from its rows as they were: near its times the
    plan is then the same convex problem's, a smooth function of the times (what the envelope gradient
    and finite differences differentiate), as long as it keeps the clearances and has settled."""
    t0 = time.perf_counter()
    n, dt = base.layout.stages, base.dt
    n_base = len(base.l)
    mass = shot.vehicle.mass
    same_grid = previous is not None and previous.qp.layout.stages == n
    reuse = same_grid and previous.keep_out is not None and previous.keep_out.rounds > 0
    if reuse:
        last = previous
    else:
        last = solve(base, previous if same_grid else None, None)
        last.keep_out = Clear(0, Slots.of(()), 0.0, objects=tuple(objects))
    seen = _Sampled.of(last.trajectory, objects)
    if not reuse and seen.margin.min() >= 0:
        return last
    earlier = last.keep_out.slots

    def attempt(slots, normal, offset):
        qp = with_rows(base, slots, normal, offset, objects, mass)
        return solve(qp, last, _warm(last, n_base, len(slots.stage)))

    for rounds in range(1, MAX_ROUNDS + 1):
        progress.report(ROUNDS_TASK, rounds, MAX_ROUNDS)
        round_start = time.perf_counter()
        slots = _slots_near(seen, objects, dt, n, earlier)
        solved = None
        # Rows no plan meets (planes that hold one stage back and the next over the top, in a shot too
        # short for both): then part of the way (the last plan meets n . p >= offset + now), then with
        # one plane for each stretch, then part of that way.
        tries = [(False, 1.0), (False, PARTIAL), (True, 1.0), (True, PARTIAL)]
        if reuse and rounds == 1:
            slots, tries = earlier, [None, *tries]
        for how in tries:
            if how is None:
                normal, offset = previous.keep_out.planes
            else:
                normal, offset, now = _planes(seen, objects, slots, shot, how[0])
                offset = np.where(now < 0, offset + (1 - how[1]) * now, offset)  # (now < 0: less far)
            try:
                solved = attempt(slots, normal, offset)
                break
            except (InfeasibleError, SolverError):
                if how is None:
                    slots = _slots_near(seen, objects, dt, n, earlier)
        if solved is None:
            raise _blocked(shot, objects, seen)
        solved.keep_out = Clear(rounds, slots, round_start - t0, (normal, offset), tuple(objects))
        seen, earlier, last = _Sampled.of(solved.trajectory, objects), slots, solved
        if seen.margin.min() >= -TOLERANCE and _settled(seen, objects, slots, shot, solved):
            break
    if seen.margin.min() < -TOLERANCE:
        raise _blocked(shot, objects, seen)
    return last


def _speed(vehicle) -> float:
    """The fastest the vehicle flies within its limits, m/s (the horizontal 16-gon's corners at its limit)."""
    return math.hypot(vehicle.max_horizontal_speed, max(vehicle.max_ascent_speed, vehicle.max_descent_speed))


def _reach(objects) -> np.ndarray:
    """(K, 2, 3) the boxes within which a plan is near each object (grown by its clearance and BAND)."""
    grow = scene.clearances(objects) + BAND
    return scene.bounds(objects) + np.array([-1.0, 1.0])[None, :, None] * grow[:, None, None]


def reachable(shot: Shot, objects: list[SceneObject], times=None, previous=None) -> list[SceneObject]:
    """The objects a plan of the shot (at keyframe times `times`) can come near, in their order; after
    those of `previous` (a search's earlier solve, whose rows refer to them). Between keyframes t
    apart a vehicle no faster than its limits stays within the ellipsoid of foci those keyframes (give
    or take STRAY) and string its speed times t: an object whose box is farther from the two than that
    costs nothing, no sample and no row. A plan that strays farther, missing its keyframes, is
    checked after its solve (near_path)."""
    earlier = list(previous.keep_out.objects) if previous is not None and previous.keep_out is not None else []
    seen = {id(e) for e in earlier}
    rest = [o for o in objects if id(o) not in seen]
    if not rest:
        return earlier
    times = shot.times if times is None else np.asarray(times, float)
    points = np.array([k.position for k in shot.keyframes], dtype=float)
    # (The start and the end, rest to rest: the first keyframe at 0, the last held to the end.)
    ends = np.concatenate([[0.0], times, [max(shot.duration, times[-1] + shot.keyframes[-1].hold)]])
    points = np.vstack([points[:1], points, points[-1:]])
    gap = scene.box_gaps(points, points, _reach(rest))  # (anchors, K)
    string = _speed(shot.vehicle) * np.diff(ends) + 2 * STRAY
    near = np.any(gap[:-1] + gap[1:] <= string[:, None], axis=0)
    return earlier + [o for o, n in zip(rest, near, strict=True) if n]


def load(shot: Shot, stages: int) -> tuple[int, int]:
    """What the scene adds to a plan on `stages` stages, before it is made: the objects it can reach
    (each sampled at every stage), and the stages near one, object by object (where rows go), taken
    along the straight legs between the keyframes (give or take STRAY)."""
    objects = reachable(shot, scene.keep_out(shot.scene))
    if not objects:
        return 0, 0
    t = np.linspace(0.0, shot.duration, stages + 1)
    points = np.array([k.position for k in shot.keyframes], dtype=float)
    at = np.column_stack([np.interp(t, shot.times, points[:, i]) for i in range(3)])
    starts = np.arange(0, stages, CHUNK)
    lo, hi = np.minimum.reduceat(at, starts, axis=0) - STRAY, np.maximum.reduceat(at, starts, axis=0) + STRAY
    near = scene.box_gaps(lo, hi, _reach(objects)) <= 0.0  # (chunks, K)
    return len(objects), int(np.diff(np.r_[starts, stages]) @ near.sum(axis=1))


def near_path(traj, objects: list[SceneObject]) -> list[SceneObject]:
    """Those of `objects` that the trajectory may come near (within BAND of the clearance): boxes round
    every CHUNK stages of its positions, grown by the way it goes within a stage (no faster than its
    fastest sample, the velocity being linear in each), against each object's."""
    if not objects:
        return []
    lo, hi = _chunks(traj)
    near = np.any(scene.box_gaps(lo, hi, _reach(objects)) <= 0.0, axis=0)
    return [o for o, n in zip(objects, near, strict=True) if n]


def _chunks(traj) -> tuple[np.ndarray, np.ndarray]:
    """(C, 3) lowest and highest corners of boxes holding the trajectory, CHUNK stages each."""
    p = traj.position
    starts = np.arange(0, max(len(p) - 1, 1), CHUNK)
    lo = np.minimum.reduceat(p, starts, axis=0)
    hi = np.maximum.reduceat(p, starts, axis=0)
    # each box also holds the stage that leaves it (to the next box's first position)
    after = p[np.minimum(starts + CHUNK, len(p) - 1)]
    step = float(np.linalg.norm(traj.velocity, axis=1).max()) * traj.dt
    return np.minimum(lo, after) - step, np.maximum(hi, after) + step


def _settled(seen: _Sampled, objects, slots: Slots, shot: Shot, solved) -> bool:
    """Whether planes taken again at the new plan would gain little: each row's dual (cost per metre)
    times the room its new plane gives (how much nearer the object it would let the plan), summed,
    at most SETTLED of the cost. (On reveal's wall the estimate was 2706 after the first round, which
    then gained 1555 of its 2597.)"""
    _, _, room = _planes(seen, objects, slots, shot)
    duals = solved.solution.y[len(solved.qp.l) - len(slots.stage):]
    return float(np.abs(duals) @ np.maximum(room, 0.0)) <= SETTLED * abs(solved.solution.objective)


def _blocked(shot: Shot, objects, seen: _Sampled) -> InputError:
    t, m = seen.t, seen.margin
    i, j = np.unravel_index(int(np.argmin(m)), m.shape)
    o = objects[j]
    d = o.clearance + m[i, j]
    where = f"{-d:.2f} m inside it" if d < 0 else f"{d:.2f} m from it"
    over = over_needs(shot, o)
    # (plan_shot adds the file and the limits in force)
    return InfeasibleError(
        f"scene[{shot.scene.index(o)}] ({o.name}): no trajectory within the limits keeps the {o.clearance:g} m "
        f"clearance of scene {o.kind} '{o.name}' (the nearest plan found passes {where} at t = {t[i]:.2f} s"
        f"{'; ' + over if over else ''}): the only route passes through it; move the keyframes, lower its "
        "clearance, widen the limits, or give it keep_out: false")


def over_needs(shot: Shot, obj: SceneObject) -> str:
    """Why no plan passes over `obj` (its grown top and the rows' MARGIN above limits.max_altitude),
    and the ceiling that would let it; "" when one may."""
    top = scene.vertical_range(obj, obj.clearance)[1] + MARGIN
    if top <= shot.limits.max_altitude:
        return ""
    needed = math.ceil(top * 100 - 1e-6) / 100  # to the centimetre, up
    return (f"passing over scene {obj.kind} '{obj.name}' needs limits.max_altitude {needed:g} m, {MARGIN * 100:g} cm "
            f"above its top and its {obj.clearance:g} m clearance, not {shot.limits.max_altitude:g} m")


def group_object(shot: Shot, group: str) -> SceneObject | None:
    """The keep-out object whose rows form the QP's row group `group` (with_rows), or None."""
    return next((o for o in scene.keep_out(shot.scene) if group == f"keep-out '{o.name}'"), None)


# --------------------------------------------------------------------------------------------------
# What a plan shows of its scene (summary, warnings, previews)


def closest(traj, objects: list[SceneObject]) -> tuple[scene.Approach, float] | None:
    """The closest approach of the trajectory sampled finely, and its time; None without objects.
    Measured on the objects that may be it: those whose box comes no farther from the boxes round the
    path (_chunks) than some object is from one of its positions."""
    if not objects:
        return None
    lo, hi = _chunks(traj)
    clear = scene.clearances(objects)
    gap = scene.box_gaps(lo, hi, scene.bounds(objects))
    least = np.where(gap > 0, gap - clear, -np.inf).min(axis=0)  # (a path inside an object: any depth)
    most = (scene.signed_distance(traj.position[::CHUNK], objects, grown=False) - clear).min(axis=0)
    objects = [o for o, m in zip(objects, least <= most.min(), strict=True) if m]
    t = sample_times(traj)
    near = scene.closest_approach(traj.at_time(t).position, objects, legs=False)
    return near, float(t[near.index])


def summary_figures(traj, shot: Shot) -> dict:
    """`min_clearance_m` and `clearance_object` (null without keep-out objects)."""
    found = closest(traj, scene.keep_out(shot.scene))
    if found is None:
        return {"min_clearance_m": None, "clearance_object": None}
    return {"min_clearance_m": found[0].distance, "clearance_object": found[0].object.name}


def _inside_clearances(shot: Shot, deeper: float = 1e-9) -> list[tuple]:
    """(keyframe, object, its distance from the object) for each keyframe more than `deeper` m inside
    an object's clearance (the object whose clearance it is deepest inside)."""
    objects = scene.keep_out(shot.scene)
    if not objects:
        return []
    d = scene.signed_distance(np.array([k.position for k in shot.keyframes]), objects, grown=False)
    out = []
    for k in shot.keyframes:
        j = int(np.argmin(d[k.index] - scene.clearances(objects)))
        if d[k.index, j] < objects[j].clearance - deeper:
            out.append((k, objects[j], float(d[k.index, j])))
    return out


def keyframe_warnings(shot: Shot, errors: dict) -> list[str]:
    """Keyframes inside an object's clearance, which the plan keeps out of (so it misses them)."""
    return [Coded("keyframe-in-clearance", f"{k.label} is {d:.2f} m from scene {o.kind} '{o.name}', inside its "
                  f"{o.clearance:g} m clearance: the plan keeps the clearance and passes "
                  f"{errors['position_m'][k.index]:.2f} m from the keyframe", ("keyframes", k.index))
            for k, o, d in _inside_clearances(shot)]


def unreachable_keyframes(shot: Shot, tolerance_m: float) -> list[tuple]:
    """The keyframes that no timing reaches within `tolerance_m`: deeper inside an object's clearance
    than that and the keep-out measure (scene.CLEARANCE_TOLERANCE_M) together, since every plan keeps
    the clearance. (keyframe, object, distance) as _inside_clearances."""
    return _inside_clearances(shot, tolerance_m + scene.CLEARANCE_TOLERANCE_M)


def crossing_warnings(traj, shot: Shot) -> list[str]:
    """Objects the path passes through that are not kept out: a version 1 file's (with how to opt
    in) and those with keep_out: false."""
    solids = [o for o in shot.scene if o.solid and not o.keep_out]
    if not solids:
        return []
    t = sample_times(traj)
    inside = scene.signed_distance(traj.at_time(t).position, solids, grown=False) < 0
    out, index = [], {id(o): i for i, o in enumerate(shot.scene)}
    for j, o in enumerate(solids):
        if np.any(inside[:, j]):
            why = "keep_out: false" if shot.version >= 2 else (
                "version 1 scenes are for previews only: with `version: 2` the plan keeps "
                f"{shot.limits.clearance:g} m clear of every box and cylinder (docs/shot-format.md)")
            out.append(Coded("object-crossed", f"the path passes through scene {o.kind} '{o.name}' between t = "
                             f"{t[inside[:, j]].min():.2f} and {t[inside[:, j]].max():.2f} s ({why})",
                             ("scene", index[id(o)])))
    return out
