"""The camera's angles as each firmware's gimbal manager takes them while a stream flies.

ArduPilot takes GIMBAL_MANAGER_SET_PITCHYAW with roll, pitch and yaw locked: the camera's heading in
the earth frame (the mount pans by what the body's yaw trails its target).

PX4 (src/modules/gimbal of the firmware flown) differs in four ways, each seen on its SITL:
- its MAVLink receiver has no handler for GIMBAL_MANAGER_SET_PITCHYAW at all: it takes the angles
  as GIMBAL_MANAGER_SET_ATTITUDE's quaternion;
- it takes them only from its primary control, which nobody is until
  MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE names one (the sender itself, by system and component);
- an axis flagged as locked (earth frame) is moved only when PX4 stabilises that axis
  (MNT_DO_STAB: 0 none, 1 all, 2 yaw, 3 pitch; OutputBase::_calculate_angle_output): PX4 then
  subtracts the vehicle's Euler angle. A locked axis it does not stabilise keeps its last output
  for ever. So roll and pitch are locked exactly when PX4 stabilises them; with MNT_DO_STAB 0 (the
  default) the angles go as the body-frame angles of a gimbal that levels itself, the pitch as
  planned;
- the yaw is never locked (`GIMBAL_MANAGER_FLAGS_YAW_LOCK`, the earth-frame heading ArduPilot
  gets, is dropped), but sent from the nose: with MNT_DO_STAB 0 PX4 would freeze it, and where PX4
  stabilises it, it subtracts the two Euler yaws without wrapping and clamps the difference to
  +-MNT_RANGE_YAW/2: flown on SIH with MNT_DO_STAB 1, the orbit's camera turned away by up to 129 deg
  where its heading crossed 180 deg (10 deg rms);
- every output goes through a first-order filter of time constant MNT_TAU (0.3 s by default), which
  would put the camera 0.3 s behind the plan: the angles are sent that much ahead (plus half the
  stream's period, the hold between two setpoints): such a filter then puts them out about on time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.mission.legs import ahead
from wyfiwyg_cli.mission.mount import px4_levels

ROLL_LOCK, PITCH_LOCK, YAW_LOCK = 4, 8, 16  # GIMBAL_MANAGER_FLAGS
CMD_DO_GIMBAL_MANAGER_CONFIGURE = 1001
LEAVE_SECONDARY = -1.0
PX4_DEFAULT_TAU_S = 0.3  # MNT_TAU's default


@dataclass(frozen=True)
class GimbalStream:
    """What is sent with each setpoint: flags, and per setpoint the pitch (rad, + up) and the yaw (rad:
    the camera's heading with YAW_LOCK, else from the vehicle's nose)."""

    flags: int
    pitch: np.ndarray
    yaw: np.ndarray
    attitude: bool = False  # GIMBAL_MANAGER_SET_ATTITUDE (PX4), else SET_PITCHYAW

    def quaternions(self) -> np.ndarray:
        """(M, 4) [w, x, y, z] of roll 0, pitch, yaw (ZYX), as SET_ATTITUDE's q."""
        cy, sy = np.cos(self.yaw / 2), np.sin(self.yaw / 2)
        cp, sp = np.cos(self.pitch / 2), np.sin(self.pitch / 2)
        return np.column_stack([cy * cp, -sy * sp, cy * sp, sy * cp])

    def sender(self, link):
        """send(k): the k-th command to the vehicle."""
        mav, ts, tc = link.mav, link.target_system, link.target_component
        if self.attitude:
            q = self.quaternions().astype(float).tolist()
            return lambda k: mav.gimbal_manager_set_attitude_send(ts, tc, self.flags, 0, q[k], math.nan, math.nan,
                                                                  math.nan)
        pitch, yaw = self.pitch.tolist(), self.yaw.tolist()
        return lambda k: mav.gimbal_manager_set_pitchyaw_send(ts, tc, self.flags, 0, pitch[k], yaw[k], math.nan,
                                                              math.nan)


def _wrap(a):
    return (np.asarray(a, float) + math.pi) % (2 * math.pi) - math.pi


def ardupilot(sp) -> GimbalStream:
    return GimbalStream(ROLL_LOCK | PITCH_LOCK | YAW_LOCK, np.asarray(sp.gimbal_pitch_rad, float),
                        _wrap(sp.yaw + sp.gimbal_yaw_rad))


def px4(sp, stabilise: float | None, tau_s: float | None) -> GimbalStream:
    """The stream's angles for PX4's gimbal with MNT_DO_STAB `stabilise` and MNT_TAU `tau_s` (None:
    the firmware's defaults)."""
    roll_s, pitch_s = px4_levels(stabilise)
    flags = (ROLL_LOCK if roll_s else 0) | (PITCH_LOCK if pitch_s else 0)
    t = np.asarray(sp.t, float)
    period = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    lead = (PX4_DEFAULT_TAU_S if tau_s is None else max(float(tau_s), 0.0)) + period / 2
    yaw = np.asarray(sp.gimbal_yaw_rad, float)
    return GimbalStream(flags, ahead(t, np.asarray(sp.gimbal_pitch_rad, float), lead),
                        ahead(t, yaw, lead), attitude=True)


def for_stream(link, sp, capabilities: dict) -> GimbalStream:
    if link.firmware == "px4":
        return px4(sp, capabilities.get("MNT_DO_STAB"), capabilities.get("MNT_TAU"))
    return ardupilot(sp)


def take_control(link) -> str | None:
    """Make this link the primary control of the vehicle's gimbal manager (PX4 takes angles from no
    one else). None when acknowledged, else what went wrong, in words (the flight goes on: a camera
    that does not move is no danger)."""
    from wyfiwyg_cli.base.errors import LinkError
    from wyfiwyg_cli.mavlink.link import result_words

    params = (float(link.mav.srcSystem), float(link.mav.srcComponent), LEAVE_SECONDARY, LEAVE_SECONDARY, 0, 0, 0)
    try:
        result = link.command(CMD_DO_GIMBAL_MANAGER_CONFIGURE, params, timeout=0.5, retries=2,
                              what="DO_GIMBAL_MANAGER_CONFIGURE")
    except LinkError as exc:
        return f"{exc.message} (is the gimbal manager running? PX4: MNT_MODE_IN 4)"
    return None if result == 0 else f"the vehicle refused DO_GIMBAL_MANAGER_CONFIGURE: {result_words(result)}"
