"""QGroundControl .plan JSON (file format version 1, mission version 2, geoFence version 2).

Strict JSON: NaN parameters are written as null, as QGC itself writes them. The shot's fence becomes
an inclusion polygon (QGC winds them clockwise; ours are counter-clockwise in ENU), `max_distance`
an inclusion circle around the origin. QGC's fence has no altitude band, so the band is carried in
`geoFence.altitudeBand` (relative to home), which QGC ignores and our own tools read.
"""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base.fileio import dumps_strict_json
from wyfiwyg_cli.base.geo import enu_to_geodetic
from wyfiwyg_cli.mission.items import FIRMWARE_ARDUPILOT, FIRMWARE_PX4, MissionItem

MAV_TYPE_QUADROTOR = 2
ALTITUDE_MODE_RELATIVE = 1
_FIRMWARE_TYPE = {"ardupilot": FIRMWARE_ARDUPILOT, "px4": FIRMWARE_PX4}


def _r(v: float, digits: int) -> float:
    return round(float(v), digits)


def _item(seq: int, item: MissionItem) -> dict:
    return {
        "autoContinue": bool(item.autocontinue),
        "command": int(item.command),
        "doJumpId": seq,
        "frame": int(item.frame),
        "params": [_r(p, 6) for p in item.params] + [_r(item.x, 8), _r(item.y, 8), _r(item.z, 3)],
        "type": "SimpleItem",
    }


def geofence(limits, origin) -> dict:
    """QGC's geoFence section for a shot's limits (empty lists when the shot has none)."""
    fence: dict = {"circles": [], "polygons": [], "version": 2}
    if limits is None:
        return fence
    if limits.fence is not None:
        ring = np.asarray(limits.fence, float)[::-1]
        lat, lon, _ = enu_to_geodetic(np.column_stack([ring, np.zeros(len(ring))]), origin)
        polygon = [[_r(a, 8), _r(b, 8)] for a, b in zip(lat, lon, strict=True)]
        fence["polygons"].append({"inclusion": True, "polygon": polygon, "version": 1})
    if limits.max_distance is not None:
        fence["circles"].append({"circle": {"center": [_r(origin.lat, 8), _r(origin.lon, 8)],
                                            "radius": float(limits.max_distance)},
                                 "inclusion": True, "version": 1})
    fence["altitudeBand"] = {"min": float(limits.min_altitude), "max": float(limits.max_altitude),
                             "reference": "home"}
    return fence


def qgc_plan(items: list[MissionItem], origin, firmware: str, limits=None, cruise_speed: float = 5.0) -> str:
    doc = {
        "fileType": "Plan",
        "geoFence": geofence(limits, origin),
        "groundStation": "wyfiwyg",
        "mission": {
            "cruiseSpeed": _r(cruise_speed, 3),
            "firmwareType": _FIRMWARE_TYPE[firmware],
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": _r(cruise_speed, 3),
            "items": [_item(seq, it) for seq, it in enumerate(items, start=1)],
            "plannedHomePosition": [_r(origin.lat, 8), _r(origin.lon, 8), _r(origin.alt, 3)],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return dumps_strict_json(doc, indent=4) + "\n"
