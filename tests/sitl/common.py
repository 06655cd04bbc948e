"""What the SITL flights of every autopilot share (tests/sitl/flights.py: ArduCopter, tests/sitl/px4.py:
PX4): planning the shots, running `fly` and `compare`, where home is, and the table of figures."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
WYFIWYG = [sys.executable, "-m", "wyfiwyg_cli"]
# The logs a row may have been measured on, in the table's order: the autopilot's own, then fly's.
LOG_SOURCES = ("dataflash", "ulog", "tlog")


def stop(proc: subprocess.Popen, log) -> None:
    """A simulator stopped as it stops itself (SIGTERM), or killed after 10 s; its console log closed."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    log.close()


def run(cmd: list, timeout: float, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                          **kwargs)


def why_failed(r: subprocess.CompletedProcess) -> str:
    """Why a command failed: its first error (a failed flight's hold follows as another), else its
    last line."""
    lines = r.stderr.strip().splitlines() or ["?"]
    return next((line for line in lines if line.startswith("error:")), lines[-1])


def plan_shots(shots: list[Path], vehicle: str, plans: Path) -> bool:
    """Plans every shot for the vehicle profile; a plan with failed checks (exit 3) is still flown."""
    r = run([*WYFIWYG, "plan", *shots, "--vehicle", vehicle, "--out-dir", plans], 600)
    if r.returncode not in (0, 3):
        print(r.stderr, file=sys.stderr)
    return r.returncode in (0, 3)


def compare(plan: Path, log: Path, origin: list[str]) -> dict:
    r = run([*WYFIWYG, "compare", plan, log, "--json", *origin], 300)
    if r.returncode != 0:
        return {"error": why_failed(r)}
    return json.loads(r.stdout)


REFUSED = 3  # fly's exit when its checks fail: nothing flew


def measure(row: dict, plan: Path, logs: dict[str, Path | None], origin: list[str]) -> None:
    """`compare` of the plan with each log (source -> path, None when there is none), into row; a
    flight that fly refused before take-off has nothing to measure."""
    for source, log in logs.items():
        if row.get("fly_exit") == REFUSED:
            row[source] = {"error": "not flown"}
        elif log is None or not log.exists():
            row[source] = {"error": f"no {source} log"}
        else:
            row[source] = compare(plan, log, origin)


def shot_home(shot: Path, default_home: tuple[float, float, float]) -> tuple[tuple[float, float, float], bool]:
    """Where the SITL starts: the shot's origin, or default_home (then fly gets it as --origin). Over
    a terrain model, at the model's ground there."""
    from wyfiwyg_cli.shotfile.load import load_shot

    s = load_shot(shot)
    o = s.origin
    if o is None:
        return default_home, False
    alt = float(s.terrain.height(0.0, 0.0)) if s.terrain is not None else o.alt
    return (o.lat, o.lon, alt), True


def origin_args(home, has_origin: bool) -> list[str]:
    return [] if has_origin else ["--origin", ",".join(f"{v:.7f}" for v in home)]


def fly(plan: Path, connect: str, mode: str, work: Path, extra: list, row: dict) -> None:
    """`fly --arm --yes` of the plan (missions with --accept-timing, so that they are measured), its
    tlog and parameter record in work; fills row with the exit, the time taken and what fly
    predicted, or the error."""
    duration = json.loads(plan.read_text())["summary"]["duration_s"]
    t0 = time.monotonic()
    try:
        r = run([*WYFIWYG, "fly", plan, "--connect", connect, "--mode", mode, "--arm", "--yes", "--json",
                 "--tlog", work / "fly.tlog", "--param-record", work / "params.json", "--ready-timeout", "120",
                 *(["--accept-timing"] if mode == "mission" else []), *extra],
                timeout=240 + 4 * duration)
    except subprocess.TimeoutExpired:
        row["error"] = "fly timed out"
        return
    row["fly_exit"] = r.returncode
    row["fly_s"] = round(time.monotonic() - t0, 1)
    (work / "fly.out").write_text(r.stdout + "\n--- stderr\n" + r.stderr)
    if r.returncode == 0:
        report = json.loads(r.stdout)
        row["predicted"] = report.get("predicted")
        row["params_set"] = report.get("params_set")
    else:
        row["error"] = why_failed(r)
    time.sleep(3)  # the hold at the end, in the logs


FIGURES = (("position_error_m", "pos m"), ("path_distance_m", "path m"), ("heading_error_deg", "head deg"),
           ("pitch_error_deg", "pitch deg"))


def _cell(c: dict, key: str) -> str:
    e = c.get(key)
    return f"{e['rms']:.2f}/{e['max']:.2f}" if isinstance(e, dict) and "rms" in e else "-"


def table(rows: list[dict]) -> str:
    """One line per flight and log: position, path, camera heading and pitch (rms/max), the duration
    planned and flown, and what fly predicted for a mission."""
    head = ["flight", "log", *[label + " rms/max" for _, label in FIGURES], "duration plan/flown s",
            "predicted (mission)"]
    lines = [head]
    for row in rows:
        if "expected_exit" in row:
            continue  # a refusal: no flight to measure (the caller says it)
        sources = [s for s in LOG_SOURCES if s in row]
        for source in sources:
            c = row[source]
            if "error" in c or "error" in row and source == sources[0]:
                lines.append([row["flight"], source, c.get("error") or row.get("error", ""), "", "", "", "", ""])
                continue
            dur = c.get("duration_s") or {}
            duration = "/".join("-" if dur.get(k) is None else f"{dur[k]:.1f}" for k in ("plan", "flown"))
            pred = row.get("predicted")
            predicted = (f"{pred['position_rms_m']:.2f} m rms, {pred['duration_s']:.1f} s" if pred else "-")
            lines.append([row["flight"], source, *[_cell(c, k) for k, _ in FIGURES], duration, predicted])
    return columns(lines)


def columns(lines: list[list]) -> str:
    widths = [max(len(str(r[i])) for r in lines) for i in range(len(lines[0]))]
    return "\n".join("  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in lines)
