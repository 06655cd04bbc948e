"""DJI WPML mission: a KMZ (zip) holding `wpmz/template.kml` and `wpmz/waylines.wpml`.

Straight legs (`useStraightLine` 1) passing through each waypoint; the heading moves smoothly between
the waypoints' angles the short way (`smoothTransition`, `followBadArc`), the gimbal pitch evenly
along each leg (`gimbalEvenlyRotate` between adjacent points), so the engine model of the waypoint
chooser holds. A waypoint's `waypointSpeed` is the speed of the leg leaving it. Heights are
relative to the take-off point (`relativeToStartPoint`). `flyToWaylineMode` "safely" climbs to
`takeOffSecurityHeight` (or the first waypoint's height, if higher) and flies level to the first
waypoint: over a terrain model that height crosses the ground by its clearance. The zip's timestamps
are fixed so that equal missions give equal files.
"""

from __future__ import annotations

import io
import zipfile

import numpy as np

from wyfiwyg_cli.base.geo import enu_to_geodetic, wrap_deg_180
from wyfiwyg_cli.export._text import xml_text
from wyfiwyg_cli.export.waypoints import WaypointPlan

WPML_NS = "http://www.dji.com/wpmz/1.0.2"
KML_NS = "http://www.opengis.net/kml/2.2"
FINISH_ACTIONS = {"hold": "noAction", "rtl": "goHome", "land": "autoLand"}
# Mavic 3 Enterprise and its wide camera: the commonest WPML aircraft; DJI Pilot re-targets on import.
DRONE_ENUM, DRONE_SUB_ENUM, PAYLOAD_ENUM = 77, 0, 66
MIN_SAFE_HEIGHT_M = 2.5
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def _mission_config(finish: str, safe_height: float, speed: float) -> str:
    return (
        "<wpml:missionConfig>"
        "<wpml:flyToWaylineMode>safely</wpml:flyToWaylineMode>"
        f"<wpml:finishAction>{finish}</wpml:finishAction>"
        "<wpml:exitOnRCLost>executeLostAction</wpml:exitOnRCLost>"
        "<wpml:executeRCLostAction>goBack</wpml:executeRCLostAction>"
        f"<wpml:takeOffSecurityHeight>{safe_height:.2f}</wpml:takeOffSecurityHeight>"
        f"<wpml:globalTransitionalSpeed>{speed:.2f}</wpml:globalTransitionalSpeed>"
        f"<wpml:droneInfo><wpml:droneEnumValue>{DRONE_ENUM}</wpml:droneEnumValue>"
        f"<wpml:droneSubEnumValue>{DRONE_SUB_ENUM}</wpml:droneSubEnumValue></wpml:droneInfo>"
        f"<wpml:payloadInfo><wpml:payloadEnumValue>{PAYLOAD_ENUM}</wpml:payloadEnumValue>"
        "<wpml:payloadPositionIndex>0</wpml:payloadPositionIndex></wpml:payloadInfo>"
        "</wpml:missionConfig>"
    )


def _action(action_id: int, func: str, params: str) -> str:
    return (f"<wpml:action><wpml:actionId>{action_id}</wpml:actionId>"
            f"<wpml:actionActuatorFunc>{func}</wpml:actionActuatorFunc>"
            f"<wpml:actionActuatorFuncParam>{params}</wpml:actionActuatorFuncParam></wpml:action>")


def _group(group_id: int, start: int, end: int, trigger: str, actions: list[tuple[str, str]]) -> str:
    body = "".join(_action(k, f, p) for k, (f, p) in enumerate(actions))
    return (f"<wpml:actionGroup><wpml:actionGroupId>{group_id}</wpml:actionGroupId>"
            f"<wpml:actionGroupStartIndex>{start}</wpml:actionGroupStartIndex>"
            f"<wpml:actionGroupEndIndex>{end}</wpml:actionGroupEndIndex>"
            "<wpml:actionGroupMode>sequence</wpml:actionGroupMode>"
            f"<wpml:actionTrigger><wpml:actionTriggerType>{trigger}</wpml:actionTriggerType></wpml:actionTrigger>"
            f"{body}</wpml:actionGroup>")


_PAYLOAD = "<wpml:payloadPositionIndex>0</wpml:payloadPositionIndex>"


# In the template every waypoint overrides the folder's globals with its own values.
_TEMPLATE_OVERRIDES = ("<wpml:useGlobalHeight>0</wpml:useGlobalHeight>"
                       "<wpml:useGlobalSpeed>0</wpml:useGlobalSpeed>"
                       "<wpml:useGlobalHeadingParam>0</wpml:useGlobalHeadingParam>"
                       "<wpml:useGlobalTurnParam>0</wpml:useGlobalTurnParam>")


def _placemarks(plan: WaypointPlan, origin, height_tag: str, video: bool) -> list[str]:
    wps = plan.waypoints
    enu = np.array([w.position for w in wps], dtype=float)
    lat, lon, _ = enu_to_geodetic(enu, origin)
    out = []
    group = 0
    for i, w in enumerate(wps):
        speed = wps[i + 1].speed if i + 1 < len(wps) else w.speed
        heading = float(wrap_deg_180(w.heading_deg))
        reach = []
        if video and i == 0:
            reach.append(("startRecord", _PAYLOAD))
        if w.hold_s > 0:
            reach.append(("hover", f"<wpml:hoverTime>{w.hold_s:.2f}</wpml:hoverTime>"))
        if video and i == len(wps) - 1:
            reach.append(("stopRecord", _PAYLOAD))
        groups = []
        if reach:
            groups.append(_group(group, i, i, "reachPoint", reach))
            group += 1
        if i + 1 < len(wps):
            pitch = float(np.clip(wps[i + 1].gimbal_pitch_deg, -90.0, 35.0))
            rotate = f"<wpml:gimbalPitchRotateAngle>{pitch:.2f}</wpml:gimbalPitchRotateAngle>{_PAYLOAD}"
            groups.append(_group(group, i, i + 1, "betweenAdjacentPoints", [("gimbalEvenlyRotate", rotate)]))
            group += 1
        out.append(
            "<Placemark>"
            f"<Point><coordinates>{lon[i]:.8f},{lat[i]:.8f}</coordinates></Point>"
            f"<wpml:index>{i}</wpml:index>"
            f"<wpml:{height_tag}>{enu[i, 2]:.2f}</wpml:{height_tag}>"
            f"{_TEMPLATE_OVERRIDES if height_tag == 'height' else ''}"
            f"<wpml:waypointSpeed>{speed:.2f}</wpml:waypointSpeed>"
            "<wpml:waypointHeadingParam><wpml:waypointHeadingMode>smoothTransition</wpml:waypointHeadingMode>"
            f"<wpml:waypointHeadingAngle>{heading:.2f}</wpml:waypointHeadingAngle>"
            "<wpml:waypointPoiPoint>0.000000,0.000000,0.000000</wpml:waypointPoiPoint>"
            "<wpml:waypointHeadingPathMode>followBadArc</wpml:waypointHeadingPathMode>"
            "</wpml:waypointHeadingParam>"
            "<wpml:waypointTurnParam>"
            "<wpml:waypointTurnMode>toPointAndPassWithContinuityCurvature</wpml:waypointTurnMode>"
            "<wpml:waypointTurnDampingDist>0</wpml:waypointTurnDampingDist></wpml:waypointTurnParam>"
            "<wpml:useStraightLine>1</wpml:useStraightLine>"
            f"<wpml:gimbalPitchAngle>{w.gimbal_pitch_deg:.2f}</wpml:gimbalPitchAngle>"
            f"{''.join(groups)}"
            "</Placemark>"
        )
    return out


def _document(body: str) -> str:
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="{KML_NS}" xmlns:wpml="{WPML_NS}">\n'
            f"<Document>\n{body}\n</Document>\n</kml>\n")


def wpml_files(
    plan: WaypointPlan, origin, name: str, end: str = "hold", video: bool = True, crossing: float | None = None
) -> dict[str, str]:
    """The KMZ's members: archive path -> XML text. `crossing` (m above the take-off point): the height
    the flight to the first waypoint must cross at (over the ground), its safe take-off height."""
    wps = plan.waypoints
    legs = [w.speed for w in wps[1:]] or [0.0]
    auto_speed = float(np.mean(legs))
    transit = max(max(legs), 1.0)
    safe = max(float(wps[0].position[2]), MIN_SAFE_HEIGHT_M, crossing if crossing is not None else -np.inf)
    config = _mission_config(FINISH_ACTIONS[end], safe, transit)
    distance = float(sum(np.linalg.norm(b.position - a.position) for a, b in zip(wps, wps[1:], strict=False)))
    duration = wps[-1].t + wps[-1].hold_s - wps[0].t
    template = _document("\n".join([
        f"<wpml:author>wyfiwyg</wpml:author><name>{xml_text(name)}</name>",
        config,
        "<Folder><wpml:templateType>waypoint</wpml:templateType><wpml:templateId>0</wpml:templateId>"
        "<wpml:waylineCoordinateSysParam><wpml:coordinateMode>WGS84</wpml:coordinateMode>"
        "<wpml:heightMode>relativeToStartPoint</wpml:heightMode></wpml:waylineCoordinateSysParam>"
        f"<wpml:autoFlightSpeed>{auto_speed:.2f}</wpml:autoFlightSpeed>"
        "<wpml:gimbalPitchMode>usePointSetting</wpml:gimbalPitchMode>"
        f"<wpml:globalHeight>{float(wps[0].position[2]):.2f}</wpml:globalHeight>"
        "<wpml:globalWaypointTurnMode>toPointAndPassWithContinuityCurvature</wpml:globalWaypointTurnMode>"
        "<wpml:globalWaypointHeadingParam><wpml:waypointHeadingMode>smoothTransition</wpml:waypointHeadingMode>"
        "</wpml:globalWaypointHeadingParam>"
        "<wpml:globalUseStraightLine>1</wpml:globalUseStraightLine>",
        *_placemarks(plan, origin, "height", video),
        "</Folder>",
    ]))
    waylines = _document("\n".join([
        config,
        "<Folder><wpml:templateId>0</wpml:templateId>"
        "<wpml:executeHeightMode>relativeToStartPoint</wpml:executeHeightMode>"
        f"<wpml:waylineId>0</wpml:waylineId><wpml:distance>{distance:.2f}</wpml:distance>"
        f"<wpml:duration>{duration:.2f}</wpml:duration>"
        f"<wpml:autoFlightSpeed>{auto_speed:.2f}</wpml:autoFlightSpeed>",
        *_placemarks(plan, origin, "executeHeight", video),
        "</Folder>",
    ]))
    return {"wpmz/template.kml": template, "wpmz/waylines.wpml": waylines}


def dji_kmz(plan: WaypointPlan, origin, name: str, end: str = "hold", video: bool = True,
            crossing: float | None = None) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for path, text in wpml_files(plan, origin, name, end, video, crossing).items():
            info = zipfile.ZipInfo(path, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, text.encode("utf-8"))
    return buf.getvalue()
