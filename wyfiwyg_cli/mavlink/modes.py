"""Flight modes by name per firmware, set with MAV_CMD_DO_SET_MODE (176)."""

from __future__ import annotations

from wyfiwyg_cli.base.errors import LinkError

CMD_DO_SET_MODE = 176
CUSTOM_MODE_ENABLED = 1

# ArduCopter custom_mode numbers; PX4 (main mode, sub mode) as pymavlink's px4_map has them.
MODES = {
    "ardupilot": {"AUTO": (3, 0), "GUIDED": (4, 0), "LOITER": (5, 0), "RTL": (6, 0), "LAND": (9, 0),
                  "BRAKE": (17, 0)},
    "px4": {"OFFBOARD": (6, 0), "HOLD": (4, 3), "MISSION": (4, 4), "RTL": (4, 5), "LAND": (4, 6)},
}
# What "hold" means per firmware, best first (BRAKE stops hard and needs no pilot input).
HOLD = {"ardupilot": ("BRAKE", "LOITER"), "px4": ("HOLD",)}
# The end of a shot holds in BRAKE too: LOITER follows the pilot's sticks, and without a pilot (a
# script, or SITL, whose throttle rests low) it sank at the descent rate the moment the shot ended.
END_MODES = {"ardupilot": {"hold": "BRAKE", "rtl": "RTL", "land": "LAND"},
             "px4": {"hold": "HOLD", "rtl": "RTL", "land": "LAND"}}
STREAM_MODE = {"ardupilot": "GUIDED", "px4": "OFFBOARD"}


def mode_params(firmware: str, name: str) -> tuple[float, float, float]:
    try:
        main, sub = MODES[firmware][name]
    except KeyError:
        raise LinkError(f"{firmware} has no {name} mode this tool knows") from None
    return (CUSTOM_MODE_ENABLED, main, sub)


def custom_mode(firmware: str, name: str) -> int:
    """The heartbeat's custom_mode for a mode (PX4 packs main mode in byte 2, sub mode in byte 3)."""
    _, main, sub = mode_params(firmware, name)
    return (main << 16) | (sub << 24) if firmware == "px4" else main


def mode_name(firmware: str, value: int) -> str:
    for name in MODES.get(firmware, {}):
        if custom_mode(firmware, name) == value:
            return name
    return f"custom mode {value}"


def set_mode(link, name: str, timeout: float = 1.0, retries: int = 3) -> None:
    """Command the mode and wait for its COMMAND_ACK; LinkError in words if refused or unanswered."""
    link.require(CMD_DO_SET_MODE, mode_params(link.firmware, name), timeout=timeout, retries=retries,
                 what=f"the {name} mode")
