"""Streaming a timed trajectory: SET_POSITION_TARGET_LOCAL_NED with position, velocity, acceleration,
yaw and yaw rate (type_mask 0: ArduCopter's PosVelAccel controller, PX4's feed-forward; with the yaw
alone ArduCopter's GUIDED holds the yaw rate at 0 and lags every turn, ModeGuided::set_yaw_state_rad),
gimbal angles with
GIMBAL_MANAGER_SET_PITCHYAW, in GUIDED (ArduPilot) or OFFBOARD (PX4, only once setpoints stream).

Every setpoint is computed up front (vectorised); the loop only sends on schedule and listens. A
late tick is skipped rather than sent late, so the vehicle is always told where the plan is now.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.base.geo import enu_to_ned
from wyfiwyg_cli.mavlink import gimbal
from wyfiwyg_cli.mavlink.abort import CorridorExit, LinkLost, PilotTookOver
from wyfiwyg_cli.mavlink.link import result_words
from wyfiwyg_cli.mavlink.modes import (
    CMD_DO_SET_MODE,
    END_MODES,
    STREAM_MODE,
    custom_mode,
    mode_name,
    mode_params,
    set_mode,
)
from wyfiwyg_cli.mavlink.state import VehicleFrame, VehicleInfo, current_position
from wyfiwyg_cli.mission import legs, mount

TYPE_MASK_POS_VEL_ACC_YAW_RATE = 0
FRAME_LOCAL_NED = 1
CMD_TAKEOFF = 22
SETTLE_S = 1.5  # PX4 engages OFFBOARD only after more than 1 s of setpoints
END_SETTLE_S = 1.5
PX4_TILT_LAG_S = 0.25  # 1 / MC_ROLL_P's default 4
MIN_TAKEOFF_ALT_M = 2.5
POSITION_FRESH_S = 0.5


@dataclass
class StreamReport:
    sent: int
    skipped: int
    duration_s: float
    rate_hz: float
    max_distance_m: float  # largest distance between the vehicle and the plan while streaming
    lateness_ms: float  # largest delay of a sent setpoint behind its schedule
    gimbal_problem: str | None = None  # why the gimbal may not take the angles (PX4: not its primary control)

    def as_dict(self) -> dict:
        said = {"gimbal_problem": self.gimbal_problem} if self.gimbal_problem else {}
        return {**said, "setpoints_sent": self.sent, "setpoints_skipped": self.skipped,
                "stream_s": round(self.duration_s, 3), "achieved_rate_hz": round(self.rate_hz, 3),
                "max_distance_to_plan_m": round(self.max_distance_m, 3),
                "max_lateness_ms": round(self.lateness_ms, 1)}


@dataclass(frozen=True)
class VehicleFeed:
    """What the stream feeds forward for the vehicle flown, where its firmware's controller has no term
    for it (PX4's MulticopterPositionControl: position and velocity feedback on top of the acceleration
    set, which its attitude loop then tilts to):
    - the linear drag (1/s, the profile's), added to the acceleration set, in all three axes: the
      velocity integrator alone held the drag of PX4 SIH (SIH_KDV / SIH_MASS, 1/s, three-dimensional)
      and the vehicle trailed its target by 0.25 s (ArduPilot gets the horizontal drag as PSC_VELXY_FF);
    - the attitude loop's lag, a first-order one of time constant 1/MC_ROLL_P (PX4's attitude control
      is proportional on the angle; 0.25 s by default, 0.23 s measured on SIH between
      vehicle_attitude_setpoint and vehicle_attitude): the horizontal acceleration is sent that much
      ahead (legs.ahead), so that the tilt, and with it the acceleration, comes on time;
    - the hold between two setpoints: PX4 flies the last one it got until the next comes (ArduPilot's
      GUIDED moves its target on with the velocity sent), so everything is sent half a period ahead,
      the middle of the time it stands for; at 10 Hz and 7 m/s the vehicle trailed by 0.35 m without;
    - the capabilities the gimbal commands depend on (VehicleInfo.capabilities)."""

    drag: float = 0.0
    tilt_lag_s: float = 0.0
    capabilities: dict = field(default_factory=dict)
    held: bool = False

    @classmethod
    def px4(cls, drag: float, capabilities: dict) -> VehicleFeed:
        gains = [capabilities[k] for k in ("MC_ROLL_P", "MC_PITCH_P") if capabilities.get(k, 0) > 0]
        lag = 1.0 / float(np.mean(gains)) if gains else PX4_TILT_LAG_S
        return cls(drag, lag, capabilities, held=True)

    def motion(self, sp: legs.Setpoints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration (ENU) to command for the setpoints' motion."""
        hold = 0.5 * float(np.median(np.diff(sp.t))) if self.held and len(sp.t) > 1 else 0.0
        acc = sp.acceleration + self.drag * sp.velocity
        acc[:, :2] = legs.ahead(sp.t, acc[:, :2], self.tilt_lag_s + hold)
        acc[:, 2] = legs.ahead(sp.t, acc[:, 2], hold)
        return legs.ahead(sp.t, sp.position, hold), legs.ahead(sp.t, sp.velocity, hold), acc


class VehicleTime:
    """The vehicle's own clock, which a stream keeps: the plan's timing is what the vehicle must see. A
    simulator need not run at real time: PX4 SIH on this project's 2-core machines ran at 0.990-0.994 of
    it (time_boot_ms against the tlog's wall clock), and a wall-clock stream of the 62 s orbit then
    reached it 0.6 s early, 1.2 m ahead and behind at 4 m/s once the start is fitted. The vehicle's time
    is read from the time_boot_ms of its latest position or attitude, moved on by the wall clock since
    it came; never backwards; on the wall clock alone while the vehicle says no time (over a second)."""

    KINDS = ("ATTITUDE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT")
    STALE_S = 1.0

    def __init__(self, link):
        self.link = link
        self.elapsed_s = 0.0
        self.last_mono = clock.monotonic()
        self.last_vehicle = self._vehicle_now()

    def _vehicle_now(self) -> float | None:
        mono = clock.monotonic()
        best = None
        for kind in self.KINDS:
            msg, at = self.link.latest.get(kind), self.link.received.get(kind)
            if msg is None or at is None or mono - at > self.STALE_S or getattr(msg, "time_boot_ms", 0) <= 0:
                continue
            if best is None or at > best[1]:
                best = (msg.time_boot_ms / 1000.0, at)
        return None if best is None else best[0] + (mono - best[1])

    def elapsed(self) -> float:
        """Seconds since the stream started, in the vehicle's time."""
        mono = clock.monotonic()
        vehicle = self._vehicle_now()
        last = self.last_vehicle
        if vehicle is not None and last is not None and vehicle > last - self.STALE_S:
            self.elapsed_s += max(vehicle - last, 0.0)  # a late message may put it a little back
            self.last_vehicle = max(vehicle, last)
        else:  # no time from the vehicle (yet, or any more), or a new one (it rebooted): the wall clock
            self.elapsed_s += mono - self.last_mono
            self.last_vehicle = vehicle
        self.last_mono = mono
        return self.elapsed_s


@dataclass(frozen=True)
class StreamOptions:
    rate_hz: float = 10.0
    corridor_m: float = 5.0
    link_timeout_s: float = 3.0
    end: str = "hold"
    arm: bool = False
    gimbal: bool = True  # False (--gimbal none): no gimbal commands


def wrap_pi(a):
    return (np.asarray(a, float) + math.pi) % (2 * math.pi) - math.pi


def stream(link, sp: legs.Setpoints, frame: VehicleFrame, options: StreamOptions, progress=None,
           on_tick=None, mode: str | None = None, until=None, vehicle: VehicleFeed | None = None) -> StreamReport:
    """Send `sp` on its own clock (or until `until()` is true). Raises LinkLost / CorridorExit (the
    caller holds), or PilotTookOver when the vehicle leaves `mode` after having reported it."""
    vehicle = vehicle or VehicleFeed()
    expected = custom_mode(link.firmware, mode) if mode is not None else None
    in_mode = False
    where, velocity, acceleration = vehicle.motion(sp)
    ned = frame.to_local_ned(where)
    vel, acc = enu_to_ned(velocity), enu_to_ned(acceleration)
    yaw, yaw_rate = wrap_pi(sp.yaw), sp.yaw_rate
    send_gimbal = gimbal.for_stream(link, sp, vehicle.capabilities).sender(link) if options.gimbal else None
    period = float(np.median(np.diff(sp.t))) if len(sp.t) > 1 else 1.0 / options.rate_hz
    window = max(1, int(round(1.0 / period)))  # the vehicle may lag the plan by up to a second
    mav, ts, tc = link.mav, link.target_system, link.target_component
    sent = skipped = 0
    max_dist = lateness = 0.0
    last_progress = -1.0
    t0 = clock.monotonic()
    vehicle_time = VehicleTime(link)
    k = 0
    while k < len(sp.t):
        now = vehicle_time.elapsed()
        if now < sp.t[k]:
            link.recv((), sp.t[k] - now)
        else:
            due = int(np.searchsorted(sp.t, now, side="right")) - 1
            skipped += max(0, due - k)
            k = max(k, due)
        late = vehicle_time.elapsed() - sp.t[k]
        lateness = max(lateness, late)
        boot_ms = int((clock.monotonic() - t0) * 1000) & 0xFFFFFFFF
        mav.set_position_target_local_ned_send(
            boot_ms, ts, tc, FRAME_LOCAL_NED, TYPE_MASK_POS_VEL_ACC_YAW_RATE, *ned[k], *vel[k], *acc[k],
            float(yaw[k]), float(yaw_rate[k]))
        if send_gimbal is not None:
            send_gimbal(k)
        sent += 1
        link.send_gcs_heartbeat()
        link.drain()
        mono = clock.monotonic()
        if mono - link.last_heartbeat > options.link_timeout_s:
            raise LinkLost(f"link lost: no heartbeat from the vehicle for {mono - link.last_heartbeat:.1f} s "
                           f"(limit {options.link_timeout_s:g} s) at t = {sp.t[k]:.1f} s")
        if expected is not None and link.heartbeat is not None:
            now_mode = link.heartbeat.custom_mode
            if in_mode and now_mode != expected:
                raise PilotTookOver(f"the vehicle left {mode} for {mode_name(link.firmware, now_mode)} at "
                                    f"t = {sp.t[k]:.1f} s: someone else has control, streaming stopped")
            in_mode = in_mode or now_mode == expected
        position = link.latest.get("LOCAL_POSITION_NED")
        age = clock.monotonic() - link.received.get("LOCAL_POSITION_NED", t0)
        if age > options.link_timeout_s:
            raise LinkLost(f"no position from the vehicle for {age:.1f} s (limit {options.link_timeout_s:g} s) "
                           f"at t = {sp.t[k]:.1f} s: cannot watch the corridor")
        dist = _distance_to_plan(position, ned, k, window) if age <= POSITION_FRESH_S else None
        if dist is not None:
            max_dist = max(max_dist, dist)
            if dist > options.corridor_m:
                raise CorridorExit(f"the vehicle left the corridor: {dist:.1f} m from the plan (limit "
                                   f"{options.corridor_m:g} m) at t = {sp.t[k]:.1f} s")
        if progress is not None and sp.t[k] - last_progress >= 1.0:
            last_progress = float(sp.t[k])
            progress(float(sp.t[k]), sp.duration, sp.phase_at(float(sp.t[k])), dist)
        if on_tick is not None:
            on_tick(k)
        k += 1
        if until is not None and until():
            break
    elapsed = clock.monotonic() - t0
    rate = (sent - 1) / elapsed if sent > 1 and elapsed > 0 else 0.0
    return StreamReport(sent, skipped, elapsed, rate, max_dist, 1000 * lateness)


def _distance_to_plan(msg, ned: np.ndarray, k: int, window: int) -> float:
    here = np.array([msg.x, msg.y, msg.z])
    recent = ned[max(0, k - window): k + 1]
    return float(np.min(np.linalg.norm(recent - here, axis=1)))


def _wait_armed(link, timeout: float) -> None:
    deadline = clock.monotonic() + timeout
    while clock.monotonic() < deadline:
        link.send_gcs_heartbeat()
        if link.recv("HEARTBEAT", min(0.5, deadline - clock.monotonic())) is not None and link.armed:
            return
    raise LinkError(f"the vehicle did not report armed within {timeout:g} s")


def _take_off(link, altitude: float, climb_speed: float) -> None:
    """ArduCopter GUIDED: arm, NAV_TAKEOFF, wait (bounded) until near the altitude."""
    link.require(CMD_TAKEOFF, (0, 0, 0, math.nan, 0, 0, altitude), what="NAV_TAKEOFF")
    timeout = 10.0 + 2.0 * altitude / climb_speed
    deadline = clock.monotonic() + timeout
    while clock.monotonic() < deadline:
        link.send_gcs_heartbeat()
        msg = link.recv("GLOBAL_POSITION_INT", 0.5)
        if msg is not None and msg.relative_alt >= 0.9 * altitude * 1000:
            return
    raise LinkError(f"take-off to {altitude:.1f} m not reached within {timeout:.0f} s")


def _command_streaming(link, command: int, params, what: str, hold_here, frame, options, feed: VehicleFeed,
                       retries: int = 3) -> int:
    """COMMAND_LONG while the setpoints keep flowing (PX4 leaves OFFBOARD as soon as they pause);
    returns its MAV_RESULT (Link.answer), raises LinkError when unanswered."""
    for attempt in range(retries + 1):
        link.drain()  # an earlier command's late ACK (PX4 sends two for a DO_SET_MODE) is not this one's
        sent_at = clock.monotonic()
        link.mav.command_long_send(link.target_system, link.target_component, command, attempt,
                                   *params, *([0.0] * (7 - len(params))))
        stream(link, hold_here(1.0), frame, options, vehicle=feed,
               until=lambda sent_at=sent_at: link.answer(command, sent_at) is not None)
        result = link.answer(command, sent_at, final=True)
        if result is not None:
            return result
    raise LinkError(f"no answer to {what} after {retries + 1} attempts")


def approach_route(start: np.ndarray, traj, limits, objects: list, ground=None):
    """The approach from `start` (shot ENU) to the plan's first pose, over the keep-out `objects` and
    the `ground` (the shot, with its terrain model)."""
    from wyfiwyg_cli.mission.route import route_to

    return route_to(start, traj.position[0], objects, limits.max_altitude, limits.halfplanes(), ground)


def flight_setpoints(vehicle, start_yaw: float, traj, rate_hz: float, route) -> legs.Setpoints:
    """Approach along `route` (approach_route) to the first pose, then the plan."""
    return legs.approach(vehicle, route.points[0], start_yaw, traj, rate_hz, route).then(
        legs.from_trajectory(traj, rate_hz))


def _still(position, yaw: float, camera, duration: float, rate_hz: float) -> legs.Setpoints:
    """Held at one pose (PX4 leaves OFFBOARD as soon as the setpoints pause)."""
    return legs.quintic_leg(position, position, yaw, yaw, camera, camera, duration, rate_hz, "settle")


def takeoff_altitude(traj, limits) -> float:
    first_up = float(traj.position[0, 2])
    return float(min(max(first_up, limits.min_altitude, MIN_TAKEOFF_ALT_M), limits.max_altitude))


def fly_stream(link, traj, vehicle, limits, info: VehicleInfo, options: StreamOptions, progress=None,
               on_tick=None, objects: list = (), ground=None, on_note=None) -> StreamReport:
    """The whole streamed flight after preflight: mode, optional arm and take-off, approach (over the
    keep-out `objects` and the `ground`), plan, end action; `on_note(text)` hears what it waits for.
    The caller wraps it in `abort.holds_on_failure`."""
    from wyfiwyg_cli.mavlink import retry

    frame = info.frame
    if frame is None or info.position_enu is None:
        raise LinkError("the vehicle reports neither its EKF origin nor its home and position: cannot place "
                        "the plan in its frame")
    yaw_now = link.latest["ATTITUDE"].yaw if "ATTITUDE" in link.latest else float(traj.body_heading_rad[0])
    start = np.asarray(info.position_enu, float)
    px4 = link.firmware == "px4"
    feed = VehicleFeed.px4(vehicle.drag, info.capabilities) if px4 else VehicleFeed(capabilities=info.capabilities)
    # --gimbal none: the gimbal manager is left to whoever has it.
    report_gimbal = gimbal.take_control(link) if px4 and options.gimbal else None
    if px4:

        def hold_here(duration: float) -> legs.Setpoints:
            return _still(start, yaw_now, (traj.gimbal_pitch_rad[0], 0.0), duration, options.rate_hz)

        stream(link, hold_here(SETTLE_S), frame, options, vehicle=feed)
        name = STREAM_MODE["px4"]
        result = _command_streaming(link, CMD_DO_SET_MODE, mode_params("px4", name), f"the {name} mode", hold_here,
                                    frame, options, feed)
        if result != 0:
            raise LinkError(f"the vehicle refused the {name} mode: {result_words(result)}")
        if options.arm and not link.armed:
            retry.accepted(link, lambda: _command_streaming(link, retry.CMD_ARM, (1,), "arming", hold_here, frame,
                                                            options, feed),
                           lambda s: stream(link, hold_here(s), frame, options, vehicle=feed), "arming", on_note)
            stream(link, hold_here(5.0), frame, options, until=lambda: link.armed, vehicle=feed)
            if not link.armed:
                raise LinkError("the vehicle did not report armed within 5 s")
    else:
        set_mode(link, STREAM_MODE["ardupilot"])
        if options.arm and not link.armed:
            retry.arm(link, on_note)
            _wait_armed(link, 5.0)
            altitude = takeoff_altitude(traj, limits)
            _take_off(link, altitude, vehicle.max_ascent_speed)
            climbed = current_position(link, frame)
            start = climbed if climbed is not None else np.array([start[0], start[1], altitude])
    route = approach_route(start, traj, limits, list(objects), ground)
    if route.blocked:
        # Preflight found a route from the ground; from where the take-off ended there is none.
        raise LinkError(f"after the take-off: {route.blocked}")
    sp = flight_setpoints(vehicle, yaw_now, traj, options.rate_hz, route)
    if info.servo_mount_without_roll:
        sp = mount.levelled(sp, vehicle.drag)
    report = stream(link, sp, frame, options, progress, on_tick, mode=STREAM_MODE[link.firmware], vehicle=feed)
    if px4:
        # PX4's Hold holds where the vehicle is when it is entered: the last pose, streamed a little
        # longer, lets the vehicle close in on it first (the plan ends at rest).
        end = _still(sp.position[-1], float(sp.yaw[-1]), (sp.gimbal_pitch_rad[-1], sp.gimbal_yaw_rad[-1]),
                     END_SETTLE_S, options.rate_hz)
        stream(link, end, frame, options, mode=STREAM_MODE["px4"], vehicle=feed)
    set_mode(link, END_MODES[link.firmware][options.end])
    report.gimbal_problem = report_gimbal
    return report
