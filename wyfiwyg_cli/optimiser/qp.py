"""Sparse QP assembly: variable layout, the costs E^k, E^o, E^d, dynamics and limits.

    minimise  1/2 X' P X + q' X + const    subject to  l <= A X <= u

X stacks the states x_0..x_N (model.NX each) and then the inputs u_0..u_{N-1} (model.NU each). Every
block is built from index arrays in one vectorised step; the only Python loops run over keyframes
and constraint kinds, never over stages.

Costs (SI, so the same weights mean the same plan at any dt):
- E^k: squared metres between each keyframe and the position at the keyframe's *exact* time on the
  ZOH solution (a linear function of the stage's r, v, F), so the cost moves smoothly with the time.
- E^o: squared radians of camera heading (body + gimbal yaw) and gimbal pitch, likewise exact in time.
- E^d: time integral of squared jerk. For ZOH forces the jerk of the trajectory is (F[i+1]-F[i])/(m dt)
  (penalising the literal third difference of sampled positions cannot see forces alternating from
  stage to stage and leaves the QP nearly singular). The camera angles' jerk is penalised on each
  axis that moves them: the body's yaw (M[i+1]-M[i])/(I dt), and the gimbal's yaw and pitch as the
  second difference of their rates / dt^2, so the camera never gets smoothness from two axes
  jerking against each other.
- A small regulariser keeps the gimbal yaw near centre, which makes the body/gimbal split definite
  (E^o only sees their sum), orders of magnitude below the main terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import CubicSpline, PchipInterpolator

from wyfiwyg_cli.optimiser import model
from wyfiwyg_cli.optimiser.budget import stage_count
from wyfiwyg_cli.shotfile.polygons import POLYGON_SIDES, regular_polygon_halfplanes
from wyfiwyg_cli.shotfile.types import MAX_COORDINATE_M, Shot

GIMBAL_CENTRING = 1e-3  # relative to the orientation weight, per second


@dataclass
class Layout:
    stages: int

    @property
    def n_states(self) -> int:
        return model.NX * (self.stages + 1)

    @property
    def n_vars(self) -> int:
        return self.n_states + model.NU * self.stages

    def x(self, i, s):
        return np.asarray(i) * model.NX + s

    def u(self, i, c):
        return self.n_states + np.asarray(i) * model.NU + c


@dataclass
class Target:
    """A keyframe cost point: the pose the camera must have at time t."""

    t: float
    keyframe: int
    position: np.ndarray
    heading_rad: float
    pitch_rad: float
    weight: float


@dataclass
class QP:
    P: sp.csc_matrix  # upper triangle
    q: np.ndarray
    A: sp.csc_matrix
    l: np.ndarray
    u: np.ndarray
    const: float
    layout: Layout
    dt: float
    targets: list[Target]
    target_stages: np.ndarray  # the stage each target's cost rows are written on
    row_group: np.ndarray  # group index per constraint row
    row_time: np.ndarray  # time of the stage each row belongs to
    groups: list[str] = field(default_factory=list)
    col_scale: np.ndarray | None = None  # typical size of each variable, for the solver's scaling
    cost_rows: sp.csr_matrix | None = None  # the cost as sum weight (R x - d)^2
    cost_target: np.ndarray | None = None
    cost_weight: np.ndarray | None = None
    x_ref: np.ndarray | None = None  # a smooth guess the solvers work relative to (see reference())

    def objective(self, x: np.ndarray) -> float:
        """Evaluated from the residuals, not from 1/2 x'Px + q'x + const: far from the origin those
        terms are ~1e9 each and cancel to a value of ~0.1, which no double can resolve."""
        r = self.cost_rows @ x - self.cost_target
        return float(self.cost_weight @ (r * r))

    def shifted(self):
        """The same problem in delta = x - x_ref: P, q', A, l', u' and f(x_ref)."""
        x = self.x_ref
        full_px = self.P @ x + self.P.T @ x - self.P.diagonal() * x  # P holds the upper triangle
        ax = self.A @ x
        return self.P, self.q + full_px, self.A, self.l - ax, self.u - ax, self.objective(x)


class _Rows:
    """Accumulates sparse rows (COO) with their bounds or weights."""

    def __init__(self):
        self.r, self.c, self.v = [], [], []
        self.n = 0
        self.lo, self.hi = [], []

    def add(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, count: int, lo, hi):
        """rows are local (0..count-1); lo/hi (or target/weight) broadcast to count."""
        self.r.append(np.asarray(rows).ravel() + self.n)
        self.c.append(np.asarray(cols).ravel())
        vals = np.asarray(vals, float)
        self.v.append(vals.ravel() if vals.size == np.size(rows) else np.broadcast_to(vals, np.shape(rows)).ravel())
        self.lo.append(np.broadcast_to(np.asarray(lo, float), (count,)))
        self.hi.append(np.broadcast_to(np.asarray(hi, float), (count,)))
        self.n += count

    def matrix(self, n_vars: int) -> sp.csr_matrix:
        if not self.r:
            return sp.csr_matrix((0, n_vars))
        return sp.csr_matrix(
            (np.concatenate(self.v), (np.concatenate(self.r), np.concatenate(self.c))), shape=(self.n, n_vars)
        )

    def vectors(self) -> tuple[np.ndarray, np.ndarray]:
        return tuple(np.concatenate(x) if x else np.zeros(0) for x in (self.lo, self.hi))


def _difference_rows(cost: _Rows, cols: np.ndarray, stencil: list[float], scale: float, pad: float,
                     padded: tuple[bool, bool], weight: float) -> None:
    """Rows scale * (stencil . window) over a variable sequence, one per window; at a padded end the
    sequence continues with the constant `pad` (moved into the rows' targets)."""
    k = len(stencil) - 1
    n = len(cols)
    before, after = (k if padded[0] else 0), (k if padded[1] else 0)
    starts = np.arange(-before, n - k + after)
    if len(starts) == 0:
        return
    idx = starts[:, None] + np.arange(k + 1)
    real = (idx >= 0) & (idx < n)
    coef = np.broadcast_to(np.asarray(stencil) * scale, idx.shape)
    target = -np.sum(np.where(real, 0.0, coef * pad), axis=1)
    rows = np.broadcast_to(np.arange(len(starts))[:, None], idx.shape)
    cost.add(rows[real], cols[idx[real]], coef[real], len(starts), target, weight)


def targets_for(shot: Shot, times: np.ndarray) -> list[Target]:
    """One target per keyframe, and a second one at the end of its hold."""
    out = []
    for k, t in zip(shot.keyframes, times, strict=True):
        for tt in ((t, t + k.hold) if k.hold > 0 else (t,)):
            out.append(Target(float(tt), k.index, k.position, k.heading_rad, k.pitch_rad, k.weight))
    return out


def build_qp(shot: Shot, times: np.ndarray | None = None, stages: int | None = None,
             target_stages: np.ndarray | None = None) -> QP:
    """Assemble the plan's QP for keyframe `times` (default: the shot's) on `stages` equal stages.
    `target_stages` pins the stage each keyframe cost is written on (default: the one containing its
    time): differentiating at fixed primal and dual values needs the same representation on both
    sides, since a keyframe on a stage boundary can be written on either stage, with other duals."""
    times = shot.times if times is None else np.asarray(times, float)
    duration = float(times[-1] + shot.keyframes[-1].hold)
    n = stages or stage_count(duration, shot.timing.dt)
    dt = duration / n
    lay = Layout(n)
    veh = shot.vehicle
    w = shot.weights
    mass, inertia = veh.mass, veh.yaw_inertia
    nv = lay.n_vars
    stage = np.arange(n)
    node = np.arange(n + 1)
    t_node = node * dt
    t_stage = stage * dt

    # ---------------- costs: weighted residual rows  sum w (R x - d)^2
    cost = _Rows()
    targets = targets_for(shot, times)
    tt = np.array([tg.t for tg in targets])
    ti = np.clip(np.floor(tt / dt + 1e-9).astype(int), 0, n - 1) if target_stages is None else target_stages
    tau = tt - ti * dt
    kw = np.array([tg.weight for tg in targets])
    nt = len(targets)
    for k in range(3):
        cols = np.column_stack([lay.x(ti, k), lay.x(ti, 4 + k), lay.u(ti, k)])
        vals = np.column_stack([np.ones(nt), tau, tau**2 / (2 * mass)])
        goal = np.array([tg.position[k] for tg in targets]) - model.GRAVITY[k] * tau**2 / 2
        cost.add(np.repeat(np.arange(nt), 3), cols, vals, nt, goal, w.position * kw)
    cols = np.column_stack([lay.x(ti, model.PSI), lay.x(ti, model.OMEGA), lay.u(ti, model.M),
                            lay.x(ti, model.PSI_G), lay.u(ti, model.UG_PSI)])
    vals = np.column_stack([np.ones(nt), tau, tau**2 / (2 * inertia), np.ones(nt), tau])
    cost.add(np.repeat(np.arange(nt), 5), cols, vals, nt, [tg.heading_rad for tg in targets], w.orientation * kw)
    cols = np.column_stack([lay.x(ti, model.PHI_G), lay.u(ti, model.UG_PHI)])
    vals = np.column_stack([np.ones(nt), tau])
    cost.add(np.repeat(np.arange(nt), 2), cols, vals, nt, [tg.pitch_rad for tg in targets], w.orientation * kw)

    # Jerk, weight lambda_d dt each: position (F[i+1] - F[i]) / (m dt); body yaw (M[i+1] - M[i]) / (I dt);
    # gimbal yaw and pitch: second differences of their rates / dt^2. At a rest end the sequences
    # continue with the hover force and zero torque and rates, so the acceleration reaches zero there
    # as smoothly as anywhere else (fixing the first and last stage at hover instead moved every plan
    # by a stage's worth of time, and the same shot at two dt's apart by ~10 cm).
    hover_force = np.array([0.0, 0.0, mass * model.G])
    rest = (shot.timing.start == "rest", shot.timing.end == "rest")
    for k in range(3):
        _difference_rows(cost, lay.u(stage, k), [-1.0, 1.0], 1 / (mass * dt), hover_force[k], rest,
                         w.smoothness * dt)
    _difference_rows(cost, lay.u(stage, model.M), [-1.0, 1.0], 1 / (inertia * dt), 0.0, rest, w.smoothness * dt)
    for c in (model.UG_PSI, model.UG_PHI):
        _difference_rows(cost, lay.u(stage, c), [1.0, -2.0, 1.0], 1 / dt**2, 0.0, rest, w.smoothness * dt)
    cost.add(node, lay.x(node, model.PSI_G), 1.0, n + 1, 0.0, GIMBAL_CENTRING * w.orientation * dt)

    R = cost.matrix(nv)
    d, weight = cost.vectors()
    RW = R.T.multiply(weight).tocsr()
    P = (2.0 * (RW @ R)).tocsc()
    q = -2.0 * (RW @ d)
    const = float(np.sum(weight * d * d))

    # ---------------- constraints
    con = _Rows()
    groups: list[str] = []
    row_group: list[np.ndarray] = []
    row_time: list[np.ndarray] = []

    def add(name, rows, cols, vals, count, lo, hi, times_):
        if name not in groups:
            groups.append(name)
        con.add(rows, cols, vals, count, lo, hi)
        row_group.append(np.full(count, groups.index(name)))
        row_time.append(np.broadcast_to(times_, (count,)))

    # Dynamics: x[i+1] - A x[i] - B u[i] = c
    a_d, b_d, c_d = model.discretise(dt, mass, inertia)
    rows_l, cols_l, vals_l = [], [], []
    for s in range(model.NX):
        rows_l.append(stage * model.NX + s)
        cols_l.append(lay.x(stage + 1, s))
        vals_l.append(np.ones(n))
        for s2 in np.nonzero(a_d[s])[0]:
            rows_l.append(stage * model.NX + s)
            cols_l.append(lay.x(stage, s2))
            vals_l.append(np.full(n, -a_d[s, s2]))
        for c in np.nonzero(b_d[s])[0]:
            rows_l.append(stage * model.NX + s)
            cols_l.append(lay.u(stage, c))
            vals_l.append(np.full(n, -b_d[s, c]))
    add("dynamics", np.concatenate(rows_l), np.concatenate(cols_l), np.concatenate(vals_l), n * model.NX,
        np.tile(c_d, n), np.tile(c_d, n), np.repeat(t_stage, model.NX))

    # Fixed values: rest at start and end, holds.
    fixed: dict[int, float] = {}
    hover = veh.mass * model.G

    def rest_at_node(i):
        for k in range(3):
            fixed[int(lay.x(i, 4 + k))] = 0.0
        fixed[int(lay.x(i, model.OMEGA))] = 0.0

    def still_input(i):
        fixed[int(lay.u(i, 0))] = 0.0
        fixed[int(lay.u(i, 1))] = 0.0
        fixed[int(lay.u(i, 2))] = hover
        fixed[int(lay.u(i, model.M))] = 0.0
        fixed[int(lay.u(i, model.UG_PSI))] = 0.0
        fixed[int(lay.u(i, model.UG_PHI))] = 0.0

    if shot.timing.start == "rest":
        rest_at_node(0)
        still_input(0)
    if shot.timing.end == "rest":
        rest_at_node(n)
        still_input(n - 1)
    for k, t in zip(shot.keyframes, times, strict=True):
        if k.hold > 0:
            # Still from the last stage boundary at or before t to the first at or after t + hold: with
            # constant inputs per stage, stillness cannot start or end inside a stage, and the hold must
            # cover at least [t, t + hold].
            i0 = min(int(math.floor(t / dt + 1e-9)), n)
            i1 = min(int(math.ceil((t + k.hold) / dt - 1e-9)), n)
            for i in range(i0, i1 + 1):
                rest_at_node(i)
            for i in range(i0, i1):
                still_input(i)
    if fixed:
        idx = np.fromiter(fixed.keys(), int)
        val = np.fromiter(fixed.values(), float)
        is_state = idx < lay.n_states
        when = np.where(is_state, idx // model.NX, (idx - lay.n_states) // model.NU) * dt
        add("rest and holds", np.arange(len(idx)), idx, 1.0, len(idx), val, val, when)

    # Input bounds
    g16, h16 = regular_polygon_halfplanes(1.0, POLYGON_SIDES)
    g8, h8 = g16[: POLYGON_SIDES // 2], h16[0]  # opposite pairs: 8 two-sided rows describe the 16-gon
    n8 = len(g8)

    def polygon_rows(name, terms, count, radius, times_):
        """sum of sign * (x, y) over `terms` [(sign, cols_x, cols_y)] inside the 16-gon of `radius`."""
        rows = np.repeat(np.arange(count * n8), 2 * len(terms))
        cols = np.column_stack([np.repeat(c, n8) for _, cx, cy in terms for c in (cx, cy)]).ravel()
        vals = np.column_stack([np.tile(sign * g8[:, i], count) for sign, _, _ in terms for i in (0, 1)]).ravel()
        add(name, rows, cols, vals, count * n8, -radius * h8, radius * h8, np.repeat(times_, n8))

    def box_rows(name, cols, count, lo, hi, times_):
        add(name, np.arange(count), cols, 1.0, count, lo, hi, times_)

    net = [(1.0, lay.u(stage, 0), lay.u(stage, 1))]
    polygon_rows("horizontal force", net, n, veh.max_horizontal_force, t_stage)
    if veh.drag > 0:
        # The thrust also holds the drag of the stage's starting velocity; the net force stays bounded
        # as well, since an autopilot limits the acceleration it commands, however the drag helps.
        polygon_rows("horizontal force", net + [(mass * veh.drag, lay.x(stage, 4), lay.x(stage, 5))], n,
                     veh.max_horizontal_force, t_stage)
    box_rows("thrust", lay.u(stage, 2), n, veh.min_thrust, veh.max_thrust, t_stage)
    box_rows("yaw torque", lay.u(stage, model.M), n, -veh.max_yaw_torque, veh.max_yaw_torque, t_stage)
    box_rows("gimbal yaw rate", lay.u(stage, model.UG_PSI), n, -veh.gimbal_yaw_rate, veh.gimbal_yaw_rate, t_stage)
    box_rows("gimbal pitch rate", lay.u(stage, model.UG_PHI), n, -veh.gimbal_pitch_rate, veh.gimbal_pitch_rate,
             t_stage)
    # Jerk bounds: the force may change by at most m j dt from one stage to the next.
    later, earlier = stage[1:], stage[:-1]
    if veh.max_horizontal_jerk is not None and n > 1:
        polygon_rows("horizontal jerk", [(1.0, lay.u(later, 0), lay.u(later, 1)),
                                         (-1.0, lay.u(earlier, 0), lay.u(earlier, 1))],
                     n - 1, mass * veh.max_horizontal_jerk * dt, t_stage[1:])
    if veh.max_vertical_jerk is not None and n > 1:
        step = mass * veh.max_vertical_jerk * dt
        add("vertical jerk", np.repeat(np.arange(n - 1), 2),
            np.column_stack([lay.u(later, 2), lay.u(earlier, 2)]).ravel(), np.tile([1.0, -1.0], n - 1), n - 1,
            -step, step, t_stage[1:])
    # State bounds
    polygon_rows("horizontal speed", [(1.0, lay.x(node, 4), lay.x(node, 5))], n + 1, veh.max_horizontal_speed,
                 t_node)
    box_rows("vertical speed", lay.x(node, 6), n + 1, -veh.max_descent_speed, veh.max_ascent_speed, t_node)
    box_rows("body yaw rate", lay.x(node, model.OMEGA), n + 1, -veh.max_yaw_rate, veh.max_yaw_rate, t_node)
    box_rows("gimbal yaw range", lay.x(node, model.PSI_G), n + 1, *veh.gimbal_yaw_range, t_node)
    box_rows("gimbal pitch range", lay.x(node, model.PHI_G), n + 1, *veh.gimbal_pitch_range, t_node)
    lim = shot.limits
    if lim.min_altitude > -MAX_COORDINATE_M or lim.max_altitude < MAX_COORDINATE_M:
        # Not the no band of a shot with a terrain model (no position is that far): its rows would also
        # keep PIQP from taking the ground's rows on the same variables as bounds on them.
        box_rows("altitude band", lay.x(node, 2), n + 1, lim.min_altitude, lim.max_altitude, t_node)
    x_ref = reference(shot, targets, lay, dt)
    if shot.terrain is not None:  # bounds around the reference path; ground.solve_above takes them again
        from wyfiwyg_cli.optimiser import ground

        fl = ground.first_floors(shot, x_ref[lay.x(node[:, None], np.arange(2)[None])])
        box_rows(ground.GROUP, lay.x(node, 2), n + 1, fl.lower, fl.upper, t_node)
    if lim.fence is not None:
        from wyfiwyg_cli.shotfile.polygons import polygon_halfplanes

        gf, hf = polygon_halfplanes(lim.fence)
        kf = len(gf)
        rows = np.repeat(np.arange((n + 1) * kf), 2)
        cols = np.column_stack([np.repeat(lay.x(node, 0), kf), np.repeat(lay.x(node, 1), kf)]).ravel()
        add("fence", rows, cols, np.tile(gf, (n + 1, 1)).ravel(), (n + 1) * kf, -np.inf, np.tile(hf, n + 1),
            np.repeat(t_node, kf))
    if lim.max_distance is not None:
        polygon_rows("max distance", [(1.0, lay.x(node, 0), lay.x(node, 1))], n + 1, lim.max_distance, t_node)

    A = con.matrix(nv).tocsc()
    lo, hi = con.vectors()
    col_scale = np.ones(nv)
    inputs = lay.u(stage, 0)
    col_scale[inputs[:, None] + np.arange(3)] = mass
    col_scale[lay.u(stage, model.M)] = inertia
    return QP(P=sp.triu(P, format="csc"), q=q, A=A, l=lo, u=hi, const=const, layout=lay, dt=dt,
              targets=targets, target_stages=ti, row_group=np.concatenate(row_group),
              row_time=np.concatenate(row_time),
              groups=groups, col_scale=col_scale, cost_rows=R, cost_target=d, cost_weight=weight,
              x_ref=x_ref)


def reference(shot: Shot, targets: list[Target], lay: Layout, dt: float) -> np.ndarray:
    """A smooth guess: cubic splines through the keyframe targets, with the
    velocities, forces and rates that go with them. The solvers work relative to it, so that their
    numbers are deviations of metres, not kilometres from the origin (OSQP's residual tests met at
    eps 1e-5 on absolute coordinates left objectives wrong by orders of magnitude on a 1.5 km shot),
    and their zero starting point is already close to the answer."""
    n = lay.stages
    tt = np.array([tg.t for tg in targets])
    keep = np.concatenate([[True], np.diff(tt) > 1e-9])
    tt = tt[keep]
    pos = np.array([tg.position for tg in targets])[keep]
    ang = np.array([[tg.heading_rad, tg.pitch_rad] for tg in targets])[keep]
    t_node = np.clip(np.arange(n + 1) * dt, tt[0], tt[-1])
    x = np.zeros((n + 1, model.NX))
    u = np.zeros((n, model.NU))
    if len(tt) >= 2:
        # A clamped cubic spline follows orbits and sweeps closely (three times fewer OSQP iterations
        # on the orbit than PCHIP), but with keyframes 10 s and 200 s apart it overshot a 60 m fence by
        # 280 m, a guess far worse than none; then PCHIP, which never leaves the keyframes' range.
        bc = ("clamped" if shot.timing.start == "rest" else "natural",
              "clamped" if shot.timing.end == "rest" else "natural")
        sp_pos = CubicSpline(tt, pos, bc_type=bc)
        sp_ang = CubicSpline(tt, ang, bc_type=bc)
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        margin = 0.25 * (hi - lo) + 5.0
        path = sp_pos(np.linspace(tt[0], tt[-1], 20 * len(tt)))
        if np.any(path < lo - margin) or np.any(path > hi + margin):
            sp_pos = PchipInterpolator(tt, pos)
            sp_ang = PchipInterpolator(tt, ang)
        x[:, model.R] = sp_pos(t_node)
        x[:, model.V] = sp_pos(t_node, 1)
        x[:, model.PSI] = sp_ang(t_node)[:, 0]
        x[:, model.OMEGA] = sp_ang(t_node, 1)[:, 0]
        x[:, model.PHI_G] = sp_ang(t_node)[:, 1]
        t_mid = (t_node[:-1] + t_node[1:]) / 2
        u[:, model.F] = shot.vehicle.mass * (sp_pos(t_mid, 2) - model.GRAVITY)
        u[:, model.M] = shot.vehicle.yaw_inertia * sp_ang(t_mid, 2)[:, 0]
        u[:, model.UG_PHI] = np.diff(x[:, model.PHI_G]) / dt
    else:
        x[:, model.R] = pos[0]
        u[:, 2] = shot.vehicle.mass * model.G
    return np.concatenate([x.ravel(), u.ravel()])
