"""The solvers themselves: OSQP's attempt gives up early where an inequality binds and goes on where
none does; PIQP's duals (its variable bounds' too) meet the KKT conditions; PIQP's quick try without
its own equilibration falls back to it on a badly conditioned QP."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp

from tests.conftest import SHOTS_DIR, planned
from wyfiwyg_cli.base.errors import SolverError
from wyfiwyg_cli.optimiser.qp import build_qp
from wyfiwyg_cli.optimiser.solver import PROBE_ITER, PiqpSolver, Solver
from wyfiwyg_cli.shotfile.load import load_shot


def test_osqp_gives_up_after_the_probe_where_an_inequality_binds():
    """topdown has a keyframe exactly at the gimbal's -90 deg stop: OSQP never finished it, and its
    attempt now stops at the probe; the plan is PIQP's."""
    result = planned("topdown")
    with pytest.raises(SolverError, match=f"after {PROBE_ITER} iterations"):
        Solver(result.qp).solve()
    assert result.summary["solver"]["name"] == "piqp"


@pytest.mark.parametrize("name", ["uneven_coast", "orbit"])
def test_osqp_goes_on_past_the_probe_where_no_inequality_binds(name):
    result = planned(name)
    assert result.summary["solver"]["name"] == "osqp"
    assert result.summary["solver"]["iterations"] > PROBE_ITER


@pytest.mark.parametrize("name", ["topdown", "uneven_river"])
def test_piqp_duals_meet_the_kkt_conditions(name):
    """P x + q + A'y = 0 with OSQP's signs (y > 0 only on a row at its upper bound, < 0 at its
    lower), the rows PIQP takes as bounds on one variable (topdown's gimbal pitch range) mapped back."""
    qp = planned(name).qp
    sol = PiqpSolver(qp).solve()
    grad = (qp.P + sp.triu(qp.P, k=1).T) @ sol.x + qp.q
    assert np.abs(grad + qp.A.T @ sol.y).max() <= 1e-6 * np.abs(grad).max()
    ax = qp.A @ sol.x
    span = np.maximum(np.where(np.isfinite(qp.u - qp.l), qp.u - qp.l, 1.0), 1.0)
    pressing = np.abs(sol.y) > 1e-6 * np.abs(sol.y).max()
    inequality = qp.l < qp.u
    upper = pressing & inequality & (sol.y > 0)
    lower = pressing & inequality & (sol.y < 0)
    assert upper.any() or lower.any()  # a limit binds in both shots
    assert np.all((qp.u - ax)[upper] <= 1e-4 * span[upper])
    assert np.all((ax - qp.l)[lower] <= 1e-4 * span[lower])


def test_piqp_retries_with_its_own_equilibration_on_a_badly_conditioned_qp():
    """uneven_city's twelve first keyframes squeezed into 11 s (a line search's trial point, objective
    ~3e6): without PIQP's own equilibration it ran out of iterations."""
    shot = load_shot(SHOTS_DIR / "uneven_city.yaml")
    shot = dataclasses.replace(shot, timing=dataclasses.replace(shot.timing, dt=0.12))
    qp = build_qp(shot, np.r_[np.arange(12.0), 60.0], 500)
    solver = PiqpSolver(qp)
    sol = solver.solve()
    assert not solver.quick
    assert sol.objective > 1e6
    assert np.abs(qp.A @ sol.x - np.clip(qp.A @ sol.x, qp.l, qp.u)).max() <= 1e-5
