"""A MAVLink mission item as the exporters and the uploader share it (MAV_CMD ids, MAV_FRAME ids)."""

from __future__ import annotations

from dataclasses import dataclass

# MAV_FRAME
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3

# MAV_AUTOPILOT, as QGC's firmwareType
FIRMWARE_ARDUPILOT = 3
FIRMWARE_PX4 = 12


@dataclass(frozen=True)
class MissionItem:
    command: int  # MAV_CMD
    frame: int  # MAV_FRAME (the float-message ids: 3 for relative-altitude positions, 2 for DO items)
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # p1..p4, NaN allowed
    x: float = 0.0  # latitude, degrees (0 for non-positional items)
    y: float = 0.0  # longitude, degrees
    z: float = 0.0  # altitude, metres (relative to home in frame 3)
    autocontinue: bool = True

    @property
    def is_positional(self) -> bool:
        return self.frame != FRAME_MISSION
