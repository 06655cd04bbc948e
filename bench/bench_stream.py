"""MAVLink benchmarks against the simulated vehicle on loopback UDP: the setpoint stream's achieved
rate and timing (as the GCS sent it and as the vehicle received it), and mission upload + read-back
times, clean and through dropped requests. Medians of several repeats; run from the repository root
(`python bench/bench_stream.py`)."""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from _common import print_rows  # noqa: E402

from tests.mav_peer import Faults, Peer  # noqa: E402
from tests.mavlink.test_fly import line  # noqa: E402
from tests.mavlink.test_mavlink_mission import items  # noqa: E402
from wyfiwyg_cli.base.geo import Origin  # noqa: E402
from wyfiwyg_cli.mavlink import mission  # noqa: E402
from wyfiwyg_cli.mavlink.link import connect  # noqa: E402
from wyfiwyg_cli.mavlink.state import survey  # noqa: E402
from wyfiwyg_cli.mavlink.stream import StreamOptions, stream  # noqa: E402
from wyfiwyg_cli.mission import legs  # noqa: E402

RATES = (10.0, 20.0, 50.0)
REPEATS = 3
STREAM_S = 2.0
MISSION_ITEMS = 60


def _stream_once(rate: float) -> dict:
    with Peer() as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*peer.ekf_origin))
        sp = legs.from_trajectory(line(duration=STREAM_S, dt=0.05), rate)
        report = stream(link, sp, info.frame, StreamOptions(rate_hz=rate, corridor_m=1e6))
        link.close()
        peer.wait_until(lambda: len(peer.setpoints) >= report.sent)
        arrivals = np.array([r.t for r in peer.setpoints])
    gaps = np.diff(arrivals)
    return {"rate": report.rate_hz, "late_ms": report.lateness_ms, "skipped": report.skipped,
            "received": len(arrivals) / len(sp.t), "gap_p99_ms": 1000 * float(np.percentile(gaps, 99)),
            "gap_max_ms": 1000 * float(np.max(gaps))}


def _upload_once(faults: Faults) -> float:
    with Peer(faults=faults) as peer:
        link = connect(peer.url, timeout=3)
        t0 = time.perf_counter()
        mission.upload_verified(link, items(MISSION_ITEMS), mission.MISSION)
        elapsed = time.perf_counter() - t0
        link.close()
    return elapsed


def run() -> list[tuple[str, str]]:
    rows = []
    for rate in RATES:
        runs = [_stream_once(rate) for _ in range(REPEATS)]

        def med(key, runs=runs):
            return statistics.median(r[key] for r in runs)

        rows += [
            (f"stream {rate:g} Hz: achieved rate (median of {REPEATS} x {STREAM_S:g} s)",
             f"{med('rate'):.2f} Hz ({med('rate') / rate:.3f} of requested)"),
            (f"stream {rate:g} Hz: setpoints received by the vehicle", f"{100 * med('received'):.1f} %"),
            (f"stream {rate:g} Hz: inter-arrival p99 / max at the vehicle",
             f"{med('gap_p99_ms'):.1f} / {med('gap_max_ms'):.1f} ms (period {1000 / rate:.0f} ms)"),
            (f"stream {rate:g} Hz: largest send lateness, skipped ticks",
             f"{med('late_ms'):.1f} ms, {med('skipped'):.0f}"),
        ]
    clean = statistics.median(_upload_once(Faults()) for _ in range(REPEATS))
    lossy = statistics.median(_upload_once(Faults(drop_requests={5, 20, 40})) for _ in range(REPEATS))
    rows += [
        (f"mission upload + read-back + compare, {MISSION_ITEMS} items (median of {REPEATS})",
         f"{1000 * clean:.0f} ms"),
        ("same, 3 requests dropped (each costs one 250 ms item timeout)",
         f"{1000 * lossy:.0f} ms ({lossy / clean:.1f}x clean)"),
    ]
    return rows


if __name__ == "__main__":
    print_rows(run())
