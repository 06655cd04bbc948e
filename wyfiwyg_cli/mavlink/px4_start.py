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

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError

CMD_ARM, CMD_DO_SET_MODE = 400, 176
MISSION_CHECK_S = 2.5  # wait this long for the vehicle to report the mission checked (it does at 1 Hz)
SECOND_ACK_S = 0.3  # PX4's second answer to DO_SET_MODE (8 to 12 ms after the first on SITL)
MODE_TRIES_S = 3.0  # how long a "temporarily rejected" MISSION is tried again
RETRY_S = 0.5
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


def start_mission(link, total: int) -> None:
    """Arm and enter MISSION; LinkError in words when PX4 keeps refusing it."""
    from wyfiwyg_cli.mavlink.link import result_words
    from wyfiwyg_cli.mavlink.modes import set_mode

    wait_mission_checked(link, total)
    link.require(CMD_ARM, (1,), what="arming")
    give_up = clock.monotonic() + MODE_TRIES_S
    while True:
        set_mode(link, "MISSION")
        second = link.recv("COMMAND_ACK", SECOND_ACK_S, condition=lambda m: m.command == CMD_DO_SET_MODE)
        if second is None or int(second.result) == 0:
            return
        if clock.monotonic() > give_up:
            text = link.latest.get("STATUSTEXT")
            raise LinkError(f"the vehicle refused the MISSION mode: {result_words(int(second.result))}"
                            + (f" ({text.text.strip()})" if text is not None else ""))
        clock.sleep(RETRY_S)
