"""`wyfiwyg watch` against the issue's budgets: from a save of a 20 s shot to the page's event stream
carrying the new plan (<= 0.5 s, median; a real file write, a real watcher process, a real SSE client
waiting), and a camera frame for the timeline at 640x360 (<= 50 ms, median): rendered and encoded,
and fetched over HTTP as the page does. Run from the repository root: `python bench/bench_watch.py`."""

from __future__ import annotations

import json
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from _common import median_s, print_rows  # noqa: E402
from bench_preview import _plan, _shot_text  # noqa: E402

SAVE_BUDGET_S = 0.5
FRAME_BUDGET_S = 0.05
SAVES = 15


def _save_to_page(tmp: Path) -> list[float]:
    shot = tmp / "watched.yaml"
    text = _shot_text(20.0)
    shot.write_text(text)
    proc = subprocess.Popen([sys.executable, "-m", "wyfiwyg_cli", "watch", str(shot), "--port", "0"], cwd=tmp,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    names: dict[str, float] = {}  # plan name -> when its event came
    arrived = threading.Condition()
    try:
        url = re.search(r"http://\S+/", proc.stderr.readline()).group(0)
        # Each save prints its news: unread, a full pipe would stop the watcher mid-write.
        threading.Thread(target=proc.stderr.read, daemon=True).start()
        events = urllib.request.urlopen(url + "events", timeout=60)

        def read():
            for line in events:
                if line.startswith(b"data: "):
                    plan = json.loads(line[6:])["plan"]
                    with arrived:
                        if plan is not None:
                            names[plan["name"]] = time.perf_counter()
                        arrived.notify_all()

        threading.Thread(target=read, daemon=True).start()
        with arrived:
            arrived.wait_for(lambda: "bench 20 s" in names, timeout=60)
        latencies = []
        for i in range(SAVES):
            time.sleep(0.3)  # a person's saves are seconds apart: each one its own
            name = f"bench 20 s, save {i}"
            saved = time.perf_counter()
            shot.write_text(text.replace("name: bench 20 s", f"name: {name}"))
            with arrived:
                if not arrived.wait_for(lambda n=name: n in names, timeout=30):
                    raise RuntimeError(f"save {i} never reached the page")
            latencies.append(names[name] - saved)
        events.close()
        return latencies
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=30)


def _frame_over_http(result) -> float:
    from wyfiwyg_cli.commands.plan import format_table
    from wyfiwyg_cli.watch.replan import Hub, PlanOptions, Replanner
    from wyfiwyg_cli.watch.server import WatchServer

    hub = Hub([result.shot.file])
    replanner = Replanner(hub, PlanOptions(), lambda s: format_table([s]))
    replanner.saved(0)
    replanner.step()
    server = WatchServer(hub, 0)
    server.start()
    try:
        times = iter(range(10**6))
        return median_s(lambda: urllib.request.urlopen(f"{server.url}frame?shot=0&t={next(times) % 200 / 10}").read(),
                        50)
    finally:
        server.stop()


def run() -> list[tuple[str, str]]:
    from wyfiwyg_cli.watch.frames import PlanFrames

    rows = []
    with tempfile.TemporaryDirectory(prefix="wyfiwyg-bench-watch-") as tmp_name:
        tmp = Path(tmp_name)
        latencies = _save_to_page(tmp)
        median = statistics.median(latencies)
        rows.append((f"save to page, 20 s shot ({SAVES} saves; file write -> SSE event with the new plan)",
                     f"median {median * 1e3:.0f} ms = {median / SAVE_BUDGET_S:.0%} of the 0.5 s budget, "
                     f"max {max(latencies) * 1e3:.0f} ms"))
        result = _plan(tmp, 20.0)
        frames = PlanFrames(result)
        frames.at_time(0.0)  # the renderer made, the font loaded
        times = iter(range(10**6))
        frame = median_s(lambda: frames.at_time(next(times) % 200 / 10), 50)
        rows.append(("camera frame for the timeline, 640x360 PNG, render + encode (median of 50)",
                     f"{frame * 1e3:.1f} ms = {frame / FRAME_BUDGET_S:.0%} of the 50 ms budget"))
        http = _frame_over_http(result)
        rows.append(("the same frame fetched over HTTP from the watch server (median of 50)", f"{http * 1e3:.1f} ms"))
    return rows


if __name__ == "__main__":
    print_rows(run())
