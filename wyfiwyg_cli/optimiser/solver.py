"""The only module that imports OSQP: converts a QP to its form, times setup and solve, maps statuses.

Settings, measured on this project's problems (see `make bench`):
- The QP is solved relative to a smooth reference (qp.reference): positions of a kilometre-long shot
  otherwise make OSQP's relative residual tests pass while the objective is wrong by orders of
  magnitude, and its zero start is already near the answer.
- scaling=0: OSQP's Ruiz equilibration took 10-30x more iterations here; instead variables are scaled
  by their physical size (x = D x~, inputs as accelerations) and rows by their norm (E), and duals
  are mapped back (y = E y~).
- eps 1e-3 with polishing: ADMM only has to find the active set; the polish step then solves the
  reduced KKT system exactly (objective within 1e-8 of a tight interior-point reference on every
  bundled shot). A solution is trusted only if polishing succeeded and it breaks no row by more than
  1e-6; otherwise "auto" re-solves with PIQP, a forced "osqp" continues warm-started at eps 1e-6.
- rho 0.03, alpha 1.8: over the bundled shots and the 20 s / 60 s benchmark shots, the fastest of
  rho 0.003-0.3 x alpha 1.6/1.8 x check_termination 5/10 (0.27 s in all against 0.59 s for OSQP's
  rho 0.1, alpha 1.6; the orbit went from 150 to 20 iterations).
- max_iter 60: the trusted solves of the bundled and benchmark shots need 20-50 iterations from a cold
  start; those whose polish fails (degenerate active sets: a keyframe exactly at a gimbal stop, a speed
  limit held for seconds) had spent 100-250 iterations first, and PIQP solves them anyway. A warm-started
  re-solve that needs more goes to PIQP too (time optimisation of uneven_city at 7 m/s: 5.4-7.4 s at
  250, 3.4-4.4 s at 60, every one of its 33 solves PIQP's).
- The attempt gives up after PROBE_ITER iterations where an inequality row has a dual by then: on the
  bundled and benchmark shots OSQP finished only the QPs on which no inequality binds (see PROBE_DUAL).

The fallback is PIQP (a proximal interior-point method): 10-20 iterations whatever the conditioning,
exact to 1e-7, but each iteration is a factorisation, so on easy problems it is slower than OSQP's
polished ADMM. `make bench` shows both columns.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from wyfiwyg_cli.base.errors import InfeasibleError, SolverError

_LOG = logging.getLogger(__name__)  # what a solver printed, shown by the CLI's --debug

SETTINGS = {
    "verbose": False,
    "scaling": 0,
    "polishing": True,
    "eps_abs": 1e-3,
    "eps_rel": 1e-3,
    "rho": 0.03,
    "alpha": 1.8,
    "max_iter": 60,
    "adaptive_rho": True,
    "check_termination": 10,
}

# OSQP's attempt stops after PROBE_ITER iterations where an inequality row has a dual above
# PROBE_DUAL (scaled units) by then. On every QP of the bundled and benchmark shots that OSQP finishes
# no inequality row binds, and their duals are exactly zero (or 1e-18) after 10 iterations; where
# one binds (a speed limit held, the gimbal at its stop), dozens have duals of 1e-3 to 1, and the 60
# iterations ended without a trusted solution every time. Stopping at 10 took 12-15 ms off each
# fallback plan of 400-460 stages; going on costs the plans OSQP finishes 2-4% (a second call into it).
PROBE_ITER = 10
PROBE_DUAL = 1e-6


@dataclass
class Solution:
    x: np.ndarray
    y: np.ndarray
    status: str
    iterations: int
    objective: float
    setup_time: float
    solve_time: float
    raw: dict = field(default_factory=dict)


TRUST_VIOLATION = 1e-6
# The KKT system with its equality and inequality rows conditioned solved the keep-out rounds of the
# 20 s benchmark shot in 42 ms against 61 (the same 19 iterations, objective within 1e-10).
PIQP_SETTINGS = {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-8, "max_iter": 200,
                 "kkt_solver": "sparse_ldlt_cond"}
# Tried first (PiqpSolver): the bundled shots' QPs need 9-18 iterations this way.
PIQP_QUICK = {"preconditioner_iter": 0, "max_iter": 40}
# Where the quick try runs out with its barrier parameter mu already at its floor (the inequalities
# settled, only the duality gap and the dual residual left), the conditioned factorisation has stalled:
# on a long stretch without keyframes (two keyframes 1.5 km and 150 s apart, 750-3 000 stages) the dual
# residual stops at 1e-5 and the gap at 1e-2 (mu 1e-15), unsolved in 200 iterations with or without
# PIQP's equilibration. The retry then leaves the equality rows (the dynamics) unconditioned: 18-37
# iterations. Elsewhere (mu 7e-3 to 18 where the quick try ran out) the equilibration alone, as before:
# a keep-out round round a wall it cannot clear needs 144 iterations that way and is not solved in 200
# with the equality rows unconditioned.
STALLED_MU = 1e-12
PIQP_STALLED = {"kkt_solver": "sparse_ldlt_ineq_cond"}


class Solver:
    """An OSQP problem kept alive for updates (time optimisation re-solves with new data)."""

    name = "osqp"

    def __init__(self, qp, settings: dict | None = None):
        import osqp

        self.settings = {**SETTINGS, **(settings or {})}
        t0 = time.perf_counter()
        self.D = qp.col_scale
        self.E = _row_scale(qp.A, self.D)
        self.x_ref = qp.x_ref
        P, q, A, l, u = self._scaled(qp)
        self.prob = osqp.OSQP()
        # osqp writes updates into the arrays passed to setup: the scaled ones are private copies.
        _native("osqp could not be set up", self.prob.setup, P, q, A, l, u, **self.settings)
        self.pattern = sparsity_pattern(qp)
        self.setup_time = time.perf_counter() - t0

    def can_update(self, qp) -> bool:
        return self.pattern == sparsity_pattern(qp)

    def _scaled(self, qp):
        """Relative to the reference (qp.shifted) and scaled: delta = D x~, rows times E."""
        P, q, A, l, u, self.const = qp.shifted()
        self.x_ref = qp.x_ref
        self.rows = (qp.A, qp.l, qp.u)
        self.ineq = qp.l < qp.u
        return (_scaled_csc(P, self.D, self.D), self.D * q, _scaled_csc(A, self.E, self.D), self.E * l,
                self.E * u)

    def solve(self, warm: Solution | None = None, refine: bool = False) -> Solution:
        """Solve; `refine` continues at eps 1e-6 when polishing fails, instead of reporting it."""
        if warm is not None and len(warm.x) == len(self.D):
            # A hold that covers one more stage adds constraint rows: then only x carries over.
            if len(warm.y) == len(self.E):
                self.prob.warm_start(x=(warm.x - self.x_ref) / self.D, y=warm.y / self.E)
            else:
                self.prob.warm_start(x=(warm.x - self.x_ref) / self.D)
        t0 = time.perf_counter()
        res, iterations = self._solve(None if refine else self._probed)
        if refine and not self._trusted(res) and str(res.info.status) in ("solved", "maximum iterations reached"):
            self.prob.update_settings(eps_abs=1e-6, eps_rel=1e-6, max_iter=20000)
            res, iterations = self._solve()
            self.prob.update_settings(eps_abs=self.settings["eps_abs"], eps_rel=self.settings["eps_rel"],
                                      max_iter=self.settings["max_iter"])
        elapsed = time.perf_counter() - t0
        status = str(res.info.status)
        if status not in ("solved", "solved inaccurate"):
            if "infeasible" in status and "dual" not in status:
                raise InfeasibleError(f"the limits leave no feasible trajectory (solver: {status})")
            raise SolverError(f"the QP solver failed: {status} after {iterations} iterations")
        return Solution(x=self.x_ref + self.D * np.asarray(res.x), y=self.E * np.asarray(res.y), status=status,
                        iterations=iterations, objective=float(res.info.obj_val) + self.const,
                        setup_time=self.setup_time, solve_time=elapsed,
                        raw={"polish": int(res.info.status_polish), "trusted": self._trusted(res)})

    def _solve(self, attempt=None):
        """OSQP's solve, or `attempt` (returning its result and the iterations it made), in the
        interruptible worker."""
        res, iterations = _native("osqp", attempt or self._once)
        if "interrupted" in str(res.info.status).lower():  # OSQP caught the Ctrl-C meant for us
            raise KeyboardInterrupt
        return res, iterations

    def _once(self):
        res = self.prob.solve(raise_error=False)
        return res, int(res.info.iter)

    def _probed(self):
        """The first PROBE_ITER iterations, and the rest of max_iter unless they gave a trusted
        solution or an inequality row has a dual by then (ADMM gives a row one only once its
        projection lands on a bound). Both in one worker call: a second cost plain plans 1-3 ms."""
        try:
            self.prob.update_settings(max_iter=PROBE_ITER)
            first, done = self._once()
            if self._trusted(first) or str(first.info.status) not in ("solved", "solved inaccurate",
                                                                      "maximum iterations reached") \
                    or np.any(np.abs(first.y[self.ineq]) > PROBE_DUAL):
                return first, done
            # warm_starting (on by default) continues from the iterate, with rho as adapted
            self.prob.update_settings(max_iter=self.settings["max_iter"] - PROBE_ITER)
            rest, more = self._once()
            return rest, done + more
        finally:
            self.prob.update_settings(max_iter=self.settings["max_iter"])

    def _trusted(self, res) -> bool:
        """Polished and feasible to 1e-6 (SI units): a polish on a slightly wrong active set still
        reports success, with dynamics residuals ~1e-4 and objectives 0.2% off."""
        if res.info.status_polish != 1 or res.x is None:
            return False
        A, l, u = self.rows
        ax = A @ (self.x_ref + self.D * np.asarray(res.x))
        return float(np.max(np.maximum(ax - u, l - ax), initial=0.0)) <= TRUST_VIOLATION

    def update(self, qp) -> None:
        """New numbers with the same sparsity pattern (no new symbolic factorisation); the scaling is
        kept from setup, which only changes how well conditioned the update is, not its solution."""
        P, q, A, l, u = self._scaled(qp)
        self.prob.update(q=q, l=l, u=u, Px=P.data, Ax=A.data)


def _native(what: str, fn, *args, **kwargs):
    """A solver call: interruptible at once, its prints kept off our stdout (wyfiwyg_cli.base.interrupt).
    An exception it raises becomes a SolverError "the QP solver (`what`)" with what the solver
    printed; otherwise its prints are logged at debug level (the CLI shows them with --debug)."""
    from wyfiwyg_cli.base.interrupt import in_worker, native_output

    printed: list[str] = []  # a Ctrl-C while native_output is entered must stay a Ctrl-C
    try:
        with native_output() as printed:
            return in_worker(fn, *args, **kwargs)
    except Exception as exc:  # the solvers raise their own bare exception types with an error code
        raise SolverError(f"the QP solver ({what}): {_solver_said(printed) or repr(exc)}") from None
    finally:
        if printed and printed[0].strip():
            _LOG.debug("%s", printed[0].rstrip())


def _solver_said(printed: list[str]) -> str:
    """The solver's printed lines in one (ERROR prefixes and repeats dropped), at most 300 characters."""
    lines = []
    for line in (printed[0] if printed else "").splitlines():
        line = line.strip().removeprefix("ERROR in ").strip()
        if line and line not in lines:
            lines.append(line)
    text = " ".join(lines)
    return text if len(text) <= 300 else text[:297] + "..."


def sparsity_pattern(qp) -> tuple:
    return (qp.P.shape, qp.A.shape, qp.P.indptr.tobytes(), qp.P.indices.tobytes(), qp.A.indptr.tobytes(),
            qp.A.indices.tobytes())


def _columns(m: sp.csc_matrix) -> np.ndarray:
    """The column index of every stored entry of a CSC matrix."""
    return np.repeat(np.arange(m.shape[1]), np.diff(m.indptr))


def _row_scale(a: sp.csc_matrix, col: np.ndarray) -> np.ndarray:
    """1 / the norm of each row of a diag(col) (1 for an empty row)."""
    norms = np.sqrt(np.bincount(a.indices, weights=(a.data * col[_columns(a)]) ** 2, minlength=a.shape[0]))
    return 1.0 / np.where(norms > 0, norms, 1.0)


def _scaled_csc(m: sp.csc_matrix, row: np.ndarray, col: np.ndarray) -> sp.csc_matrix:
    """diag(row) m diag(col) on the stored entries: same pattern (as OSQP's update needs), no products."""
    out = sp.csc_matrix((m.data * row[m.indices] * col[_columns(m)], m.indices.copy(), m.indptr.copy()),
                        shape=m.shape)
    return out


class PiqpSolver:
    """PIQP on the same QP, scaled as OSQP's (variables by their size, rows by their norm): rows with
    l == u become equalities, a row on one variable (a speed, thrust or gimbal range) a bound on that
    variable, the rest two-sided inequalities. The bounds, the scaling and the conditioned KKT solver
    made its fallback solves of the bundled shots 10-20% faster; leaving out PIQP's own
    equilibration as well (PIQP_QUICK) 10-20% more (flythrough 41 -> 30 ms, topdown 45 -> 24 ms;
    objectives within 1e-11). Without it, though, a badly conditioned QP (keyframes far out of
    reach, objective 3e6, in a line search of uneven_city) ran to 200 iterations unsolved, where with
    it 19 were enough: a quick solve that does not converge is set up again and solved with it."""

    name = "piqp"

    def __init__(self, qp, settings: dict | None = None):
        t0 = time.perf_counter()
        self.eq = qp.l == qp.u
        self.settings = {**PIQP_SETTINGS, **(settings or {})}
        self.pattern = sparsity_pattern(qp)
        self._layout(qp)
        self.data = self._split(qp)
        self.quick = True
        self.solver = self._setup(PIQP_QUICK)
        self.setup_time = time.perf_counter() - t0

    def _setup(self, extra: dict):
        import piqp

        solver = piqp.SparseSolver()
        for key, value in {**self.settings, **extra}.items():
            setattr(solver.settings, key, getattr(piqp.KKTSolver, value) if key == "kkt_solver" else value)
        _native("piqp could not be set up", solver.setup, *self.data)
        return solver

    def _layout(self, qp) -> None:
        """Which inequality rows become variable bounds: those with one entry, on a variable no other
        such row bounds (two on one variable would need their duals told apart)."""
        a = qp.A.tocsr()
        single = ~self.eq & (np.diff(a.indptr) == 1)
        cols = a.indices[a.indptr[:-1][single]]
        once = np.bincount(cols, minlength=a.shape[1]) == 1
        self.box = np.flatnonzero(single)[once[cols]]
        self.box_cols = cols[once[cols]]
        self.ineq = ~self.eq
        self.ineq[self.box] = False

    def _split(self, qp):
        """P (both triangles), q, the equality rows, the inequality rows and the variable bounds,
        relative to the reference and scaled."""
        self.x_ref = qp.x_ref
        P, q, A, l, u, self.const = qp.shifted()
        self.D = qp.col_scale
        self.E = _row_scale(A, self.D)
        full_p = _scaled_csc((P + sp.triu(P, k=1).T).tocsc(), self.D, self.D)
        a = _scaled_csc(A, self.E, self.D).tocsr()
        l, u = self.E * l, self.E * u
        # A bound row's one entry is +-1 once scaled by its norm: its sign says which side is which.
        self.box_sign = a.data[a.indptr[self.box]]
        x_l = np.full(a.shape[1], -np.inf)
        x_u = np.full(a.shape[1], np.inf)
        x_l[self.box_cols] = np.where(self.box_sign > 0, l[self.box], -u[self.box])
        x_u[self.box_cols] = np.where(self.box_sign > 0, u[self.box], -l[self.box])
        return (full_p, self.D * q, a[self.eq].tocsc(), l[self.eq], a[self.ineq].tocsc(), l[self.ineq],
                u[self.ineq], x_l, x_u)

    def can_update(self, qp) -> bool:
        return self.pattern == sparsity_pattern(qp) and np.array_equal(self.eq, qp.l == qp.u)

    def update(self, qp) -> None:
        """New numbers with the same sparsity pattern: the symbolic factorisation is kept."""
        t0 = time.perf_counter()
        self.data = P, q, A, b, G, h_l, h_u, x_l, x_u = self._split(qp)
        _native("piqp could not be updated", self.solver.update, P=P, c=q, A=A, b=b, G=G, h_l=h_l, h_u=h_u,
                x_l=x_l, x_u=x_u)
        self.setup_time = time.perf_counter() - t0

    def solve(self, warm: Solution | None = None) -> Solution:
        import piqp

        t0 = time.perf_counter()
        status = _native("piqp", self.solver.solve)
        if status == piqp.PIQP_MAX_ITER_REACHED and self.quick:
            self.quick = False
            self.solver = self._setup(PIQP_STALLED if self.solver.result.info.mu < STALLED_MU else {})
            status = _native("piqp", self.solver.solve)
        elapsed = time.perf_counter() - t0
        res = self.solver.result
        if status != piqp.PIQP_SOLVED:
            text = str(status).split(".")[-1].replace("PIQP_", "").replace("_", " ").lower()
            if status == piqp.PIQP_PRIMAL_INFEASIBLE:
                raise InfeasibleError(f"the limits leave no feasible trajectory (solver: {text})")
            raise SolverError(f"the QP solver (piqp) failed: {text} after {res.info.iter} iterations")
        # OSQP's sign convention for the duals: y > 0 on an active upper bound, < 0 on a lower one.
        y = np.empty(len(self.eq))
        y[self.eq] = np.asarray(res.y)
        y[self.ineq] = np.asarray(res.z_u) - np.asarray(res.z_l)
        y[self.box] = (np.asarray(res.z_bu) - np.asarray(res.z_bl))[self.box_cols] * self.box_sign
        x = self.x_ref + self.D * np.asarray(res.x)
        return Solution(x=x, y=self.E * y, status="solved", iterations=int(res.info.iter),
                        objective=float(res.info.primal_obj) + self.const, setup_time=self.setup_time,
                        solve_time=elapsed, raw={"solver": "piqp"})
