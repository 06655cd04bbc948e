"""Litchi mission CSV (46 columns, the layout Litchi Hub imports).

A waypoint's speed and rotation direction apply to the leg leaving it (Litchi's convention; speed 0
would mean "cruise speed", so a leg is never written slower than 0.01 m/s). The gimbal interpolates
between waypoints (gimbalmode 2); altitudes are relative to the take-off point (altitudemode 0).
Recording starts at the first waypoint and stops at the last; a hold becomes a "stay" action.
"""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base.geo import enu_to_geodetic, wrap_deg_180, wrap_deg_360
from wyfiwyg_cli.export.waypoints import WaypointPlan

MAX_WAYPOINTS = 99  # Litchi Hub's import limit
ACTION_SLOTS = 15
HEADER = (
    ["latitude", "longitude", "altitude(m)", "heading(deg)", "curvesize(m)", "rotationdir", "gimbalmode",
     "gimbalpitchangle"]
    + [f"{kind}{i}" for i in range(1, ACTION_SLOTS + 1) for kind in ("actiontype", "actionparam")]
    + ["altitudemode", "speed(m/s)", "poi_latitude", "poi_longitude", "poi_altitude(m)", "poi_altitudemode",
       "photo_timeinterval", "photo_distinterval"]
)
ACTION_STAY, ACTION_START_RECORDING, ACTION_STOP_RECORDING = 0, 2, 3
GIMBAL_INTERPOLATE = 2
ROTATE_CW, ROTATE_CCW = 0, 1
MIN_SPEED = 0.01
# DJI waypoint missions, which Litchi flies (DJI Mobile SDK DJIWaypointMission / DJIWaypoint).
MIN_WAYPOINTS = 2
MIN_SPACING_M = 0.5
MAX_SPEED = 15.0


def limit_problems(plan: WaypointPlan) -> list[str]:
    """Why a DJI waypoint mission cannot fly these waypoints as planned (empty when it can)."""
    wps = plan.waypoints
    problems = []
    if len(wps) < MIN_WAYPOINTS:
        problems.append(f"{len(wps)} waypoint (a hover in place); DJI waypoint missions need at least "
                        f"{MIN_WAYPOINTS} waypoints {MIN_SPACING_M:g} m apart")
    pos = np.array([w.position for w in wps], dtype=float)
    gaps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    close = np.flatnonzero(gaps < MIN_SPACING_M)
    if len(close):
        problems.append(f"{len(close)} pair(s) of adjacent waypoints closer than {MIN_SPACING_M:g} m (first: "
                        f"waypoints {close[0]} and {close[0] + 1}, {gaps[close[0]]:.2f} m; a turn or tilt in "
                        "place), which DJI waypoint missions refuse and cannot time")
    fast = max((w.speed for w in wps), default=0.0)
    if fast > MAX_SPEED:
        problems.append(f"a leg at {fast:.2f} m/s, above the {MAX_SPEED:g} m/s of DJI waypoint missions")
    return problems


def _actions(i: int, count: int, hold_s: float, video: bool) -> list[tuple[int, int]]:
    acts = []
    if video and i == 0:
        acts.append((ACTION_START_RECORDING, 0))
    if hold_s > 0:
        acts.append((ACTION_STAY, int(round(hold_s * 1000))))
    if video and i == count - 1:
        acts.append((ACTION_STOP_RECORDING, 0))
    return acts + [(-1, 0)] * (ACTION_SLOTS - len(acts))


def litchi_csv(plan: WaypointPlan, origin, video: bool = True) -> str:
    wps = plan.waypoints
    enu = np.array([w.position for w in wps], dtype=float)
    lat, lon, _ = enu_to_geodetic(enu, origin)
    heads = np.array([w.heading_deg for w in wps])
    turn = np.append(wrap_deg_180(np.diff(heads)), 0.0)
    rows = [",".join(HEADER)]
    for i, w in enumerate(wps):
        speed = max(wps[i + 1].speed, MIN_SPEED) if i + 1 < len(wps) else 0.0
        heading = float(wrap_deg_360(heads[i]))
        rotation = ROTATE_CCW if turn[i] < 0 else ROTATE_CW
        fields = [f"{lat[i]:.8f}", f"{lon[i]:.8f}", f"{enu[i, 2]:.2f}", f"{heading:.2f}", "0", str(rotation),
                  str(GIMBAL_INTERPOLATE), f"{np.clip(w.gimbal_pitch_deg, -90.0, 30.0):.2f}"]
        for kind, param in _actions(i, len(wps), w.hold_s, video):
            fields += [str(kind), str(param)]
        fields += ["0", f"{speed:.2f}", "0", "0", "0", "0", "-1", "-1"]
        rows.append(",".join(fields))
    return "\n".join(rows) + "\n"
