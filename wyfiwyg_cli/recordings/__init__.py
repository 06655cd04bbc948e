"""Recorded camera flights ("virtual flights"): one reader per format, each returning a `Track`;
`load_recording` detects the format from the content, reads and cleans it into a `Recording`."""

from __future__ import annotations

import math

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.track import Recording, Track

# --format name -> what it is (the order is the order of detection).
FORMATS = {
    "ulog": "PX4 ULog (.ulg)",
    "dataflash": "ArduPilot DataFlash binary log (.bin)",
    "dataflash-text": "ArduPilot DataFlash text log (.log)",
    "tlog": "MAVLink telemetry log (.tlog)",
    "earth-studio": "Google Earth Studio 3D-tracking JSON",
    "litchi": "Litchi mission CSV (waypoints, no times)",
    "csv": "plain CSV t,east,north,up,heading[,pitch] in the shot format's conventions",
    "plan": "wyfiwyg plan file (*.plan.json)",
}

__all__ = ["FORMATS", "Recording", "Track", "detect_format", "load_recording", "read_track"]


def detect_format(path: str) -> str:
    from wyfiwyg_cli.base.fileio import read_input
    from wyfiwyg_cli.optimiser.planfile import is_plan_file
    from wyfiwyg_cli.recordings import dataflash, earth_studio, litchi, plain_csv, tlog, ulog

    head = read_input(path, "a flight log", limit=4096)
    if not head:
        raise InputError(f"{path}: the file is empty: expected a flight log")
    if is_plan_file(path):
        return "plan"
    if ulog.looks_like(head):
        return "ulog"
    if dataflash.looks_like_binary(head):
        return "dataflash"
    if tlog.looks_like(head):
        return "tlog"
    text = head.decode("utf-8-sig", errors="replace")
    for name, test in (
        ("dataflash-text", dataflash.looks_like_text),
        ("earth-studio", earth_studio.looks_like),
        ("litchi", litchi.looks_like),
        ("csv", plain_csv.looks_like),
    ):
        if test(text):
            return name
    raise InputError(
        f"{path}: unrecognised flight log format (expected one of: {', '.join(FORMATS)}); "
        "pass --format if it is one of them"
    )


def read_track(path: str, fmt: str | None = None, pitch_deg: float = 0.0) -> Track:
    """The raw samples of a log, in its format (detected when `fmt` is None)."""
    from wyfiwyg_cli.recordings import dataflash, earth_studio, litchi, plain_csv, plan_track, tlog, ulog

    path = str(path)
    if fmt is None:
        fmt = detect_format(path)
    elif fmt not in FORMATS:
        raise InputError(f"--format: expected one of {', '.join(FORMATS)}, found {fmt!r}")
    else:
        from wyfiwyg_cli.base.fileio import check_input

        check_input(path, "a flight log")
    pitch = math.radians(pitch_deg)
    readers = {
        "ulog": ulog.read,
        "dataflash": dataflash.read,
        "tlog": tlog.read,
        "earth-studio": earth_studio.read,
        "litchi": litchi.read,
        "csv": plain_csv.read,
        "plan": plan_track.read,
        "dataflash-text": lambda p, d: dataflash.read(p, d, text=True),
    }
    return readers[fmt](path, pitch)


def load_recording(
    path: str,
    fmt: str | None = None,
    origin: Origin | None = None,
    start: float | None = None,
    end: float | None = None,
    pitch_deg: float = 0.0,
) -> Recording:
    """Read and clean a recorded flight; positions in the frame of `origin` when given."""
    from wyfiwyg_cli.recordings.clean import prepare

    return prepare(read_track(path, fmt, pitch_deg), origin=origin, start=start, end=end)
