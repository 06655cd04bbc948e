"""Watching a mission the autopilot flies: the safe abort applies to a mission as to a stream. From
MISSION_START until the last waypoint of the shot is reached, the vehicle must stay within the corridor
around the mission's path (take-off climb, then straight legs between the waypoints), keep sending
heartbeats and positions, and stay in its mission mode. Leaving the corridor or losing the link raises
(the caller holds); a pilot's mode change stops the watch without overriding the pilot. The end action
after the last waypoint is the autopilot's own.
"""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.export.mavlink_items import NAV_SCRIPT_TIME, NAV_WAYPOINT
from wyfiwyg_cli.mavlink.abort import CorridorExit, LinkLost, PilotTookOver
from wyfiwyg_cli.mavlink.modes import custom_mode, mode_name

MISSION_MODE = {"ardupilot": "AUTO", "px4": "MISSION"}
MODE_GRACE_S = 3.0  # time the vehicle gets to report its mission mode after MISSION_START
POSITION_FRESH_S = 0.5
# The mission may run this much longer than the plan (approach, engine speeds) before the watch gives up.
OVERRUN_FACTOR, OVERRUN_S = 2.0, 30.0


def mission_path(start_enu: np.ndarray, takeoff_up: float, waypoints, via=(), then=()) -> np.ndarray:
    """(K, 3) shot-ENU vertices of the path the engine flies: up from where the vehicle is, then the
    legs (through `via` before the first waypoint: the approach over keep-out objects), then `then`
    (the positions a script flies after the last waypoint)."""
    start = np.asarray(start_enu, float)
    climb = np.array([start[0], start[1], max(takeoff_up, start[2])])
    return np.vstack([start, climb, *np.reshape(via, (-1, 3)), [w.position for w in waypoints],
                      *np.reshape(then, (-1, 3))])


def distance_to_path(p: np.ndarray, path: np.ndarray) -> float:
    a, b = path[:-1], path[1:]
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    s = np.clip(np.sum((p - a) * ab, axis=1) / length2, 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + s[:, None] * ab - p, axis=1)))


def in_mission_mode(link) -> bool:
    """Whether the vehicle's last heartbeat says it flies its mission (True when unknown: be careful)."""
    if link.heartbeat is None or link.firmware not in MISSION_MODE:
        return True
    return link.heartbeat.custom_mode == custom_mode(link.firmware, MISSION_MODE[link.firmware])


def _why_not(link) -> str:
    """What the vehicle says instead: its mode and its last status text (PX4 names a refused mission
    there, and its heartbeat comes once a second, so a mode it left at once is never seen)."""
    words = ""
    if link.heartbeat is not None:
        words += f" (it is in {mode_name(link.firmware, link.heartbeat.custom_mode)}"
        text = link.latest.get("STATUSTEXT")
        words += f"; it said: {text.text.strip()})" if text is not None else ")"
    return words


def last_nav_seq(items) -> int:
    """The shot's last NAV item: its last waypoint, or the script that flies the shot on board."""
    return max(seq for seq, it in enumerate(items) if it.command in (NAV_WAYPOINT, NAV_SCRIPT_TIME))


def watch_mission(link, frame, path: np.ndarray, last_seq: int, expected_s: float, corridor_m: float,
                  link_timeout_s: float, progress=None) -> dict:
    """Watch until MISSION_ITEM_REACHED of `last_seq`. Raises LinkLost / CorridorExit / LinkError (the
    caller holds) or PilotTookOver. Returns what was seen."""
    mode = MISSION_MODE[link.firmware]
    expected_mode = custom_mode(link.firmware, mode)
    t0 = clock.monotonic()
    limit_s = OVERRUN_FACTOR * expected_s + OVERRUN_S
    in_mode = False
    max_dist = 0.0
    last_progress = -1.0
    while True:
        msg = link.recv("MISSION_ITEM_REACHED", 0.1)
        elapsed = clock.monotonic() - t0
        if msg is not None and msg.seq >= last_seq:
            return {"mission_s": round(elapsed, 3), "max_distance_to_plan_m": round(max_dist, 3)}
        link.send_gcs_heartbeat()
        silence = clock.monotonic() - link.last_heartbeat
        if silence > link_timeout_s:
            raise LinkLost(f"link lost: no heartbeat from the vehicle for {silence:.1f} s (limit "
                           f"{link_timeout_s:g} s) at t = {elapsed:.1f} s of the mission")
        if link.heartbeat is not None:
            now_mode = link.heartbeat.custom_mode
            if in_mode and now_mode != expected_mode:
                raise PilotTookOver(f"the vehicle left {mode} for {mode_name(link.firmware, now_mode)} at "
                                    f"t = {elapsed:.1f} s: someone else has control, watch stopped")
            in_mode = in_mode or now_mode == expected_mode
        if not in_mode and elapsed > MODE_GRACE_S:
            raise LinkError(f"the vehicle did not enter {mode} within {MODE_GRACE_S:g} s of MISSION_START"
                            + _why_not(link))
        position = link.latest.get("LOCAL_POSITION_NED")
        age = clock.monotonic() - link.received.get("LOCAL_POSITION_NED", t0)
        if age > link_timeout_s:
            raise LinkLost(f"no position from the vehicle for {age:.1f} s (limit {link_timeout_s:g} s): "
                           "cannot watch the corridor")
        dist = None
        if position is not None and age <= POSITION_FRESH_S:
            here = frame.from_local_ned(np.array([position.x, position.y, position.z]))
            dist = distance_to_path(here, path)
            max_dist = max(max_dist, dist)
            if dist > corridor_m:
                raise CorridorExit(f"the vehicle left the corridor: {dist:.1f} m from the mission path "
                                   f"(limit {corridor_m:g} m) at t = {elapsed:.1f} s of the mission")
        if elapsed > limit_s:
            raise LinkError(f"the mission has not reached its last waypoint after {elapsed:.0f} s "
                            f"(expected about {expected_s:.0f} s)")
        if progress is not None and elapsed - last_progress >= 1.0:
            last_progress = elapsed
            progress(elapsed, expected_s, "mission", dist)
