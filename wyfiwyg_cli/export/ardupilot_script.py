"""An ArduCopter mission that flies the plan on its own clock: the plan's setpoints, played on board.

A waypoint mission cannot carry time. AUTO's engine flies each leg as an s-curve of its own
(ardupilot_mission.py models it), so even with fitted leg speeds a mission misses the plan at equal
time by 1-5 m. ArduCopter's NAV_SCRIPT_TIME item hands AUTO's guided position controller to a Lua
script until the script says it is done, or the item's timeout runs out. That controller is the
one `fly --mode stream` feeds from the ground.

So the mission is: take-off, the approach, the plan's first pose (a stop to settle), video start,
one NAV_SCRIPT_TIME, video stop, the end action. The vehicle's SD card holds SCRIPT_NAME, a fixed
script shipped with this package, and DATA_NAME, the stream's setpoints (WGS84 positions, NED
velocities and accelerations), one row per 0.1 s. The script plays the rows on the autopilot's clock. No link is needed
once the mission has started. The item's timeout is the shot's duration plus TIMEOUT_MARGIN_S, so
a script that never runs costs the shot, not the vehicle: the item ends and the mission goes on
(shots longer than 245 s get no timeout: AP_Mission keeps it in a byte).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

import numpy as np

from wyfiwyg_cli.export.mavlink_items import NAV_SCRIPT_TIME
from wyfiwyg_cli.mission.items import FRAME_MISSION, MissionItem

SCRIPT_NAME = "wyfiwyg_shot.lua"
DATA_NAME = "wyfiwyg_shot.txt"
DATA_FORMAT = "wyfiwyg-setpoints 2"
FNV_BASIS, FNV_PRIME = 0x811C9DC5, 16777619  # 32-bit FNV-1a, the setpoint file's checksum
SCRIPT_COMMAND = 1  # NAV_SCRIPT_TIME's param1, which scripts use to tell items apart: ours is 1
TIMEOUT_MARGIN_S = 10.0
# The script checks a file 8 rows per 10 ms update (within ArduPilot's VM instruction budget per
# update): at boot, before it says "ready", and again as the item starts, while AUTO holds. Half that
# rate, for an autopilot busy with other scripts.
CHECK_ROWS_PER_S = 400.0
MAX_TIMEOUT_S = 255
SCRIPTING_PARAM = "SCR_ENABLE"
SCRIPT_WORDS = f"NAV_SCRIPT_TIME and {SCRIPT_NAME}"
SETPOINT_RATE_HZ = 10.0  # the rows' rate in an export (fly uses its --rate)
SD_CARD_README = f"""A mission that ArduCopter flies on board, on the plan's own clock (written by wyfiwyg).
1. Copy APM/scripts/{SCRIPT_NAME} and APM/scripts/{DATA_NAME} to the SD card's APM/scripts folder.
2. Set SCR_ENABLE 1 and reboot the autopilot (scripts start at boot).
3. Upload mission.waypoints (Mission Planner, QGroundControl) and fly it in AUTO. The vehicle says
   "wyfiwyg: shot ... ready" at boot when the script has read its setpoints.
"""


def script_text() -> str:
    return (resources.files("wyfiwyg_cli.export") / "lua" / SCRIPT_NAME).read_text(encoding="utf-8")


def checksum(data: bytes) -> str:
    """The 32-bit FNV-1a of `data` as 8 hex digits: what the script recomputes on board, byte for byte,
    in integer arithmetic alone (wyfiwyg_shot.lua's fnv_line)."""
    h = FNV_BASIS
    for b in data:
        h = ((h ^ b) * FNV_PRIME) & 0xFFFFFFFF
    return f"{h:08x}"


def data_text(sp, origin) -> tuple[str, str]:
    """(the setpoint file, its tag): `sp` (legs.Setpoints of the shot alone, from t = 0, shot ENU about
    `origin`). Positions are WGS84 (1e-7 deg, cm above sea level, as a mission item's), so the file
    does not depend on where the vehicle's EKF origin is: the script places each row in the vehicle's
    frame with ArduPilot's own Location math. The header holds the row count, the duration and the
    rows' peak speed (up to the next 0.1 m/s), which bounds how far a row may lie from the one before.
    The tag is the checksum of everything after it (the rest of the header and the rows): the mission
    item carries it, the script recomputes it before it flies, and reports it once it has read the file,
    so that `fly` knows the vehicle holds this shot."""
    from wyfiwyg_cli.base.geo import enu_to_geodetic, enu_to_ned, wrap_deg_180

    lat, lon, alt = enu_to_geodetic(sp.position, origin)
    where = np.column_stack([np.round(lat * 1e7), np.round(lon * 1e7), np.round(alt * 100.0)]).astype(np.int64)
    table = np.column_stack([sp.t, enu_to_ned(sp.velocity), enu_to_ned(sp.acceleration),
                             wrap_deg_180(np.degrees(sp.yaw)), np.degrees(sp.yaw_rate),
                             np.degrees(sp.gimbal_pitch_rad), np.degrees(sp.gimbal_yaw_rad)])
    fmt = "%.3f %d %d %d " + " ".join(["%.3f"] * 6 + ["%.2f"] * 4) + "\n"
    rows = "".join(fmt % (r[0], *w, *r[1:]) for r, w in zip(table, where, strict=True))
    peak = float(np.max(np.linalg.norm(sp.velocity, axis=1))) if len(table) else 0.0
    rest = f"{len(table)} {sp.duration:.3f} {max(np.ceil(peak * 10.0) / 10.0, 0.1):.1f}\n{rows}"
    tag = checksum(rest.encode())
    return f"{DATA_FORMAT} {tag} {rest}", tag


def tag_words(tag: str) -> tuple[int, int]:
    """The tag (8 hex digits) as the two signed 16-bit integers NAV_SCRIPT_TIME carries (its arg3, arg4)."""
    value = int(tag, 16)
    return tuple(((value >> shift & 0xFFFF) ^ 0x8000) - 0x8000 for shift in (16, 0))


def check_s(rows: int) -> float:
    """How long the script may take to check a file of `rows` setpoints (CHECK_ROWS_PER_S)."""
    return rows / CHECK_ROWS_PER_S


def script_item(duration_s: float, tag: str, rows: int = 0) -> MissionItem:
    """NAV_SCRIPT_TIME for our script: the shot's whole duration, the time the script takes to check
    its `rows` setpoints, and a margin to time out, and the setpoint file's tag, which the script
    checks the file against before it flies anything (a mission never flies another shot's setpoints,
    nor a damaged file). AP_Mission stores the timeout in a byte: a longer shot gets none (0), and only
    the script ends the item."""
    timeout = int(np.ceil(duration_s + TIMEOUT_MARGIN_S + check_s(rows)))
    timeout = timeout if timeout <= MAX_TIMEOUT_S else 0
    hi, lo = tag_words(tag)
    return MissionItem(NAV_SCRIPT_TIME, FRAME_MISSION, (float(SCRIPT_COMMAND), float(timeout), 0.0, 0.0), x=hi, y=lo)


def scripting_enabled(info) -> bool:
    """Whether the ArduPilot runs Lua scripts (SCR_ENABLE 1, read at boot). A dry run (no `info`)
    assumes it does, as `fly` sees to before it flies (mavlink/onboard.enable_scripting)."""
    return info is None or info.capabilities.get(SCRIPTING_PARAM, 0.0) >= 1.0


def start_plan(traj):
    """The mission's one waypoint: the plan's first pose, which the take-off and approach fly to and
    where the vehicle settles before the script starts (waypoints.WaypointPlan)."""
    from wyfiwyg_cli.export.waypoints import Waypoint, WaypointPlan

    first = traj.at_time(np.array([0.0]))
    waypoint = Waypoint(0.0, np.asarray(traj.position[0], float).copy(), 0.0,
                        float(np.degrees(first.heading_rad[0])), float(np.degrees(first.pitch_rad[0])))
    return WaypointPlan([waypoint], 0.0, 0.0, True)


def onboard_prediction(traj):
    """What the mission keeps of the plan before it flies: the setpoints are the plan's (the vehicle's
    tracking of them, centimetres to decimetres as in a stream, is not modelled), on the plan's clock."""
    from wyfiwyg_cli.export.ardupilot_mission import Prediction

    return Prediction(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, float(traj.duration), float(traj.duration), onboard=True)


@dataclass(frozen=True)
class OnboardShot:
    """What the vehicle plays: the setpoints, their file and its tag (for the mission item)."""

    setpoints: object  # legs.Setpoints of the shot, from t = 0
    data: str
    tag: str

    def zip(self, mission_wpl: str) -> bytes:
        """`export --format ardupilot-onboard`: the files laid out like the SD card, with the mission
        (QGC WPL, for Mission Planner or QGroundControl)."""
        import io
        import zipfile

        out = io.BytesIO()
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            for name, text in (("mission.waypoints", mission_wpl), (f"APM/scripts/{SCRIPT_NAME}", script_text()),
                               (f"APM/scripts/{DATA_NAME}", self.data), ("README.txt", SD_CARD_README)):
                info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))  # the same shot, the same bytes
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, text)
        return out.getvalue()


def onboard_shot(traj, origin, rate_hz: float = SETPOINT_RATE_HZ, servo_without_roll: bool = False,
                 drag: float = 0.0) -> OnboardShot:
    """The setpoints of `traj` at `rate_hz` and their file, the camera angles levelled (with the
    vehicle's `drag`) for a servo mount without a roll servo."""
    from wyfiwyg_cli.mission import legs, mount

    sp = legs.from_trajectory(traj, rate_hz)
    if servo_without_roll:
        sp = mount.levelled(sp, drag)
    return OnboardShot(sp, *data_text(sp, origin))
