"""Starting an uploaded mission on PX4 from the ground: arm, then MISSION.

Seen on PX4 SITL: the navigator checks an uploaded mission some tens of milliseconds after the upload
(MISSION_CURRENT then reports its item count, mission_state 2 "not started"), and until then MISSION is
not available. A DO_SET_MODE sent in that gap was acknowledged twice, ACCEPTED and then, 8 ms later,
TEMPORARILY_REJECTED, with "Switching to Mission is currently not available": reading the first
answer only, fly took the mode as set and the watch found the vehicle in HOLD ("did not enter MISSION
within 3 s"). So the start waits for the checked mission, and reads the second answer of the mode
command, trying again for a few seconds while PX4 says not yet.
"""

from __future__ import annotations

MISSION_CHECK_S = 2.5  # wait this long for the vehicle to report the mission checked (it does at 1 Hz)
MISSION_STATE_NO_MISSION = 1


def _checked(total: int):
    def holds(msg) -> bool:
        return msg.total == total and getattr(msg, "mission_state", 0) != MISSION_STATE_NO_MISSION
    return holds


def wait_mission_checked(link, total: int, timeout: float = MISSION_CHECK_S) -> bool:
    """Whether the vehicle reports the `total` items of the uploaded mission as its mission (a PX4 too
    old to send MISSION_CURRENT's count is not waited for longer than `timeout`)."""
    seen = link.latest.get("MISSION_CURRENT")
    if seen is not None and _checked(total)(seen):
        return True
    return link.recv("MISSION_CURRENT", timeout, condition=_checked(total)) is not None


def start_mission(link, total: int, on_note=None) -> None:
    """Arm and enter MISSION once the mission is checked, each tried again while PX4 refuses it for now
    (mavlink/retry.py, which takes commander's verdict, PX4's second answer); LinkError in words when
    it keeps refusing."""
    from wyfiwyg_cli.mavlink import retry

    wait_mission_checked(link, total)
    retry.arm(link, on_note)
    retry.set_mode(link, "MISSION", on_note)
