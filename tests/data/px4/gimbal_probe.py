"""Point PX4's gimbal, on the ground, at known angles: what its ULog then says it commanded is what
the ULog reader must read back (tests/e2e/test_px4_logs.py). Run next to a fresh PX4 SITL (trim.py
does) with MNT_MODE_IN 4, MNT_MODE_OUT 0 and MNT_DO_STAB 1:

    python tests/data/px4/gimbal_probe.py [CONNECT]

It takes gimbal control (MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE naming itself primary: PX4 ignores a
GIMBAL_MANAGER_SET_ATTITUDE from anyone else), then sends each of SEGMENTS for HOLD_S at 10 Hz, pitch
locked to the horizon, yaw from the vehicle's nose.
"""

from __future__ import annotations

import math
import os
import sys
import time

# (pitch, yaw) deg, each held HOLD_S: the second pitch is beyond MNT_MIN_PITCH -45, where PX4 stops.
SEGMENTS = ((-30.0, 20.0), (-60.0, -40.0))
HOLD_S, SETTLE_S = 5.0, 2.0
SYSTEM, COMPONENT = 255, 190
CMD_DO_GIMBAL_MANAGER_CONFIGURE = 1001
ROLL_LOCK, PITCH_LOCK = 4, 8


def main(connect: str = "udpin:127.0.0.1:14550") -> int:
    os.environ["MAVLINK20"] = "1"  # the gimbal protocol v2 messages
    from pymavlink import mavutil
    from pymavlink.quaternion import QuaternionBase

    m = mavutil.mavlink_connection(connect, source_system=SYSTEM, source_component=COMPONENT)
    if m.wait_heartbeat(timeout=30) is None:
        print("no heartbeat from PX4", file=sys.stderr)
        return 1
    last_beat = 0.0

    def pump(seconds: float, send=None) -> None:
        nonlocal last_beat
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if time.monotonic() - last_beat > 1.0:  # a GCS heartbeat, as PX4 wants
                m.mav.heartbeat_send(6, 8, 0, 0, 4)
                last_beat = time.monotonic()
            if send:
                send()
            m.recv_match(blocking=True, timeout=0.1)

    pump(SETTLE_S)
    m.mav.command_long_send(1, 1, CMD_DO_GIMBAL_MANAGER_CONFIGURE, 0, SYSTEM, COMPONENT, -1, -1, 0, 0, 0)
    pump(1.0)
    for pitch, yaw in SEGMENTS:
        q = QuaternionBase([0.0, math.radians(pitch), math.radians(yaw)]).q
        pump(HOLD_S, lambda q=q: m.mav.gimbal_manager_set_attitude_send(1, 1, ROLL_LOCK | PITCH_LOCK, 0, q,
                                                                        math.nan, math.nan, math.nan))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
