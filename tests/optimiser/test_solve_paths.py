"""Which solver takes which QP, where that was slow or failed: a long stretch without keyframes (two
keyframes 1.5 km and 150 s apart failed in OSQP and PIQP alike, with or without terrain: PIQP's
conditioned KKT factorisation stalled, see solver.PIQP_STALLED), and ground rounds whose floors bind."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.optimiser.qp import build_qp
from wyfiwyg_cli.optimiser.solver import PiqpSolver
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.terrain.model import Terrain


def long_run(vehicle: str = "default", dt: float = 0.05) -> str:
    return f"""version: 2
name: long run
origin: {{lat: 46.5480, lon: 8.0360, alt: 1050}}
vehicle: {vehicle}
limits: {{max_altitude: 120, max_distance: 2000}}
timing: {{dt: {dt}}}
keyframes:
  - {{name: start, position: [0, 0, 30], heading: 90, pitch: -10}}
  - {{name: end, position: [1500, 0, 30], heading: 90, pitch: -10, time: 150}}
"""


def test_piqp_solves_a_long_stretch_without_keyframes():
    """At dt 0.2 (750 stages): the quick try and the equilibrated one both ran out of iterations with
    the duality gap stuck at 1e-2; the retry leaves the equality rows unconditioned."""
    qp = build_qp(load_shot("long.yaml", long_run("inspire3", dt=0.2)))
    solver = PiqpSolver(qp)
    sol = solver.solve()
    assert not solver.quick  # the quick try still runs out: the retry solved it
    assert np.abs(qp.A @ sol.x - np.clip(qp.A @ sol.x, qp.l, qp.u)).max() <= 1e-6


@pytest.mark.parametrize("vehicle,dt", [("default", 0.1), ("inspire3", 0.05)])
def test_a_two_keyframe_shot_of_1_5_km_in_150_s_plans(vehicle, dt):
    """The issue's shot: on `default` it holds its 12 m/s for most of the way (at dt 0.05 OSQP's last
    resort ran to 20 000 iterations), inspire3 peaks near 18.75 m/s on 3 000 stages (OSQP's answer
    broke the rest at the end by 0.69 %)."""
    result = plan_shot(load_shot("long.yaml", long_run(vehicle, dt)))
    s = result.summary
    assert s["stages"] == round(150 / dt) and s["max_position_error_m"] < 0.01
    assert s["max_horizontal_speed_mps"] <= result.shot.vehicle.max_horizontal_speed * (1 + 1e-3)
    assert np.allclose(result.trajectory.velocity[[0, -1]], 0, atol=1e-3)


def test_the_long_shot_plans_over_terrain():
    """The same shot over a hill that rises 40 m under its middle: the ground's floors bind there."""
    shot = load_shot("long.yaml", long_run("inspire3", dt=0.1))
    e = np.arange(-1100.0, 2600.01, 20.0)
    ee, _ = np.meshgrid(e, np.arange(-1100.0, 1100.01, 20.0))
    shot.terrain = Terrain.from_grid(1050 + 40 * np.exp(-(((ee - 750) / 200) ** 2)), 20.0, -1100.0, -1100.0)
    shot.ground_alt = 1050.0
    shot.limits = replace(shot.limits, min_altitude=-1e4, max_altitude=1e4)
    result = plan_shot(shot)
    s = result.summary
    assert s["min_ground_clearance_m"] >= shot.limits.ground_clearance - 0.05
    assert s["max_position_error_m"] < 0.01


def test_ground_rounds_go_straight_to_piqp_where_the_floors_bind(monkeypatch):
    """Over a hill the reference path runs into, OSQP's attempt could only stop at its probe (a floor's
    dual): it is not made. High above the same hill it is made."""
    from wyfiwyg_cli.optimiser import ground, planner
    from wyfiwyg_cli.optimiser.qp import build_qp as build

    made = []
    monkeypatch.setattr(planner.Solver, "__init__", lambda self, qp, *a, _init=planner.Solver.__init__, **k:
                        made.append(qp) or _init(self, qp, *a, **k))
    for up, binds in ((30.0, True), (90.0, False)):
        shot = load_shot("hill.yaml", long_run("inspire3", dt=0.1).replace("time: 150", "time: 20")
                         .replace("[1500, 0, 30]", f"[150, 0, {up:g}]").replace("[0, 0, 30]", f"[0, 0, {up:g}]"))
        e = np.arange(-1100.0, 1300.01, 10.0)
        ee, _ = np.meshgrid(e, np.arange(-1100.0, 1100.01, 10.0))
        shot.terrain = Terrain.from_grid(1050 + 40 * np.exp(-(((ee - 75) / 40) ** 2)), 10.0, -1100.0, -1100.0)
        shot.ground_alt = 1050.0
        shot.limits = replace(shot.limits, min_altitude=-1e4, max_altitude=1e4)
        assert ground.floors_bind(build(shot)) == binds
        made.clear()
        result = plan_shot(shot)
        assert result.summary["min_ground_clearance_m"] >= shot.limits.ground_clearance - ground.TOLERANCE_M
        assert bool(made) != binds
        assert result.summary["solver"]["name"] == "piqp" or not binds
