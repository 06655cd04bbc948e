"""PX4's integer parameters in a .tlog: their bytes ride in PARAM_VALUE's float field
(base/mavparam.py, shared with the link), so the tlog reader decodes those of a PX4 autopilot
bytewise and an ArduPilot's as the plain floats they are."""

from __future__ import annotations

import os
import struct

from hypothesis import assume, given
from hypothesis import strategies as st

from wyfiwyg_cli.base import mavparam
from wyfiwyg_cli.recordings import tlog

RANGES = {1: (0, 255), 2: (-128, 127), 3: (0, 65535), 4: (-32768, 32767), 5: (0, 2**32 - 1), 6: (-(2**31), 2**31 - 1)}


def _signalling_nan(value: int, param_type: int) -> bool:
    """Bytes that are a signalling NaN as a float: a Python float quiets it (base/mavparam.py)."""
    bits = value & 0xFFFFFFFF if param_type in (5, 6) else 0
    return bits & 0x7F800000 == 0x7F800000 and bits & 0x007FFFFF and not bits & 0x00400000


@given(st.sampled_from(sorted(RANGES)).flatmap(lambda t: st.tuples(st.just(t), st.integers(*RANGES[t]))))
def test_integers_survive_the_float_field_bytewise(case):
    param_type, value = case
    assume(not _signalling_nan(value, param_type))
    wire = mavparam.to_wire(value, param_type, bytewise=True)
    assert mavparam.from_wire(wire, param_type, bytewise=True) == value


@given(st.floats(-1e6, 1e6, width=32))
def test_real32_and_ardupilot_values_are_the_number_itself(value):
    assert mavparam.from_wire(value, mavparam.REAL32, bytewise=True) == value
    assert mavparam.to_wire(value, 6, bytewise=False) == value
    assert mavparam.from_wire(value, 6, bytewise=False) == value


def test_the_signalling_nan_integers_are_the_ones_lost():
    lost = [v for v in (-8388607, -4194305, 2139095041, 2143289343)
            if mavparam.from_wire(mavparam.to_wire(v, 6, True), 6, True) != v]
    assert lost and all(_signalling_nan(v, 6) for v in lost)
    assert not _signalling_nan(-4194304, 6) and not _signalling_nan(-8388608, 6) and not _signalling_nan(-1, 6)


def _tlog(path, sources):
    """A .tlog of a heartbeat from each (system, autopilot) and then its NAV_RCL_ACT 2 (INT32), sent
    the way that firmware sends it."""
    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import common

    with open(path, "wb") as f:
        for k, (system, autopilot) in enumerate(sources):
            mav = common.MAVLink(None, srcSystem=system, srcComponent=1)
            value = mavparam.to_wire(2, 6, bytewise=autopilot == tlog.MAV_AUTOPILOT_PX4)
            for j, msg in enumerate((mav.heartbeat_encode(2, autopilot, 0, 0, 4),
                                     mav.param_value_encode(b"NAV_RCL_ACT", value, 6, 900, 1))):
                f.write(struct.pack(">Q", int((1.8e9 + k + j * 0.1) * 1e6)) + msg.pack(mav))


def test_a_px4_tlog_s_integer_parameters_are_decoded_bytewise(tmp_path):
    from pymavlink import mavutil

    path = tmp_path / "px4.tlog"
    _tlog(path, [(1, tlog.MAV_AUTOPILOT_PX4), (2, tlog.MAV_AUTOPILOT_ARDUPILOTMEGA)])
    log = mavutil.mavlogfile(str(path))
    values, px4 = [], set()
    while (m := log.recv_match(type=["HEARTBEAT", "PARAM_VALUE"])) is not None:
        if m.get_type() == "PARAM_VALUE":
            values.append(m)
        elif m.autopilot == tlog.MAV_AUTOPILOT_PX4:
            px4.add((m.get_srcSystem(), m.get_srcComponent()))
    assert values[0].param_value < 1e-40  # raw, PX4's 2 is the denormal its bytes make as a float
    assert tlog.parameters(values[:1], px4) == {"NAV_RCL_ACT": 2.0}
    assert tlog.parameters(values[1:], px4) == {"NAV_RCL_ACT": 2.0}  # ArduPilot's: the float 2.0 itself
