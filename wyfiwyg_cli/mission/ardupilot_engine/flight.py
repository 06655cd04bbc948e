"""The public entry point: a mission of legs flown by the model, sampled every dt."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.mission.ardupilot_engine.auto import _ModeAuto
from wyfiwyg_cli.mission.ardupilot_engine.f32 import _F0, F32
from wyfiwyg_cli.mission.ardupilot_engine.params import WpnavParams
from wyfiwyg_cli.mission.ardupilot_engine.wpnav import _WPNav


@dataclass(frozen=True)
class EngineFlight:
    """The position target of an ArduCopter AUTO mission, sampled every dt from the mission start."""

    t: np.ndarray  # (n,) s since the mission started (the first NAV_WAYPOINT began)
    position: np.ndarray  # (n, 3) ENU m
    velocity: np.ndarray  # (n, 3) ENU m/s
    acceleration: np.ndarray  # (n, 3) ENU m/s^2
    arrival: np.ndarray  # (len(legs),) s: the loop at which verify_nav_wp first sees reached_wp_destination()
    hold_end: np.ndarray  # (len(legs),) s: when verify_nav_wp returns true and the mission moves on


Leg = tuple[Sequence[float], float | None, float]


def _enu_to_neu_cm(p) -> tuple[F32, F32, F32]:
    return (F32(float(p[1]) * 100.0), F32(float(p[0]) * 100.0), F32(float(p[2]) * 100.0))


def fly(start: Sequence[float], legs: Sequence[Leg], params: WpnavParams, dt: float = 0.02) -> EngineFlight:
    """Fly a mission of straight NAV_WAYPOINTs from rest at `start` as ArduCopter's AUTO mode would.

    start: (3,) ENU m. legs: (destination (3,) ENU m, speed_xy m/s or None = unchanged (a DO_CHANGE_SPEED
    stored just before this waypoint, so issued as the leg starts), hold_s (NAV_WAYPOINT param1: > 0 stops
    there for that long, 0 blends into the next leg)). The last waypoint is a stop. Returns the target
    sampled every dt until the last hold ends; the model itself loops at params.loop_rate_hz like ArduCopter.
    """
    start_enu = np.asarray(start, dtype=float).reshape(-1)
    if start_enu.shape != (3,) or not np.all(np.isfinite(start_enu)):
        raise ValueError("start must be a finite (3,) ENU position")
    if len(legs) == 0:
        raise ValueError("a mission needs at least one leg")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError("dt must be positive")
    dests, speeds, holds = [], [], []
    for i, (dest, speed, hold) in enumerate(legs):
        d = np.asarray(dest, dtype=float).reshape(-1)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ValueError(f"leg {i}: destination must be a finite (3,) ENU position")
        if speed is not None and not math.isfinite(speed):
            raise ValueError(f"leg {i}: speed must be finite or None")
        if not (math.isfinite(hold) and hold >= 0):
            raise ValueError(f"leg {i}: hold_s must be >= 0")
        dests.append(_enu_to_neu_cm(d))
        speeds.append(None if speed is None else float(speed))
        holds.append(float(hold))

    rate = params.loop_rate_hz
    loop_dt = F32(1.0) / F32(rate)  # AP_Scheduler::get_loop_period_s(), the dt AC_WPNav advances by
    with np.errstate(all="ignore"):  # float32 divisions by zero give inf/nan as in C; the checks catch them
        wp_nav = _WPNav(params)
        mission = _ModeAuto(wp_nav, _enu_to_neu_cm(start_enu), dests, speeds, holds, rate)

        samples: list[list] = [[*_enu_to_neu_cm(start_enu), _F0, _F0, _F0, _F0, _F0, _F0]]

        def sample_tick(i: int) -> int:  # output sample i (time i * dt) is taken from this loop's state
            return math.floor(i * dt * rate + 1e-9)

        i_next, k_next = 1, sample_tick(1)
        tick, cmd, deadline = 0, -1, math.inf
        while True:
            tick += 1
            # ModeAuto::run: mission.update() then wp_run() -> wp_nav->update_wpnav()
            mission.update(tick)
            if mission.complete:
                break
            if mission.cmd != cmd:
                cmd = mission.cmd
                deadline = tick / rate + wp_nav.this_leg_time_left() + holds[cmd] + 10.0
            elif tick / rate > deadline:
                raise RuntimeError(f"waypoint {cmd} was never reached (engine model bug)")
            wp_nav.update_wpnav(loop_dt)
            while k_next <= tick:
                samples.append(wp_nav.target_at(i_next * dt - tick / rate))
                i_next += 1
                k_next = sample_tick(i_next)

        # mission complete: the target stays at the last waypoint; sample up to the first sample at/after the end
        t_end = mission.hold_end[-1]
        while (i_next - 1) * dt < t_end - 1e-9:
            samples.append(wp_nav.target_at(i_next * dt - (tick - 1) / rate))
            i_next += 1

    arr = np.asarray(samples, dtype=float) / 100.0  # NEU cm -> m
    perm = [1, 0, 2]  # NEU -> ENU
    return EngineFlight(
        t=np.arange(len(samples)) * dt,
        position=arr[:, 0:3][:, perm],
        velocity=arr[:, 3:6][:, perm],
        acceleration=arr[:, 6:9][:, perm],
        arrival=np.asarray(mission.arrival),
        hold_end=np.asarray(mission.hold_end),
    )
