"""PX4 ULog (.ulg) through pyulog. Positions from vehicle_local_position (NED metres from the EKF
origin ref_lat/ref_lon/ref_alt, the take-off point) or else vehicle_global_position; the body from
vehicle_attitude. The camera, from what the log has of PX4's gimbal module (src/modules/gimbal):

- gimbal_device_attitude_status (flags as in MAVLink: roll and pitch to the horizon, yaw in the earth
  frame or from the vehicle's heading), where it is logged: not among PX4's default logged topics
  (src/modules/logger/logged_topics.cpp), so only with a logger_topics.txt that names it;
- else gimbal_controls, what the gimbal module commanded its AUX outputs (MNT_MODE_OUT 0), logged by
  default at 5 Hz: each axis in [-1, 1] of its range (output_rc.cpp, anglesMappedToOutput: pitch
  MNT_MIN_PITCH..MNT_MAX_PITCH, roll and yaw +-MNT_RANGE_ROLL/2 and +-MNT_RANGE_YAW/2, the log's own
  parameters), body-frame angles: with MNT_DO_STAB the vehicle's attitude is taken out of the
  earth-frame ones (output.cpp, _calculate_angle_output). Without MNT_DO_STAB an earth-frame
  (locked) angle is not passed to the outputs at all, which the angle source says."""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.angles import (
    BODY,
    Attitude,
    Gimbal,
    body_attitude,
    camera_angles,
    euler_quaternion,
    flag_frames,
)
from wyfiwyg_cli.recordings.textfile import library_chatter
from wyfiwyg_cli.recordings.track import Track

TOPICS = [
    "vehicle_local_position",
    "vehicle_global_position",
    "vehicle_attitude",
    "gimbal_device_attitude_status",
    "gimbal_controls",
]
# PX4's gimbal module's defaults (src/modules/gimbal/gimbal_params.yaml), for a log without them.
MOUNT_DEFAULTS = {"MNT_RANGE_ROLL": 90.0, "MNT_MIN_PITCH": -45.0, "MNT_MAX_PITCH": 45.0, "MNT_RANGE_YAW": 360.0,
                  "MNT_MODE_OUT": 0, "MNT_DO_STAB": 0}
MNT_DO_STAB = {0: "not stabilised", 1: "stabilised on all axes", 2: "yaw stabilised", 3: "pitch stabilised"}
MAGIC = b"ULog\x01\x12\x35"


def looks_like(head: bytes) -> bool:
    return head.startswith(MAGIC)


class _Fields(dict):
    """A topic's fields by name; one missing (a damaged format definition) is an input error."""

    def __init__(self, path: str, topic: str, data: dict) -> None:
        super().__init__(data)
        self.path, self.topic = path, topic

    def __missing__(self, key: str):
        raise InputError(
            f"{self.path}: {self.topic}: expected a field {key!r}, found {', '.join(self) or 'none'} "
            "(a damaged format definition?)"
        )


def _quat(data: dict) -> np.ndarray:
    return np.column_stack([data[f"q[{i}]"] for i in range(4)]).astype(float)


def _ekf_frame(local: dict, enu: np.ndarray, notes: list[str]) -> tuple[np.ndarray, Origin | None]:
    """Positions from the first EKF global origin that is set, and that origin: PX4 writes NaN (or,
    in older versions, 0, 0) as ref_lat/ref_lon until it has one; an indoor flight never does."""
    ref = np.column_stack([local["ref_lat"], local["ref_lon"], local["ref_alt"]]).astype(float)
    valid = np.all(np.isfinite(ref), axis=1) & ((ref[:, 0] != 0) | (ref[:, 1] != 0))
    if not valid.any():
        notes.append("no EKF global origin in the log (an indoor flight?): local positions without an origin")
        return enu, None
    origin = Origin(*(float(x) for x in ref[int(np.argmax(valid))]))
    moved = [r for r in np.unique(ref[valid], axis=0) if Origin(*map(float, r)) != origin]
    if moved:
        enu = enu.copy()
        notes.append(f"the EKF origin was reset {len(moved)} time(s): positions moved into the first one's frame")
    for r in moved:  # one conversion per reset, not per sample
        rows = np.all(ref == r, axis=1)
        enu[rows] = geo.geodetic_to_enu(*geo.enu_to_geodetic(enu[rows], Origin(*map(float, r))), origin)
    return enu, origin


def _aux_gimbal(aux: dict, params: dict) -> Gimbal:
    """The angles PX4's gimbal module commanded its AUX outputs, from gimbal_controls' [-1, 1]."""
    p = {**MOUNT_DEFAULTS, **{k: v for k, v in params.items() if k in MOUNT_DEFAULTS}}
    roll, pitch, yaw = (np.asarray(aux[f"control[{i}]"], float) for i in range(3))
    pitch_span = np.where(pitch >= 0, p["MNT_MAX_PITCH"], -p["MNT_MIN_PITCH"])
    angles = np.radians([roll * p["MNT_RANGE_ROLL"] / 2, pitch * pitch_span, yaw * p["MNT_RANGE_YAW"] / 2])
    stab = int(p["MNT_DO_STAB"])
    what = (f"PX4's commanded gimbal outputs (gimbal_controls, MNT_MODE_OUT {int(p['MNT_MODE_OUT'])}, MNT_DO_STAB "
            f"{stab}: {MNT_DO_STAB.get(stab, 'unknown')}"
            + ("; an earth-frame angle reaches the outputs only with MNT_DO_STAB" if stab == 0 else "") + ")")
    t = aux["timestamp"] * 1e-6
    return Gimbal(t, euler_quaternion(angles[2], angles[1], angles[0]), np.full(len(t), BODY), what)


def read(path: str, default_pitch: float) -> Track:
    from pyulog import ULog

    notes: list[str] = []
    try:
        with library_chatter(notes, "ULog"):
            log = ULog(path, TOPICS)
    except Exception as exc:  # noqa: BLE001 - pyulog raises bare exceptions of many kinds on bad files
        raise InputError(f"{path}: not a readable ULog file ({type(exc).__name__}: {exc})") from None
    data = {d.name: _Fields(path, d.name, d.data) for d in log.data_list if d.multi_id == 0}
    local, glob = data.get("vehicle_local_position"), data.get("vehicle_global_position")
    if local is not None and len(local["timestamp"]) and "ref_lat" in local:
        t = local["timestamp"] * 1e-6
        enu = geo.ned_to_enu(np.column_stack([local["x"], local["y"], local["z"]]))
        enu, origin = _ekf_frame(local, enu, notes)
        where = {"enu": enu}
    elif glob is not None and len(glob["timestamp"]):
        t = glob["timestamp"] * 1e-6
        geod = np.column_stack([glob["lat"], glob["lon"], glob["alt"]]).astype(float)
        origin = Origin(float(geod[0, 0]), float(geod[0, 1]), float(geod[0, 2]))
        where = {"geodetic": geod}
    else:
        raise InputError(
            f"{path}: no position messages (vehicle_local_position or vehicle_global_position) "
            "in this ULog file"
        )
    body = None
    att = data.get("vehicle_attitude")
    if att is not None and len(att["timestamp"]):
        body = body_attitude(att["timestamp"] * 1e-6, _quat(att))
    elif local is not None and "heading" in local:
        body = Attitude(local["timestamp"] * 1e-6, local["heading"].astype(float))
    gimbal = None
    gim, aux = data.get("gimbal_device_attitude_status"), data.get("gimbal_controls")
    if gim is not None and len(gim["timestamp"]):
        gimbal = Gimbal(gim["timestamp"] * 1e-6, _quat(gim), flag_frames(gim["device_flags"]),
                        "the gimbal (PX4's gimbal_device_attitude_status)")
    elif aux is not None and len(aux["timestamp"]):
        gimbal = _aux_gimbal(aux, log.initial_parameters)
    heading, pitch, source = camera_angles(t, default_pitch, body, gimbal)
    return Track(
        file=path,
        format="ulog",
        t=t,
        heading_rad=heading,
        pitch_rad=pitch,
        angle_source=source,
        origin=origin,
        vehicle_log=True,
        notes=notes,
        **where,
    )
