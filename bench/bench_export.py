"""Export benchmarks: waypoint choice (speed, and waypoints against a uniform-in-time baseline at the
same tolerance) on the bundled shots, and render time of every format on a long trajectory.

Medians of several repeats; run from the repository root (`python bench/bench_export.py`).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from _common import median_s, print_rows  # noqa: E402

from tests.export.test_export_common import ORIGIN, build, smooth_step  # noqa: E402
from wyfiwyg_cli.export.formats import FORMATS, ExportOptions, export_trajectory  # noqa: E402
from wyfiwyg_cli.export.waypoints import Waypoint, choose_waypoints, simulate  # noqa: E402

SHOTS = ("reveal", "orbit", "valley")
REPEATS = 5



def _uniform_within(traj, tol_m: float, tol_deg: float, k: int) -> bool:
    idx = np.unique(np.round(np.linspace(0, len(traj.t) - 1, k)).astype(int))
    head, pitch = np.degrees(traj.heading_rad), np.degrees(traj.pitch_rad)
    wps = [Waypoint(float(traj.t[i]), traj.position[i], 0.0, float(head[i]), float(pitch[i])) for i in idx]
    p, h, g = simulate(wps, traj.t)
    dm = np.linalg.norm(p - traj.position, axis=1).max()
    dd = max(np.abs((h - head + 180) % 360 - 180).max(), np.abs(g - pitch).max())
    return dm <= tol_m and dd <= tol_deg


def uniform_waypoints_needed(traj, tol_m: float = 1.0, tol_deg: float = 3.0) -> int:
    """Fewest waypoints evenly spaced in time that meet the tolerance (the naive exporter)."""
    lo, hi = 2, 2
    while not _uniform_within(traj, tol_m, tol_deg, hi):
        lo, hi = hi, hi * 2
        if hi > len(traj.t):
            return len(traj.t)
    while lo < hi:
        mid = (lo + hi) // 2
        if _uniform_within(traj, tol_m, tol_deg, mid):
            hi = mid
        else:
            lo = mid + 1
    return hi


def long_trajectory(minutes: float = 10.0, dt: float = 0.05):
    """A long, winding synthetic flight: gentle turns, climbs and camera moves, ending at rest."""
    t = np.arange(0.0, minutes * 60 + dt / 2, dt)
    ramp = smooth_step(t, 0, 10) * (1 - smooth_step(t, t[-1] - 10, t[-1]))
    yaw = 0.6 * np.sin(2 * math.pi * t / 90) + 0.3 * np.sin(2 * math.pi * t / 37)
    speed = 6 * ramp
    climb = 1.5 * ramp * np.sin(2 * math.pi * t / 60)
    vel = np.column_stack([speed * np.cos(yaw), speed * np.sin(yaw), climb])
    heading_rate = np.gradient(-yaw, t)
    rates = np.column_stack([np.zeros(len(t) - 1), 0.05 * np.cos(2 * math.pi * t[:-1] / 45)])
    return build(t, vel, heading_rate, rates, np.array([0.0, 0.0, 30.0]), pitch0=-0.3)


def _bundled(name: str):
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.shotfile.load import load_shot

    return plan_shot(load_shot(ROOT / "shots" / f"{name}.yaml")).trajectory


def run() -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    for name in SHOTS:
        traj = _bundled(name)
        plan = choose_waypoints(traj)
        secs = median_s(lambda traj=traj: choose_waypoints(traj), REPEATS)
        uniform = uniform_waypoints_needed(traj)
        rows += [
            (f"{name}: stages -> waypoints (1 m, 3 deg)", f"{traj.stages} -> {plan.count}"),
            (f"{name}: max deviation", f"{plan.max_deviation_m:.3f} m, {plan.max_deviation_deg:.2f} deg"),
            (f"{name}: choose_waypoints median", f"{secs * 1e3:.2f} ms"),
            (f"{name}: uniform-in-time waypoints for the same tolerance",
             f"{uniform} ({uniform / plan.count:.1f}x the greedy count)"),
        ]
    traj = long_trajectory()
    plan = choose_waypoints(traj)
    rows += [
        (f"long synthetic ({traj.duration / 60:.0f} min, {traj.stages} stages): waypoints", str(plan.count)),
        ("long synthetic: choose_waypoints median",
         f"{median_s(lambda: choose_waypoints(traj), REPEATS) * 1e3:.1f} ms"),
    ]
    opts = ExportOptions()
    for fmt in FORMATS.values():
        secs = median_s(lambda fmt=fmt: export_trajectory(traj, fmt, ORIGIN, "long", None, opts), 3)
        exp = export_trajectory(traj, fmt, ORIGIN, "long", None, opts)
        value = f"{secs * 1e3:.1f} ms, {len(exp.data) / 1e3:.0f} kB"
        if exp.plan is not None:
            value += f", {exp.plan.count} waypoints, within tolerance: {exp.within_tolerance}"
        rows.append((f"long synthetic: export {fmt.name}", value))
    return rows


if __name__ == "__main__":
    print_rows(run())
