"""PX4 ULog (.ulg) through pyulog. Positions from vehicle_local_position (NED metres from the EKF
origin ref_lat/ref_lon/ref_alt, the take-off point) or else vehicle_global_position; the body from
vehicle_attitude (roll and pitch too: a stabilised gimbal's body-frame angles are composed with them).
The camera from gimbal_device_attitude_status (flags as in MAVLink: roll and pitch to the horizon, yaw
in the earth frame or from the vehicle's heading) where it is logged, which it is not among PX4's
default topics (src/modules/logger/logged_topics.cpp); else from gimbal_controls, what PX4 commanded
an AUX gimbal (see MNT_DEFAULTS), logged by default at 5 Hz."""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.base.projection import from_north_east
from wyfiwyg_cli.mission.mount import px4_levels
from wyfiwyg_cli.recordings.angles import (
    BODY,
    HEADING,
    Attitude,
    Gimbal,
    body_attitude,
    camera_angles,
    flag_frames,
    joint_quaternion,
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
# PX4's gimbal with an AUX output (MNT_MODE_OUT 0) logs no attitude, only gimbal_controls: the angles
# it commanded after its filter, each scaled to [-1, 1] by its range (OutputRC::anglesMappedToOutput).
# PX4 stabilises them itself (subtracting the vehicle's attitude: body-frame angles) where MNT_DO_STAB
# says so for the pitch, else they are a self-levelling gimbal's: pitch to the horizon, yaw from the nose.
MNT_DEFAULTS = {"MNT_RANGE_ROLL": 90.0, "MNT_MIN_PITCH": -45.0, "MNT_MAX_PITCH": 45.0, "MNT_RANGE_YAW": 360.0,
                "MNT_DO_STAB": 0}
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


def _ekf_frame(local: dict, notes: list[str]) -> tuple[np.ndarray, Origin | None]:
    """ENU positions in the frame of the first EKF global origin that is set, and that origin. PX4
    writes NaN (or, in older versions, 0, 0) as ref_lat/ref_lon until it has one; an indoor flight
    never does. Its x, y are its own projection of the position about the origin (an azimuthal
    equidistant one on a 6371 km sphere: base/projection.py), not metres on WGS84: read as such they
    put the hillside flight 1.75 m east of its global position 750 m out (0.23 % at 35 deg south)."""
    ned = np.column_stack([local["x"], local["y"], local["z"]]).astype(float)
    ref = np.column_stack([local["ref_lat"], local["ref_lon"], local["ref_alt"]]).astype(float)
    valid = np.all(np.isfinite(ref), axis=1) & ((ref[:, 0] != 0) | (ref[:, 1] != 0))
    if not valid.any():
        notes.append("no EKF global origin in the log (an indoor flight?): local positions without an origin")
        return geo.ned_to_enu(ned), None
    origin = Origin(*(float(x) for x in ref[int(np.argmax(valid))]))
    moved = {tuple(r) for r in ref[valid].tolist()} - {(origin.lat, origin.lon, origin.alt)}
    if moved:
        notes.append(f"the EKF origin was reset {len(moved)} time(s): positions moved into the first one's frame")
    # Samples before the origin was set are taken in the first one's frame, as the vehicle was there.
    ref = np.where(valid[:, None], ref, [origin.lat, origin.lon, origin.alt])
    lat, lon = from_north_east(ned[:, :2], ref[:, 0], ref[:, 1], "px4")
    return np.asarray(geo.geodetic_to_enu(lat, lon, ref[:, 2] - ned[:, 2], origin), float), origin


def _params_at(log, when_us: float) -> dict:
    """The log's parameters as they stood at `when_us` (the changes logged before it applied)."""
    params = dict(log.initial_parameters)
    for t, name, value in log.changed_parameters:
        if t <= when_us:
            params[name] = value
    return params


def _commanded_gimbal(controls: dict, params: dict) -> Gimbal:
    """The angles PX4 commanded an AUX gimbal (see MNT_DEFAULTS), as a Gimbal in their frame: the joint
    angles of a yaw-roll-pitch gimbal (angles.joint_quaternion)."""
    p = {k: float(params.get(k, v)) for k, v in MNT_DEFAULTS.items()}
    c = [np.asarray(controls[f"control[{i}]"], float) for i in range(3)]
    roll = c[0] * np.radians(p["MNT_RANGE_ROLL"] / 2)
    pitch = np.where(c[1] >= 0, c[1] * np.radians(p["MNT_MAX_PITCH"]), -c[1] * np.radians(p["MNT_MIN_PITCH"]))
    yaw = c[2] * np.radians(p["MNT_RANGE_YAW"] / 2)
    frame = BODY if px4_levels(p["MNT_DO_STAB"])[1] else HEADING
    return Gimbal(controls["timestamp"] * 1e-6, joint_quaternion(yaw, pitch, roll), np.full(len(yaw), frame),
                  what=f"what PX4 commanded its gimbal (gimbal_controls, MNT_DO_STAB {int(p['MNT_DO_STAB'])})")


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
        enu, origin = _ekf_frame(local, notes)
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
    gim = data.get("gimbal_device_attitude_status")
    if gim is not None and len(gim["timestamp"]):
        gimbal = Gimbal(gim["timestamp"] * 1e-6, _quat(gim), flag_frames(gim["device_flags"]))
    controls = data.get("gimbal_controls")
    if gimbal is None and controls is not None and len(controls["timestamp"]):
        gimbal = _commanded_gimbal(controls, _params_at(log, float(np.median(controls["timestamp"]))))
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
