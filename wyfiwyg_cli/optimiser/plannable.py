"""What makes a valid shot unplannable before any solve: more stages than the planner takes, no hover
thrust where the shot must be at rest. One check for `validate` and `plan` (it needs no solver)."""

from __future__ import annotations

from wyfiwyg_cli.base.errors import InfeasibleError
from wyfiwyg_cli.optimiser import budget
from wyfiwyg_cli.optimiser.budget import stage_count
from wyfiwyg_cli.shotfile.vehicle import G

MAX_STAGES = 100_000  # 83 min at dt 0.05; beyond that the QP's memory outgrows a laptop


def precheck(shot) -> None:
    """Conflicts that no solver needs to find: name the limits. And shots too long to plan at all."""
    stages = stage_count(shot.duration, shot.timing.dt)
    if stages > MAX_STAGES:
        raise budget.TooLarge(
            f"{shot.file}: keyframes: the shot lasts {shot.duration:.0f} s, {stages} stages at timing.dt "
            f"{shot.timing.dt:g} s: expected at most {MAX_STAGES} stages (check the keyframe positions and "
            "times, raise timing.dt, or split the shot)")
    budget.check(budget.shot_estimate(shot))
    veh = shot.vehicle
    hover = veh.mass * G
    needs_hover = shot.timing.start == "rest" or shot.timing.end == "rest" or any(k.hold > 0 for k in shot.keyframes)
    if needs_hover and not (veh.min_thrust <= hover <= veh.max_thrust):
        raise InfeasibleError(
            f"{shot.file}: limits leave no feasible trajectory: vehicle.min_thrust {veh.min_thrust:g} N and "
            f"vehicle.max_thrust {veh.max_thrust:g} N do not include the hover thrust m g = {hover:.3g} N "
            "needed to be at rest"
        )
