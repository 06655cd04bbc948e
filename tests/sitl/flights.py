"""Fly shots on ArduPilot's own firmware (ArduCopter SITL) with `wyfiwyg fly`, and measure the flights
with `wyfiwyg compare` on the autopilot's DataFlash log and on the .tlog that fly records.

Each flight gets a fresh SITL (its own -I instance, parameters wiped, the servo gimbal of
gimbal.parm, home at the shot's origin or a fixed default), flown by `fly --arm --yes` on SERIAL0
while a watcher on SERIAL1 records what a ground station would see, one flight at a time. Every
shot is planned for the sitl-copter profile first. Prints one table; --json writes the figures.

    python tests/sitl/flights.py --sitl-dir PATH/TO/ardupilot [--shots shots/orbit.yaml ...]
                                 [--modes stream mission] [--wind] [--out out/sitl]

PATH/TO/ardupilot is a checkout with build/sitl/bin/arducopter built (`make sitl-test` takes it from
SITL_DIR). Without one, it says how to build one and exits 2.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

if __package__ in (None, ""):  # run as a script: the repository's root, for tests.sitl.common
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from tests.sitl.common import (
    HERE,
    ROOT,
    WYFIWYG,
    columns,
    fly,
    measure,
    origin_args,
    plan_shots,
    run,
    shot_home,
    stop,
    table,
    why_failed,
)

DEFAULT_HOME = (-35.363261, 149.165230, 584.0)  # ArduPilot's own SITL field (CMAC), for shots without origin
BASE_PORT = 5760
# Shots that a vehicle with the SITL's defaults must not fly: silos' failsafe RTL at RTL_ALT 15 m, in
# ArduCopter's cone, would cross a silo (fly's preflight says so and names what it needs).
SHOT_PARAMS = {"silos": {"RTL_ALT": 3500.0, "RTL_CONE_SLOPE": 0.0}}
CALM, WINDY = {}, {"SIM_WIND_SPD": 5.0, "SIM_WIND_DIR": 45.0, "SIM_WIND_TURB": 1.0, "SIM_GPS1_NOISE": 0.5}
# What the watcher asks for, at 10 Hz: positions, attitude, the gimbal, the mission's progress.
WATCH_STREAMS = (32, 33, 30, 285, 42, 46)
HOW_TO_GET_ONE = """No ArduCopter SITL found{where}.
Build one (about 20 minutes on 2 cores) with ArduPilot's own instructions:
  https://ardupilot.org/dev/docs/building-setup-linux.html and .../setting-up-sitl-on-linux.html
  git clone --recurse-submodules https://github.com/ArduPilot/ardupilot && cd ardupilot
  Tools/environment_install/install-prereqs-ubuntu.sh -y   # or a venv with empy==3.3.4 pexpect future lxml
  ./waf configure --board sitl && ./waf copter
then run: make sitl-test SITL_DIR=/path/to/ardupilot"""


def binary(sitl_dir: Path) -> Path:
    return sitl_dir / "build" / "sitl" / "bin" / "arducopter"


class Sitl:
    """One ArduCopter SITL process in its own folder and instance."""

    def __init__(self, sitl_dir: Path, workdir: Path, instance: int, home, params: dict[str, float]):
        workdir = workdir.resolve()  # the SITL runs in it: its --defaults must not be relative to here
        workdir.mkdir(parents=True, exist_ok=True)
        extra = workdir / "flight.parm"
        extra.write_text("".join(f"{k} {v:g}\n" for k, v in params.items()))
        defaults = ",".join(str(p) for p in (sitl_dir / "Tools/autotest/default_params/copter.parm",
                                             HERE / "gimbal.parm", extra))
        cmd = [str(binary(sitl_dir)), "--model", "+", "--speedup", "1", "--serial0", "tcp:0", "-I",
               str(instance), "-w", "--defaults", defaults, "--home", ",".join(f"{v:.7f}" for v in home) + ",0"]
        self.workdir = workdir
        self.port = BASE_PORT + 10 * instance
        self.log = open(workdir / "sitl.out", "wb")  # noqa: SIM115 - lives as long as the process
        self.proc = subprocess.Popen(cmd, cwd=workdir, stdout=self.log, stderr=subprocess.STDOUT)

    def stop(self) -> None:
        stop(self.proc, self.log)

    def dataflash(self) -> Path | None:
        logs = sorted((self.workdir / "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
        return logs[-1] if logs else None


class Watcher(threading.Thread):
    """A ground station on SERIAL1: asks for the streams and records them as a .tlog."""

    def __init__(self, port: int, tlog: Path):
        super().__init__(daemon=True)
        self.port, self.tlog = port, tlog
        self.stop_event = threading.Event()
        self.texts: list[str] = []

    def run(self) -> None:
        from wyfiwyg_cli.mavlink.link import mavutil

        mu = mavutil()
        deadline = time.monotonic() + 60
        conn = None
        while conn is None and time.monotonic() < deadline and not self.stop_event.is_set():
            try:
                # autoreconnect: fly may reboot the autopilot (to enable its scripts), which closes the port.
                conn = mu.mavlink_connection(f"tcp:127.0.0.1:{self.port}", source_system=254, retries=1,
                                             autoreconnect=True)
            except OSError:
                time.sleep(1)
        if conn is None:
            return
        conn.setup_logfile(str(self.tlog), mode="wb")
        asked = 0.0
        while not self.stop_event.is_set():
            now = time.monotonic()
            if now - asked > 5:
                conn.mav.heartbeat_send(6, 8, 0, 0, 4)
                for msg_id in WATCH_STREAMS:
                    conn.mav.command_long_send(1, 1, 511, 0, msg_id, 1e5, 0, 0, 0, 0, 0)
                asked = now
            try:
                msg = conn.recv_msg()
            except OSError:  # the autopilot rebooting: its port is back within a few seconds
                time.sleep(0.5)
                continue
            if msg is None:
                conn.select(0.05)
            elif msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
        conn.close()


def flown_clearance(shot: Path, log: Path, home) -> dict | None:
    """The whole flight's closest approach (take-off, approach and end too) to the shot's keep-out
    objects, from the autopilot's own log: what `fly` routed, not only the shot that compare measures."""
    from wyfiwyg_cli.base.geo import Origin
    from wyfiwyg_cli.recordings import load_recording
    from wyfiwyg_cli.shotfile import scene
    from wyfiwyg_cli.shotfile.load import load_shot

    s = load_shot(shot)
    objects = scene.keep_out(s.scene)
    if not objects:
        return None
    rec = load_recording(str(log), origin=Origin(*home))
    near = scene.closest_approach(rec.position, objects, legs=False)
    return {"object": near.object.name, "distance_m": round(near.distance, 2),
            "clearance_m": near.object.clearance}


def fly_one(sitl_dir: Path, shot: Path, plan: Path, mode: str, out: Path, instance: int, air: dict,
            fence: bool = False) -> dict:
    name = f"{plan.name.removesuffix('.plan.json')}-{mode}" + ("-wind" if air else "")
    work = out / name
    home, has_origin = shot_home(shot, DEFAULT_HOME)
    origin = origin_args(home, has_origin)
    sitl = Sitl(sitl_dir, work, instance, home, {**SHOT_PARAMS.get(shot.stem, {}), **air})
    watcher = Watcher(sitl.port + 2, work / "watch.tlog")
    watcher.start()
    row = {"flight": name, "shot": str(shot), "mode": mode, "wind": bool(air)}
    try:
        fly(plan, f"tcp:127.0.0.1:{sitl.port}", mode, work, [*(["--fence"] if fence else []), *origin], row)
    finally:
        watcher.stop_event.set()
        watcher.join(5)
        sitl.stop()
    log = sitl.dataflash()
    measure(row, plan, {"dataflash": log, "tlog": work / "fly.tlog"}, origin)
    if log:
        row["flown_clearance"] = flown_clearance(shot, log, home)
        row["terrain"] = terrain_figures(shot, log)
    return row


# The failure a terrain model removes: flown west of CMAC at 15 m above the take-off point, planned
# flat, it meets the rising ground 1.4 km out; `fly --terrain` must refuse it at preflight (exit 3).
FLAT_WEST = """version: 2
name: west flat
origin: {lat: -35.363261, lon: 149.165230, alt: 585}
keyframes:
  - {position: [0, 0, 15], heading: 270}
  - {position: [-1500, 0, 15], heading: 270, time: 200}
"""
TERRH_TOLERANCE_M = 3.0  # the vehicle's terrain heights against the model (whole metres every TERRAIN_SPACING)


TAKE_OFF_RADIUS_M = 5.0  # the take-off climb and a landing are straight up and down within this of home


def terrain_figures(shot: Path, log: Path) -> dict | None:
    """Over a terrain model, from the autopilot's DataFlash log: the lowest height above the model's
    ground of the whole flight but the climb and a descent straight above the take-off point (more
    than TAKE_OFF_RADIUS_M from it: the approach, the shot and the end), with the top of the climb,
    and the vehicle's own terrain heights (TERR.TerrH, its database) against the model's ground under
    the same points."""
    import numpy as np
    from pymavlink import DFReader

    from wyfiwyg_cli.base.geo import geodetic_to_enu
    from wyfiwyg_cli.shotfile.load import load_shot

    s = load_shot(shot)
    if s.terrain is None:
        return None
    rows: dict[str, list] = {"POS": [], "TERR": []}
    reader = DFReader.DFReader_binary(str(log))
    while (m := reader.recv_match(type=list(rows))) is not None:
        if m.get_type() == "POS":
            rows["POS"].append((m.TimeUS * 1e-6, m.Lat, m.Lng, m.Alt))
        elif m.Status == 2:  # TerrainStatusOK: the vehicle has the ground under it
            rows["TERR"].append((m.TimeUS * 1e-6, m.Lat, m.Lng, m.TerrH))
    figures: dict = {"clearance_m": s.limits.ground_clearance}
    pos = np.array(rows["POS"])
    if len(pos):
        enu = geodetic_to_enu(pos[:, 1], pos[:, 2], pos[:, 3], s.origin)
        above = pos[:, 3] - s.terrain.height(enu[:, 0], enu[:, 1])
        away = np.hypot(enu[:, 0], enu[:, 1]) > TAKE_OFF_RADIUS_M
        if away.any():
            first = int(np.argmax(away))
            k = int(np.flatnonzero(away)[np.argmin(above[away])])
            figures.update(lowest_above_ground_m=round(float(above[k]), 2),
                           lowest_at_s=round(float(pos[k, 0] - pos[first, 0]), 1),
                           lowest_at_en_m=[round(float(enu[k, 0]), 1), round(float(enu[k, 1]), 1)],
                           climb_top_above_ground_m=round(float(np.max(above[:first + 1])), 2))
    terr = np.array(rows["TERR"])
    if len(terr):
        enu = geodetic_to_enu(terr[:, 1], terr[:, 2], terr[:, 3], s.origin)
        inside = s.terrain.covers(enu[:, 0], enu[:, 1])
        diff = terr[inside, 3] - s.terrain.height(enu[inside, 0], enu[inside, 1])
        figures.update(terr_samples=int(inside.sum()), terrh_minus_model_max_m=round(float(np.max(np.abs(diff))), 2),
                       terrh_minus_model_rms_m=round(float(np.sqrt(np.mean(diff ** 2))), 2))
    return figures


def flat_refused(sitl_dir: Path, terrain: Path, out: Path, instance: int) -> dict:
    """FLAT_WEST planned without a model, then `fly --terrain` on a fresh SITL: the refusal (exit 3)
    with the checks that failed."""
    work = out / "west-flat-refused"
    work.mkdir(parents=True, exist_ok=True)
    shot, plan = work / "west.yaml", work / "west.plan.json"
    shot.write_text(FLAT_WEST, encoding="utf-8")
    row = {"flight": work.name, "shot": str(shot), "mode": "stream", "expected_exit": 3}
    r = run([*WYFIWYG, "plan", shot, "--vehicle", "sitl-copter", "-o", plan], 600)
    if r.returncode != 0:
        return {**row, "error": why_failed(r)}
    sitl = Sitl(sitl_dir, work, instance, (-35.363261, 149.165230, 585.0), {})
    try:
        r = run([*WYFIWYG, "fly", plan, "--connect", f"tcp:127.0.0.1:{sitl.port}", "--mode", "stream", "--arm",
                 "--yes", "--json", "--terrain", terrain, "--ready-timeout", "120", "--param-record",
                 work / "params.json"], 300)
    finally:
        sitl.stop()
    row["fly_exit"] = r.returncode
    try:
        row["failed"] = [f"{c['name']}: {c['detail']}" for c in json.loads(r.stdout)["checks"] if c["status"] == "fail"]
    except (ValueError, KeyError):
        row["error"] = why_failed(r)
    return row


def _terrain_table(rows: list[dict]) -> str:
    """The flights over a terrain model: the lowest height above its ground, and TerrH against it."""
    lines = [["flight", "lowest above ground m", "clearance m", "at s (from leaving home)", "climb top m",
              "TerrH - model max/rms m", "TERR samples"]]
    for row in rows:
        t = row.get("terrain")
        if t:
            err = (f"{t['terrh_minus_model_max_m']:.2f}/{t['terrh_minus_model_rms_m']:.2f}"
                   if "terr_samples" in t else "no TERR")
            lines.append([row["flight"], t.get("lowest_above_ground_m", "-"), t["clearance_m"],
                          t.get("lowest_at_s", "-"), t.get("climb_top_above_ground_m", "-"), err,
                          t.get("terr_samples", 0)])
    refused = [f"{row['flight']}: fly --terrain exit {row.get('fly_exit')} (expected {row['expected_exit']}): "
               + "; ".join(row.get("failed") or [row.get("error", "")]) for row in rows if "expected_exit" in row]
    return ("" if len(lines) == 1 else "\n\nover the terrain model:\n" + columns(lines)) + \
        "".join(f"\n{line}" for line in refused)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sitl-dir", default=os.environ.get("SITL_DIR"))
    ap.add_argument("--shots", nargs="*", type=Path, default=sorted((ROOT / "shots").glob("*.yaml")))
    ap.add_argument("--modes", nargs="*", default=["stream", "mission"])
    ap.add_argument("--wind", action="store_true", help="also fly the first shot once per mode in wind and "
                                                       "GPS noise (SIM_WIND_SPD 5)")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "sitl")
    ap.add_argument("--instance", type=int, default=3, help="SITL -I instance (ports 5760 + 10 I)")
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    ap.add_argument("--fence", action="store_true", help="fly with --fence: the shot's fence and its keep-out "
                                                        "objects uploaded as the autopilot's own")
    args = ap.parse_args(argv)
    sitl_dir = Path(args.sitl_dir).expanduser() if args.sitl_dir else None
    if sitl_dir is None or not binary(sitl_dir).exists():
        where = f" at {binary(sitl_dir)}" if sitl_dir else " (set SITL_DIR or --sitl-dir)"
        print(HOW_TO_GET_ONE.format(where=where), file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    plans = args.out / "plans"
    if not plan_shots(args.shots, "sitl-copter", plans):
        return 1
    flights = [(shot, mode, CALM) for shot in args.shots for mode in args.modes]
    if args.wind:
        flights += [(args.shots[0], mode, WINDY) for mode in args.modes]
    rows = []
    for k, (shot, mode, air) in enumerate(flights, 1):
        plan = plans / f"{shot.stem}.plan.json"
        print(f"[{k}/{len(flights)}] {shot.name} {mode}{' wind' if air else ''}", file=sys.stderr, flush=True)
        rows.append(fly_one(sitl_dir, shot, plan, mode, args.out, args.instance, air, args.fence))
        print(table(rows[-1:]) + _terrain_table(rows[-1:]), file=sys.stderr, flush=True)
    terrain = [shot for shot in args.shots if shot.stem == "hillside"]
    if terrain:
        print(f"[+] {FLAT_WEST.splitlines()[1]} planned flat, fly --terrain", file=sys.stderr, flush=True)
        rows.append(flat_refused(sitl_dir, ROOT / "shots" / "terrain" / "S36E149.hgt.zip", args.out, args.instance))
    print(table(rows) + _terrain_table(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=2))
    return 0 if all(r.get("fly_exit") == r.get("expected_exit", 0) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
