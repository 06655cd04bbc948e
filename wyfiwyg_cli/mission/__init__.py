"""The flight around and through the shot as an autopilot flies it, without a link: mission items and
commands (`items`), the take-off and approach route over keep-out objects and its RTL checks
(`route`), setpoint legs (`legs`), the gimbal mount's geometry (`mount`), and a model of ArduPilot's
waypoint engine, AC_WPNav and SCurve (`ardupilot_engine`). Shared by the exports and the flight."""
