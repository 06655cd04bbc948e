"""A PX4 mission fitted to PX4's mission engine, and the prediction of how it will fly.

PX4's MISSION flies each leg with FlightTaskAuto's jerk-limited smoothing at the leg's
DO_CHANGE_SPEED (mission/px4_engine models it, with the vehicle tracking it), counts a waypoint
reached within NAV_ACC_RAD (2 m on multicopters), slows before it to the speed its corner allows,
and turns to each waypoint's yaw at MPC_YAWRAUTO_MAX from the moment it becomes current. So, as for
ArduPilot (ardupilot_mission, whose fit and verdict this shares), the leg speeds are fitted on the
model and the mission is judged by its predicted flight at equal shot time. PX4's parameters are
flown as the vehicle has them (nothing is raised for the flight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wyfiwyg_cli.base.errors import ResultError
from wyfiwyg_cli.export.ardupilot_mission import TunedMission, search
from wyfiwyg_cli.export.waypoints import WaypointPlan
from wyfiwyg_cli.mission.px4_engine import Leg, Px4Params, StuckError, fly

ENGINE_NAME = "PX4's mission engine"


@dataclass(frozen=True)
class Px4Engine:
    """PX4's engine with the vehicle's parameters, for ardupilot_mission's fit and prediction."""

    params: Px4Params
    name: str = ENGINE_NAME

    def fly_plan(self, plan: WaypointPlan, speeds, holds, dt: float):
        """The mission flown from rest at the first waypoint (where the settle hold leaves it)."""
        w0 = plan.waypoints[0]
        legs = [Leg(w.position, float(s), float(h), math.radians(w.heading_deg))
                for w, s, h in zip(plan.waypoints[1:], speeds, holds, strict=True)]
        try:
            return fly(w0.position, legs, self.params, math.radians(w0.heading_deg), dt)
        except StuckError as exc:
            raise ResultError(f"{self.name} (as modelled) never reaches waypoint {exc.waypoint + 1} of the mission "
                              "fitted to it: fly --mode stream flies the plan itself") from None


def engine_for(vehicle_params: dict[str, float] | None = None, drag: float = 0.0) -> Px4Engine:
    """The engine with the vehicle's PX4 parameters (PX4's multicopter defaults for any missing) and
    the airframe's drag (the vehicle profile's)."""
    return Px4Engine(Px4Params.from_params(vehicle_params or {}, drag))


def tune(traj, tolerance_m: float = 1.0, tolerance_deg: float = 3.0, max_waypoints: int | None = None,
         vehicle_params: dict[str, float] | None = None, drag: float = 0.0, objects: list = (),
         widen: bool = True) -> TunedMission:
    """The waypoints, leg speeds and holds whose flight by PX4's engine comes closest to the plan's
    goals, and the prediction (ardupilot_mission.search, as ArduPilot's missions are fitted)."""
    return search(traj, engine_for(vehicle_params, drag), "px4", {}, tolerance_m, tolerance_deg, max_waypoints,
                  objects, widen)
