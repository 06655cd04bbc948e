"""Shared fixtures of the core tests: the bundled shots, planned once per session, and an independent
check of a trajectory against every limit (written from the shot format, not from qp.py, so that a
wrong constraint row in the QP cannot hide a violation)."""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
SHOTS_DIR = ROOT / "shots"
BUNDLED = sorted(SHOTS_DIR.glob("*.yaml"))
BOUND_FRACTION = 1e-3  # of each bound's range (CLI contract)
# How many times faster than real time `fast_clock` runs the program's clock and the simulated vehicle.
FAST_CLOCK_RATE = float(os.environ.get("WYFIWYG_TEST_CLOCK_RATE", "4"))


def pytest_collection_modifyitems(items):
    """The files of the few longest tests (marked slow) first, each kept whole (module fixtures live
    once; `make test` gives each file to one pytest-xdist worker): the rest fills in around them
    instead of one of them running alone at the end."""
    slow = {item.path for item in items if item.get_closest_marker("slow") is not None}
    items.sort(key=lambda item: item.path not in slow)


@pytest.fixture(autouse=True)
def _own_state_dir(tmp_path, monkeypatch):
    """fly's parameter record lives in $XDG_STATE_HOME, the user's vehicle profiles in $XDG_CONFIG_HOME:
    never the user's own during tests."""
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


@pytest.fixture
def fast_clock():
    """The simulated vehicle (tests/mav_peer.py) and the program flying it on one clock that runs
    FAST_CLOCK_RATE times real time (wyfiwyg_cli/base/clock.py): every timeout, link-loss limit and
    rate is still met or missed in that clock's seconds; a 10 s flight takes 10 / FAST_CLOCK_RATE s."""
    from wyfiwyg_cli.base import clock

    clock.set_rate(FAST_CLOCK_RATE)
    yield FAST_CLOCK_RATE
    clock.set_rate(1.0)


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    """A scratch folder as the current directory, where commands write their default outputs."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@functools.cache
def planned(name: str):
    """The plan of shots/<name>.yaml, computed once per test session."""
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.shotfile.load import load_shot

    return plan_shot(load_shot(SHOTS_DIR / f"{name}.yaml"))


def run_cli(*args):
    """Invoke the CLI in-process; no input may ever produce a traceback."""
    from typer.testing import CliRunner

    from wyfiwyg_cli.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.stdout + result.stderr
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result


def _polygon(radius: float, sides: int = 16) -> tuple[np.ndarray, float]:
    theta = 2 * np.pi * (np.arange(sides) + 0.5) / sides
    return np.column_stack([np.cos(theta), np.sin(theta)]), radius * math.cos(math.pi / sides)


def bound_violations(traj, shot) -> dict[str, float]:
    """Per limit, the worst excess over the bound as a fraction of the bound's range (<= 1e-3 is ok)."""
    v, lim = shot.vehicle, shot.limits
    out: dict[str, float] = {}

    def box(name, values, lo, hi):
        span = hi - lo if hi > lo else max(abs(hi), 1.0)
        out[name] = float(np.max(np.maximum(values - hi, lo - values)) / span)

    def polygon(name, xy, radius):
        g, h = _polygon(radius)
        out[name] = float(np.max(xy @ g.T - h) / (2 * radius))

    thrust = v.horizontal_thrust(traj.force[:, :2], traj.velocity[:-1, :2])
    polygon("horizontal force", np.vstack([traj.force[:, :2], thrust]), v.max_horizontal_force)
    box("thrust", traj.force[:, 2], v.min_thrust, v.max_thrust)
    box("yaw torque", traj.yaw_torque, -v.max_yaw_torque, v.max_yaw_torque)
    box("gimbal yaw rate", traj.gimbal_rates[:, 0], -v.gimbal_yaw_rate, v.gimbal_yaw_rate)
    box("gimbal pitch rate", traj.gimbal_rates[:, 1], -v.gimbal_pitch_rate, v.gimbal_pitch_rate)
    polygon("horizontal speed", traj.velocity[:, :2], v.max_horizontal_speed)
    if v.max_horizontal_jerk is not None:
        polygon("horizontal jerk", traj.jerk[:, :2], v.max_horizontal_jerk)
    if v.max_vertical_jerk is not None:
        box("vertical jerk", traj.jerk[:, 2], -v.max_vertical_jerk, v.max_vertical_jerk)
    box("vertical speed", traj.velocity[:, 2], -v.max_descent_speed, v.max_ascent_speed)
    box("body yaw rate", traj.body_yaw_rate, -v.max_yaw_rate, v.max_yaw_rate)
    box("gimbal yaw range", traj.gimbal_yaw_rad, *v.gimbal_yaw_range)
    box("gimbal pitch range", traj.gimbal_pitch_rad, *v.gimbal_pitch_range)
    box("altitude band", traj.position[:, 2], lim.min_altitude, lim.max_altitude)
    if lim.fence is not None:
        fence = np.asarray(lim.fence, float)
        edge = np.roll(fence, -1, axis=0) - fence
        normal = np.column_stack([edge[:, 1], -edge[:, 0]]) / np.linalg.norm(edge, axis=1)[:, None]
        excess = traj.position[:, :2] @ normal.T - np.einsum("ij,ij->i", normal, fence)
        size = np.ptp(fence, axis=0).max()
        out["fence"] = float(excess.max() / size)
    if lim.max_distance is not None:
        polygon("max distance", traj.position[:, :2], lim.max_distance)
    return out


def assert_within_bounds(traj, shot) -> None:
    bad = {k: v for k, v in bound_violations(traj, shot).items() if v > BOUND_FRACTION}
    assert not bad, f"bounds broken (fraction of range): {bad}"


def keyframe_errors(traj, shot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position (m), heading and pitch (deg) errors at each keyframe's time and its hold's end."""
    t = np.array([k.time for k in shot.keyframes])
    ends = t + np.array([k.hold for k in shot.keyframes])
    pos = np.array([k.position for k in shot.keyframes])
    head = np.degrees([k.heading_rad for k in shot.keyframes])
    pitch = np.degrees([k.pitch_rad for k in shot.keyframes])
    errs = []
    for when in (t, ends):
        pose = traj.at_time(when)
        errs.append((np.linalg.norm(pose.position - pos, axis=1), np.abs(np.degrees(pose.heading_rad) - head),
                     np.abs(np.degrees(pose.pitch_rad) - pitch)))
    return tuple(np.maximum(a, b) for a, b in zip(*errs, strict=True))
