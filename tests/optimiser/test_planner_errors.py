"""The planner's error paths that real inputs rarely reach: a solver that reports infeasibility."""

from __future__ import annotations

from typer.testing import CliRunner

from tests.conftest import ROOT
from wyfiwyg_cli.base.errors import InfeasibleError
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.optimiser import planner

SHOT = ROOT / "shots" / "flythrough.yaml"


def test_solver_infeasibility_is_exit_2_naming_the_limits(monkeypatch, tmp_path):
    def infeasible(*args, **kwargs):
        raise InfeasibleError("the limits leave no feasible trajectory (solver: primal infeasible)")

    monkeypatch.setattr(planner, "solve_checked", infeasible)
    result = CliRunner().invoke(app, ["plan", str(SHOT), "-o", str(tmp_path / "p.json"), "-j", "1"])
    assert result.exit_code == 2
    assert "Traceback" not in result.stderr
    assert "limits.fence (4 points)" in result.stderr and "limits.min_altitude 2 m" in result.stderr
    assert not (tmp_path / "p.json").exists()
