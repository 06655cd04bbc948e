"""QGC WPL 110 text (Mission Planner, QGC, MAVProxy, mavros), ArduPilot conventions.

Line 0 is home in frame 0 (AMSL), marked current; the mission items follow from seq 1. Fields are
tab-separated, 12 per line; coordinates carry 8 decimals (1 mm) where pymavlink's own writer keeps 6.
"""

from __future__ import annotations

import math

from wyfiwyg_cli.mission.items import FRAME_GLOBAL, MissionItem

HEADER = "QGC WPL 110"
_NAV_WAYPOINT = 16


def _num(v: float) -> str:
    return "nan" if math.isnan(v) else f"{v:.8f}"


def wpl_text(items: list[MissionItem], origin) -> str:
    home = MissionItem(_NAV_WAYPOINT, FRAME_GLOBAL, x=origin.lat, y=origin.lon, z=origin.alt)
    lines = [HEADER]
    for seq, item in enumerate([home, *items]):
        fields = [str(seq), "1" if seq == 0 else "0", str(item.frame), str(item.command)]
        fields += [_num(p) for p in (*item.params, item.x, item.y, item.z)]
        fields.append("1" if item.autocontinue else "0")
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"
