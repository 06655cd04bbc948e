"""import-flight benchmarks: a 30-minute flight logged at 10 Hz, in every vehicle-log format and the
plain CSV, imported end to end (read, clean, sample, write the shot) through the command; also the
adaptive sampling and compare against the plan. The issue's budget is 10 s per import.

Medians of several repeats; run from the repository root (`python bench/bench_import.py`).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from _common import median_s, print_rows  # noqa: E402

from tests import recording_files as rf  # noqa: E402

MINUTES = 30.0
RATE_HZ = 10.0
BUDGET_S = 10.0
PLAN_START_S = 600.0  # s into the cleaned recording
FORMATS = {
    "tlog": (rf.write_tlog, ".tlog"),
    "dataflash": (rf.write_dataflash_bin, ".bin"),
    "ulog": (rf.write_ulog, ".ulg"),
    "csv": (rf.write_csv, ".csv"),
}



def _import(args: list[str]) -> None:
    from typer.testing import CliRunner

    from wyfiwyg_cli.cli import app

    result = CliRunner().invoke(app, ["import-flight", *args])
    if result.exit_code != 0:
        raise RuntimeError(result.stderr)


def _window(rec, start: float, duration: float, dt: float = 0.05):
    """The recording between `start` and `start + duration` as a plan's trajectory (hovering forces:
    only positions and angles matter to compare)."""
    import numpy as np

    from wyfiwyg_cli.optimiser.trajectory import Trajectory

    n = int(round(duration / dt))
    t = np.arange(n + 1) * dt
    pos, heading, pitch = rec.interpolate(start + t)
    zeros = np.zeros(n + 1)
    return Trajectory(
        t=t,
        position=pos,
        velocity=np.gradient(pos, dt, axis=0),
        body_heading_rad=heading,
        body_yaw_rate=zeros,
        gimbal_yaw_rad=zeros,
        gimbal_pitch_rad=pitch,
        force=np.tile([0.0, 0.0, 1.5 * 9.80665], (n, 1)),
        yaw_torque=np.zeros(n),
        gimbal_rates=np.zeros((n, 2)),
        mass=1.5,
        yaw_inertia=0.03,
    )


def run() -> list[tuple[str, str]]:
    poses = rf.orbit_flight(duration=MINUTES * 60, rate=RATE_HZ, period=120.0)
    poses.position[:, 0] += 0.02 * poses.t  # a slow drift, so no two minutes of the flight look alike
    rows: list[tuple[str, str]] = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, (write, suffix) in FORMATS.items():
            log = write(tmp / f"long{suffix}", poses)
            out = tmp / f"{name}.yaml"
            t = median_s(lambda log=log, out=out: _import([str(log), "-o", str(out)]))
            rows.append(
                (
                    f"import-flight {MINUTES:g} min {name} at {RATE_HZ:g} Hz ({len(poses.t)} samples, "
                    f"{log.stat().st_size / 1e6:.1f} MB)",
                    f"{t:.2f} s ({t / BUDGET_S:.0%} of the 10 s budget)",
                )
            )
        log = tmp / "long.tlog"
        t = median_s(lambda: _import([str(log), "-o", str(tmp / "a.yaml"), "--adaptive"]))
        rows.append((f"import-flight {MINUTES:g} min tlog --adaptive", f"{t:.2f} s"))

        from wyfiwyg_cli.recordings import load_recording
        from wyfiwyg_cli.recordings.deviation import deviation, fit_offset
        from wyfiwyg_cli.recordings.to_shot import ImportOptions, recording_to_shot

        rec = load_recording(str(log))
        t_read = median_s(lambda: load_recording(str(log)))
        t_shot = median_s(lambda: recording_to_shot(rec, ImportOptions()))
        rows.append(("  of which reading and cleaning the tlog", f"{t_read:.2f} s"))
        rows.append(("  of which sampling keyframes and writing YAML", f"{t_shot:.3f} s"))
        # compare: a 60 s plan cut out of the flight, found again inside the 30-minute log
        plan = _window(rec, PLAN_START_S, 60.0)
        t_cmp = median_s(lambda: deviation(plan, rec))
        found = fit_offset(plan, rec)
        rows.append(
            (
                f"compare: a 60 s plan against the {MINUTES:g} min log (start fitted)",
                f"{t_cmp:.2f} s (found at {found:.2f} s, true {PLAN_START_S:g} s)",
            )
        )
    return rows


if __name__ == "__main__":
    print_rows(run())
