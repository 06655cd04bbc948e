"""MAVLink parameter values as they travel in PARAM_VALUE and PARAM_SET's float field: PX4 packs its
integer parameters into it byte for byte (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE, as its
mavlink_parameters.cpp does); ArduPilot sends the number itself as a float. Shared by the link
(mavlink/state.py) and the .tlog reader (recordings/tlog.py).

The 32-bit integers whose bytes are a signalling NaN (-8 388 607 to -4 194 305, 2 139 095 041 to
2 143 289 343) do not survive: pymavlink hands the field over as a Python float, and CPython quiets
the NaN on the way. None of PX4 SITL's 917 parameters holds one."""

from __future__ import annotations

import struct

# MAV_PARAM_TYPE integer types -> struct code of their bytes.
INT_TYPES = {1: "<B", 2: "<b", 3: "<H", 4: "<h", 5: "<I", 6: "<i"}
REAL32 = 9


def from_wire(value: float, param_type: int, bytewise: bool) -> float:
    """The parameter's number from the float field of a PARAM_VALUE."""
    code = INT_TYPES.get(param_type)
    if code is None or not bytewise:
        return float(value)
    return float(struct.unpack_from(code, struct.pack("<f", value))[0])


def to_wire(value: float, param_type: int, bytewise: bool) -> float:
    """The float field of a PARAM_SET that carries the number."""
    code = INT_TYPES.get(param_type)
    if code is None or not bytewise:
        return float(value)
    return struct.unpack("<f", struct.pack(code, int(round(value))).ljust(4, b"\0"))[0]
