"""Fly shots on PX4's own firmware (PX4 SITL with its built-in simulator SIH) with `wyfiwyg fly`, and
measure the flights with `wyfiwyg compare` on PX4's ULog and on the .tlog that fly records.

Each flight gets a fresh PX4 (the sihsim_quadx airframe 10040, parameters wiped, its gimbal module
run as a MAVLink gimbal manager with AUX outputs: MNT_MODE_IN 4, MNT_MODE_OUT 0, MNT_DO_STAB as
the SITL has it (0: a gimbal that levels itself), so that its ULog holds what PX4 commanded the
gimbal; home at the shot's origin, PX4_HOME_LAT/LON/ALT),
flown by `fly --arm --yes` on PX4's GCS link (udpin:127.0.0.1:14550), one flight at a time. PX4 binds
its UDP ports to every interface: this script moves itself into a network namespace of its own with
only loopback before it starts one (root, or CAP_SYS_ADMIN), so PX4 and fly see each other and no one
else. Prints the same table as tests/sitl/flights.py; --json writes the figures.

    python tests/sitl/px4.py --px4-dir PATH/TO/PX4-Autopilot [--shots shots/orbit.yaml ...]
                             [--modes stream mission] [--vehicle px4-sih] [--out out/px4] [--lock FILE]

PATH/TO/PX4-Autopilot is a checkout with build/px4_sitl_offline/bin/px4 or build/px4_sitl_default/bin/px4
(`make sitl-test` takes it from PX4_DIR). Without one, it says how to build one and exits 2.
"""

from __future__ import annotations

import argparse
import ctypes
import fcntl
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

if __package__ in (None, ""):  # run as a script: the repository's root, for tests.sitl.common
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from tests.sitl.common import ROOT, fly, measure, origin_args, plan_shots, shot_home, stop, table

DEFAULT_HOME = (47.39774, 8.54559, 489.4)  # PX4's own SITL default (Zurich), for shots without origin
BUILDS = ("px4_sitl_offline", "px4_sitl_default")  # the docs' offline overlay, or PX4's own SITL target
AIRFRAME, MODEL = "10040", "sihsim_quadx"
# The gimbal module as a MAVLink gimbal manager (protocol v2) driving AUX outputs, for a gimbal that
# levels itself (MNT_DO_STAB 0, PX4's default: with 1 PX4 subtracts the vehicle's attitude through
# MNT_TAU's filter, 5.9 deg rms of pitch in the orbit): SIH simulates no gimbal, so the camera is judged
# by what PX4 commanded, the gimbal_controls it logs.
# The position gains stiffer than PX4's defaults (0.95 and 1.0 /s; its limit is 2): SIH's estimate strays
# from the true velocity by 0.3-0.4 m/s, and a vehicle that follows its estimate loosely strays from the
# plan with it (the dolly 0.34 m rms at the defaults, 0.18 m with these; docs/autopilots.md). fly itself
# changes no gain.
PARAMS = {"MNT_MODE_IN": 4, "MNT_MODE_OUT": 0, "MNT_DO_STAB": 0, "MPC_XY_P": 1.8, "MPC_Z_P": 1.5}
# Shots that a vehicle with the SITL's defaults must not fly: silos' failsafe RTL at RTL_RETURN_ALT
# 30 m would cross a silo (fly's preflight says so and names the 33 m it needs).
SHOT_PARAMS = {"silos": {"RTL_RETURN_ALT": 35.0}}
CONNECT = "udpin:127.0.0.1:14550"  # PX4's GCS link sends from 18570 to 14550
# PX4 sets home about 2 s after start and accepts an arming from about 4.5 s ("heading estimate
# invalid" before): fly starts once the console says "home set", and this long after.
HOME_SET, SETTLE_S, START_TIMEOUT_S = b"home set", 4.0, 60.0
CLONE_NEWNET = 0x40000000
SIOCGIFFLAGS, SIOCSIFFLAGS, IFF_UP = 0x8913, 0x8914, 0x1
HOW_TO_GET_ONE = """No PX4 SITL found{where}.
Build one with PX4's own instructions (https://docs.px4.io/main/en/dev_setup/dev_env_linux_ubuntu.html):
  git clone --recursive https://github.com/PX4/PX4-Autopilot && cd PX4-Autopilot
  bash Tools/setup/ubuntu.sh --no-nuttx
  make px4_sitl_default
or offline, from mirrored source, with docs/autopilots.md's recipe ("PX4 SITL": five submodules, a
board overlay, cmake and ninja; about 7 minutes on 2 cores) into build/px4_sitl_offline;
then run (as root, for its network namespace): make sitl-test PX4_DIR=/path/to/PX4-Autopilot"""


def binary(px4_dir: Path) -> Path | None:
    found = [px4_dir / "build" / b / "bin" / "px4" for b in BUILDS]
    return next((p for p in found if p.exists()), None)


def isolate() -> str | None:
    """Moves this process (and so every PX4 and fly it starts) into a new network namespace with only
    loopback, up; returns why it could not (not root, no namespaces), or None."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.unshare(CLONE_NEWNET) != 0:
        return f"unshare(CLONE_NEWNET): {os.strerror(ctypes.get_errno())} (run as root, or with CAP_SYS_ADMIN)"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        ifreq = fcntl.ioctl(s, SIOCGIFFLAGS, struct.pack("16sH14x", b"lo", 0))
        flags = struct.unpack("16sH14x", ifreq)[1]
        fcntl.ioctl(s, SIOCSIFFLAGS, struct.pack("16sH14x", b"lo", flags | IFF_UP))
    return None


@contextmanager
def flight_lock(path: Path | None):
    """One flight at a time on a machine shared with other SITL runners: an flock on `path`."""
    if path is None:
        yield
        return
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


class Px4:
    """One PX4 SITL process (SIH) in a fresh folder, home and parameters from its environment."""

    def __init__(self, exe: Path, workdir: Path, home, params: dict[str, float]):
        self.rundir = workdir / "px4"
        shutil.rmtree(self.rundir, ignore_errors=True)
        self.rundir.mkdir(parents=True)
        env = {**os.environ, "PX4_SYS_AUTOSTART": AIRFRAME, "PX4_SIM_MODEL": MODEL,
               **{f"PX4_HOME_{k}": f"{v:.7f}" for k, v in zip(("LAT", "LON", "ALT"), home, strict=True)},
               **{f"PX4_PARAM_{k}": f"{v:g}" for k, v in params.items()}}
        self.log_path = workdir / "px4.log"
        self.log = open(self.log_path, "wb")  # noqa: SIM115 - lives as long as the process
        self.proc = subprocess.Popen([str(exe), "-d", "-w", str(self.rundir), str(exe.parents[1] / "etc")],
                                     env=env, stdin=subprocess.DEVNULL, stdout=self.log, stderr=subprocess.STDOUT)

    def wait_ready(self) -> bool:
        """Until the console says home is set and SETTLE_S more; False if PX4 died or never said it."""
        deadline = time.monotonic() + START_TIMEOUT_S
        while self.proc.poll() is None and time.monotonic() < deadline:
            if HOME_SET in (self.log_path.read_bytes()):
                time.sleep(SETTLE_S)
                return True
            time.sleep(0.5)
        return False

    def stop(self) -> None:
        stop(self.proc, self.log)

    def ulog(self) -> Path | None:
        logs = sorted(self.rundir.glob("log/*/*.ulg"), key=lambda p: p.stat().st_mtime)
        return logs[-1] if logs else None


def fly_one(exe: Path, shot: Path, plan: Path, mode: str, out: Path, lock: Path | None) -> dict:
    name = f"{plan.name.removesuffix('.plan.json')}-{mode}"
    work = out / name
    work.mkdir(parents=True, exist_ok=True)
    home, has_origin = shot_home(shot, DEFAULT_HOME)
    origin = origin_args(home, has_origin)
    row = {"flight": name, "shot": str(shot), "mode": mode, "home": list(home)}
    with flight_lock(lock):
        px4 = Px4(exe, work, home, {**PARAMS, **SHOT_PARAMS.get(shot.stem, {})})
        try:
            if px4.wait_ready():
                fly(plan, CONNECT, mode, work, origin, row)
            else:
                row["error"] = f"PX4 did not set home within {START_TIMEOUT_S:g} s (see {px4.log_path})"
        finally:
            px4.stop()
    log = px4.ulog()
    if log is not None:
        shutil.copy(log, work / "flight.ulg")  # beside fly's tlog, where trim.py looks
    measure(row, plan, {"ulog": work / "flight.ulg" if log else None, "tlog": work / "fly.tlog"}, origin)
    return row


def default_vehicle() -> str:
    """px4-sih, the profile of the SITL's defaults, once there is one."""
    from wyfiwyg_cli.shotfile.vehicle import PROFILES

    return "px4-sih" if "px4-sih" in PROFILES else "default"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--px4-dir", default=os.environ.get("PX4_DIR"))
    ap.add_argument("--shots", nargs="*", type=Path, default=sorted((ROOT / "shots").glob("*.yaml")))
    ap.add_argument("--modes", nargs="*", default=["stream", "mission"])
    ap.add_argument("--vehicle", default=None, help="plan for this profile (default: px4-sih, else default)")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "px4")
    ap.add_argument("--lock", type=Path, help="hold an flock on this file during each flight (a shared machine)")
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    args = ap.parse_args(argv)
    px4_dir = Path(args.px4_dir).expanduser() if args.px4_dir else None
    exe = binary(px4_dir) if px4_dir else None
    if exe is None:
        where = (f" in {px4_dir}/build/{{{','.join(BUILDS)}}}/bin/px4" if px4_dir else " (set PX4_DIR or --px4-dir)")
        print(HOW_TO_GET_ONE.format(where=where), file=sys.stderr)
        return 2
    why = isolate()
    if why:
        print(f"PX4 SITL binds its ports to every interface; it is flown only in a network namespace of its "
              f"own, which this process cannot make: {why}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    plans = args.out / "plans"
    if not plan_shots(args.shots, args.vehicle or default_vehicle(), plans):
        return 1
    flights = [(shot, mode) for shot in args.shots for mode in args.modes]
    rows = []
    for k, (shot, mode) in enumerate(flights, 1):
        print(f"[{k}/{len(flights)}] {shot.name} {mode}", file=sys.stderr, flush=True)
        rows.append(fly_one(exe, shot, plans / f"{shot.stem}.plan.json", mode, args.out, args.lock))
        print(table(rows[-1:]), file=sys.stderr, flush=True)
    print(table(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=2))
    return 0 if all(r.get("fly_exit") == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
