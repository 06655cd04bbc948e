"""Parameter files: ArduPilot's, as Mission Planner, MAVProxy and SITL's --defaults write them (one
`NAME VALUE`, or `NAME,VALUE`, or `NAME<TAB>VALUE` a line, `#` comments), and PX4's as QGroundControl
saves them (`SYSID COMPID NAME VALUE TYPE` a line). Used to predict how a vehicle with those
parameters flies an exported mission."""

from __future__ import annotations

import math
import re

from wyfiwyg_cli.base.errors import InputError

_NAME = re.compile(r"^[A-Z][A-Z0-9_]{0,15}$")  # AP_Param names: at most 16 characters
MAX_BYTES = 4 << 20


def read_param_file(path) -> dict[str, float]:
    from wyfiwyg_cli.base.fileio import read_input

    data = read_input(path, "a parameter file", cap=MAX_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}:1:1: expected UTF-8 text ({exc.reason})") from None
    values: dict[str, float] = {}
    for line_no, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = re.split(r"[\s,]+", line)
        if len(parts) >= 4 and parts[0].isdigit() and parts[1].isdigit() and _NAME.match(parts[2]):
            parts = parts[2:]  # QGroundControl's PX4 file: system and component first
        if len(parts) < 2 or not _NAME.match(parts[0]):
            raise InputError(f"{path}:{line_no}:1: expected NAME VALUE (an ArduPilot parameter) or SYSID COMPID "
                             f"NAME VALUE TYPE (PX4's, as QGroundControl saves them), found {raw[:60]!r}")
        try:
            value = float(parts[1])
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            col = raw.find(parts[1]) + 1
            raise InputError(f"{path}:{line_no}:{col}: {parts[0]}: expected a number, found {parts[1][:60]!r}")
        values[parts[0]] = value
    return values
