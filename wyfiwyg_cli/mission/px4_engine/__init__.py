"""Model of what PX4's MISSION makes of straight NAV_WAYPOINTs (multicopter), so that a mission can be
timed and fitted before it is flown, as ardupilot_engine does for ArduCopter.

Ported from PX4 (the commit flown on SITL, 254f4515e6):

- ``lib/motion_planning/VelocitySmoothing.cpp`` and ``PositionSmoothing.cpp``, with TrajMath's
  ``computeMaxSpeedFromDistance`` / ``computeMaxSpeedInWaypoint`` and TrajectoryConstraints'
  ``computeXYSpeedFromWaypoints``: the jerk-limited (MPC_JERK_AUTO) and acceleration-limited
  (MPC_ACC_HOR, MPC_ACC_UP_MAX / MPC_ACC_DOWN_MAX) setpoints towards the triplet, each leg at its
  cruise speed (DO_CHANGE_SPEED, else MPC_XY_CRUISE, at most MPC_XY_VEL_MAX), slowing before a
  waypoint to the speed of a circle tangent to both legs at the acceptance radius with
  MPC_XY_TRAJ_P x MPC_ACC_HOR sideways, and cutting towards an L1 point while turning;
- ``FlightTaskAuto.cpp``: the constraints per step and the yaw (HeadingSmoothing: each waypoint's
  yaw approached at MPC_YAWRAUTO_MAX with MPC_YAWRAUTO_ACC, from the moment it becomes current);
- ``navigator/mission.cpp`` and ``mission_block.cpp``: a waypoint is reached within its acceptance
  radius (param2, else NAV_ACC_RAD, 10 m by default) horizontally and NAV_MC_ALT_RAD vertically,
  with its yaw within MIS_YAW_ERR (MIS_YAW_TMT -1 waits for it); then its hold (param1); the next
  waypoint is current from then on. A waypoint with a hold, and the last one, is braked for (the
  triplet's next is invalid); otherwise the next waypoint shapes the corner.

Simplifications: the vehicle tracks the setpoints exactly (so MPC_XY_ERR_MAX's time stretch is 1),
the DO items between waypoints take no time, no weathervane, no ROI, no terrain, altitudes in the
shot's frame. Public frame: ENU metres; inside, NED as PX4.
"""

from wyfiwyg_cli.mission.px4_engine.flight import Leg, Px4Flight, StuckError, fly
from wyfiwyg_cli.mission.px4_engine.params import Px4Params

__all__ = ["Leg", "Px4Flight", "Px4Params", "StuckError", "fly"]
