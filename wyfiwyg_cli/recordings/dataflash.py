"""ArduPilot DataFlash logs, binary (.bin: `A3 95 <type>` messages defined by FMT) and text (.log).
Positions from POS (GPS when there is none); the vehicle's attitude from ATT (Roll, Pitch, Yaw, deg);
the camera from MNT of the first mount (I = 0) and the mount type from the PARM message MNT1_TYPE.
Times: TimeUS since boot (TimeMS in older layouts).

MNT.Roll, Pitch and YawB (Yaw in older layouts) are the ZYX Euler angles of the mount backend's
get_attitude_quaternion(); YawE is only YawB + ATT.Yaw (libraries/AP_Mount/AP_Mount_Backend.cpp,
write_log). Their frame depends on the mount type (the table in `angles`): for the servo mount,
MNT1_TYPE 1, they are body-frame servo angles (MNT.Pitch = MNT.DPitch - ATT.Pitch, to 0.3 deg in
SITL), composed here with ATT into the camera's earth-frame attitude; for the other types roll and
pitch are to the horizon and the yaw is from the vehicle's heading. DPitch and the other D columns
are the commanded angles, not read."""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.angles import Attitude, Gimbal, ardupilot_mount, camera_angles, euler_quaternion
from wyfiwyg_cli.recordings.textfile import library_chatter
from wyfiwyg_cli.recordings.track import Track

# One list for every call: DFReader caches the type set of its first recv_match.
TYPES = ["POS", "GPS", "ATT", "MNT", "PARM"]
MAGIC = b"\xa3\x95\x80"


def looks_like_binary(head: bytes) -> bool:
    return head.startswith(MAGIC)


def looks_like_text(head: str) -> bool:
    return head.lstrip().startswith("FMT,")


class _Columns:
    """Columns of DataFlash messages as float arrays. A value that does not parse (pymavlink converts
    lazily, on access) is NaN, counted for one note; a column the format lacks is an input error
    (a damaged FMT) unless it has a default."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.damaged = 0

    def __call__(self, msgs: list, name: str, default: float | None = None) -> np.ndarray:
        names = msgs[0].get_fieldnames()
        if name not in names:
            if default is not None:
                return np.full(len(msgs), default)
            raise InputError(
                f"{self.path}: {msgs[0].get_type()}: expected a {name} column, found "
                f"{', '.join(names)} (a damaged format definition?)"
            )
        out = np.full(len(msgs), np.nan)
        for i, m in enumerate(msgs):
            try:
                out[i] = getattr(m, name)
            except (ValueError, TypeError):
                self.damaged += 1
        return out

    def parameters(self, msgs: list) -> dict[str, float]:
        """PARM messages by name (the last value of each)."""
        out = {}
        for m in msgs:
            try:
                out[str(m.Name)] = float(m.Value)
            except (AttributeError, ValueError, TypeError):
                self.damaged += 1
        return out

    def seconds(self, msgs: list) -> np.ndarray:
        """Times since boot: TimeUS, or TimeMS in older layouts."""
        names = msgs[0].get_fieldnames()
        if "TimeUS" not in names and "TimeMS" in names:
            return self(msgs, "TimeMS") * 1e-3
        return self(msgs, "TimeUS") * 1e-6


def read(path: str, default_pitch: float, text: bool = False) -> Track:
    from pymavlink import DFReader

    notes: list[str] = []
    rows: dict[str, list] = {k: [] for k in TYPES}
    try:
        with library_chatter(notes, "DataFlash"):
            log = DFReader.DFReader_text(path) if text else DFReader.DFReader_binary(path)
            while (msg := log.recv_match(type=TYPES)) is not None:
                rows[msg.get_type()].append(msg)
    except Exception as exc:  # noqa: BLE001 - DFReader raises bare Exception on damaged formats
        raise InputError(f"{path}: not a readable DataFlash log ({type(exc).__name__}: {exc})") from None
    fmt = "dataflash-text" if text else "dataflash"
    col = _Columns(path)
    pos = rows["POS"]
    if not pos and rows["GPS"]:
        gps = rows["GPS"]
        fixed = (col(gps, "Status", 3.0) >= 3) & (col(gps, "I", 0.0) == 0)
        pos = [m for m, ok in zip(gps, fixed, strict=True) if ok]
    if not pos:
        raise InputError(
            f"{path}: no position messages (POS or GPS with a fix) in this DataFlash log"
            f"{' (is it truncated?)' if not any(rows.values()) else ''}"
        )
    t = col.seconds(pos)
    geod = np.column_stack([col(pos, "Lat"), col(pos, "Lng"), col(pos, "Alt")])
    rel = col(pos, "RelHomeAlt") if "RelHomeAlt" in pos[0].get_fieldnames() else col(pos, "RelAlt", 0.0)
    body = None
    if att := rows["ATT"]:
        roll, pitch, yaw = (np.radians(col(att, k)) for k in ("Roll", "Pitch", "Yaw"))
        body = Attitude(col.seconds(att), yaw, roll, pitch)
    gimbal = None
    mnt = rows["MNT"]
    if mnt:
        mnt = [m for m, i in zip(mnt, col(mnt, "I", 0.0), strict=True) if i == 0]
    if mnt:
        yaw_b = col(mnt, "YawB" if "YawB" in mnt[0].get_fieldnames() else "Yaw", 0.0)
        q = euler_quaternion(np.radians(yaw_b), np.radians(col(mnt, "Pitch")), np.radians(col(mnt, "Roll", 0.0)))
        frame, what = ardupilot_mount(col.parameters(rows["PARM"]))
        gimbal = Gimbal(col.seconds(mnt), q, np.full(len(mnt), frame), what)
    if col.damaged:
        notes.append(f"{col.damaged} values that are not numbers (damaged data) read as missing")
    first = np.flatnonzero(np.all(np.isfinite(geod), axis=1) & np.isfinite(rel))
    if not len(first):
        raise InputError(f"{path}: no readable position in this DataFlash log (damaged data)")
    home = Origin(*(float(x) for x in geod[first[0]] - [0.0, 0.0, rel[first[0]]]))
    heading, pitch, source = camera_angles(t, default_pitch, body, gimbal)
    return Track(
        file=path,
        format=fmt,
        t=t,
        heading_rad=heading,
        pitch_rad=pitch,
        angle_source=source,
        geodetic=geod,
        origin=home,
        vehicle_log=True,
        notes=notes,
    )
