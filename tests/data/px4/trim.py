"""Re-create the trimmed real PX4 SITL logs of this folder: fly the shots on a PX4 SITL with
tests/sitl/px4.py, then cut its ULogs and fly's tlogs down to what the readers read.

    .venv/bin/python tests/data/px4/trim.py --px4-dir PATH/TO/PX4-Autopilot [--lock FILE]   # fly, then trim
    .venv/bin/python tests/data/px4/trim.py --flights DIR                                  # trim only

DIR is the --out folder of `tests/sitl/px4.py` (out/px4-logs when this script flies). Flying, it
also runs gimbal_probe.py on one more fresh PX4 (the gimbal pointed at known angles on the ground:
no shot of the current code commands PX4's gimbal) into DIR/gimbal-probe. The tests
(tests/e2e/test_px4_logs.py) read the trimmed copies and never run this script.

A ULog is a header (16 bytes: magic, version, start time), then messages of a uint16 size, a uint8
type and the payload: definitions (B flags, F formats, I and M information, P and Q parameters),
then data (A subscribes a topic instance to a msg_id, D is one sample of it, L and C are logged
texts, S sync, O dropouts, R unsubscribes). pyulog cannot write one, so this copies messages byte for
byte: the header and every definition but the formats nobody kept; the A and D messages of the topics
the reader reads (`ulog.TOPICS`, and vehicle_status for the modes flown), each at most at its KEEP rate,
from FLIGHT_PAD before take-off to FLIGHT_PAD after landing; the parameters changed in flight (P: what
fly set) and the logged texts of that window.
"""

from __future__ import annotations

import argparse
import json
import struct
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: the repository's root, for tests.*
    sys.path.insert(0, str(Path(__file__).resolve().parents[3]))
from tests.data.sitl.trim import trim_tlog

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
# Flown by this script, in both modes: short shots with an origin (PX4's home is put there).
SHOTS = ("dolly_facade",)
MODES = ("stream", "mission")
PROBE = "gimbal-probe"
# Topic -> the highest rate kept (Hz): the SITL logs vehicle_attitude at 250 Hz, far more than
# compare resamples (10 Hz) needs; None keeps every sample.
KEEP = {"vehicle_local_position": 10.0, "vehicle_global_position": 2.0, "vehicle_attitude": 20.0,
        "gimbal_device_attitude_status": 10.0, "gimbal_controls": None, "vehicle_status": None}
FLIGHT_PAD = 5.0  # s kept before take-off and after landing
AIRBORNE = 1.0  # m above the first position: in flight
HEADER = 16
DEFINITIONS = b"BFIMPQ"
PRIMITIVE = {"int8_t", "uint8_t", "int16_t", "uint16_t", "int32_t", "uint32_t", "int64_t", "uint64_t", "float",
             "double", "bool", "char"}
DATA_APPENDED = 1  # incompat_flags[0] bit: offsets into the file, which trimming would break


def _messages(data: bytes):
    """(offset, type, payload) of every message after the header."""
    i = HEADER
    while i + 3 <= len(data):
        size, kind = struct.unpack_from("<HB", data, i)
        yield i, kind, data[i + 3 : i + 3 + size]
        i += 3 + size


def _flight_window(path: Path) -> tuple[float, float]:
    """Log time (s) from FLIGHT_PAD before the first local position AIRBORNE above the first one
    to FLIGHT_PAD after the last."""
    import numpy as np
    from pyulog import ULog

    local = ULog(str(path), ["vehicle_local_position"]).get_dataset("vehicle_local_position").data
    t, up = local["timestamp"] * 1e-6, -(local["z"] - local["z"][0])
    airborne = t[up > AIRBORNE]
    if not len(airborne):  # the gimbal probe: all of it
        return float(np.min(t)), float(np.max(t))
    return float(airborne[0]) - FLIGHT_PAD, float(airborne[-1]) + FLIGHT_PAD


def _needed_formats(formats: dict[str, str], topics) -> set[str]:
    """The formats of the topics and every type nested in them."""
    need, todo = set(), [t for t in topics if t in formats]
    while todo:
        name = todo.pop()
        if name in need:
            continue
        need.add(name)
        for field in formats[name].split(";"):
            kind = field.split(" ")[0].split("[")[0]
            if field and kind not in PRIMITIVE and kind in formats:
                todo.append(kind)
    return need


def trim_ulog(src: Path, dst: Path) -> None:
    from wyfiwyg_cli.recordings.ulog import TOPICS

    lo, hi = _flight_window(src)
    keep = {t: KEEP.get(t) for t in (*TOPICS, "vehicle_status")}
    data = src.read_bytes()
    messages = list(_messages(data))
    formats = {}
    for _, kind, payload in messages:
        if kind == ord("F"):
            name, _, fields = payload.decode("utf-8", "replace").partition(":")
            formats[name] = fields
    needed = _needed_formats(formats, keep)
    out = bytearray(data[:HEADER])
    subscribed: dict[int, str] = {}  # msg_id -> topic of the kept A messages
    last: dict[int, float] = {}
    in_data = False
    for i, kind, payload in messages:
        raw = data[i : i + 3 + len(payload)]
        c = chr(kind)
        if c == "A":
            in_data = True
            multi, msg_id = struct.unpack_from("<BH", payload)
            name = payload[3:].decode()
            if name in keep and multi == 0:
                subscribed[msg_id] = name
                out += raw
        elif c == "D":
            msg_id, stamp = struct.unpack_from("<HQ", payload)
            topic = subscribed.get(msg_id)
            t = stamp * 1e-6
            if topic is None or not lo <= t <= hi:
                continue
            rate = keep[topic]
            if rate is None or t - last.get(msg_id, -1e9) >= 1.0 / rate - 1e-6:
                out += raw
                last[msg_id] = t
        elif c == "B":
            flags = bytearray(raw)
            flags[3 + 8] &= ~DATA_APPENDED & 0xFF  # incompat_flags[0], after 8 compat flags
            flags[3 + 16 : 3 + 40] = bytes(24)  # the appended data's offsets
            out += flags
        elif c == "F":
            if payload.decode("utf-8", "replace").partition(":")[0] in needed:
                out += raw
        elif c in "LC":
            stamp = struct.unpack_from("<Q", payload, 1 if c == "L" else 3)[0] * 1e-6
            if lo <= stamp <= hi:
                out += raw
        elif c in DEFINITIONS.decode() and (not in_data or c == "P"):
            out += raw  # the definitions, and parameters set in flight
    dst.write_bytes(bytes(out))


def probe_gimbal(px4_dir: str, flights: Path, lock: Path | None) -> None:
    """gimbal_probe.py next to a fresh PX4 in a network namespace of its own: its ULog is
    flights/gimbal-probe/flight.ulg."""
    import shutil
    import subprocess

    from tests.sitl import px4

    why = px4.isolate()
    if why:
        raise SystemExit(f"no network namespace for PX4: {why}")
    work = flights / PROBE
    work.mkdir(parents=True, exist_ok=True)
    with px4.flight_lock(lock):
        sitl = px4.Px4(px4.binary(Path(px4_dir)), work, px4.DEFAULT_HOME, px4.PARAMS)
        try:
            if sitl.wait_ready():
                subprocess.run([sys.executable, str(HERE / "gimbal_probe.py"), px4.CONNECT], timeout=120, check=True)
        finally:
            sitl.stop()
    shutil.copy(sitl.ulog(), work / "flight.ulg")


def trim_flights(flights: Path) -> tuple[list[tuple[Path, Path]], list[str]]:
    """Every flight of SHOTS and MODES that fly flew (its ULog, fly's tlog and the plan), and the
    gimbal probe; the (source, copy) pairs written, and the flights that failed, whose copies stay."""
    rows = {r["flight"]: r for r in json.loads((flights / "flights.json").read_text())}
    done, failed = [], []
    if (flights / PROBE / "flight.ulg").exists():
        trim_ulog(flights / PROBE / "flight.ulg", HERE / f"{PROBE}.trimmed.ulg")
        done.append((flights / PROBE / "flight.ulg", HERE / f"{PROBE}.trimmed.ulg"))
    for shot in SHOTS:
        for mode in MODES:
            row = rows.get(f"{shot}-{mode}", {})
            if row.get("fly_exit") != 0:
                failed.append(f"{shot}-{mode}: {row.get('error', 'not flown')}")
                continue
            folder = flights / f"{shot}-{mode}"
            for src, dst, trim in ((folder / "flight.ulg", HERE / f"{shot}-{mode}.trimmed.ulg", trim_ulog),
                                   (folder / "fly.tlog", HERE / f"{shot}-{mode}.trimmed.tlog", trim_tlog)):
                trim(src, dst)
                done.append((src, dst))
            (HERE / f"{shot}.plan.json").write_bytes((flights / "plans" / f"{shot}.plan.json").read_bytes())
    return done, failed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--px4-dir", help="fly the shots on this PX4 checkout first (tests/sitl/px4.py)")
    ap.add_argument("--flights", type=Path, default=ROOT / "out" / "px4-logs")
    ap.add_argument("--lock", type=Path, help="an flock held during each flight (tests/sitl/px4.py --lock)")
    args = ap.parse_args(argv)
    if args.px4_dir:
        from tests.sitl import px4

        lock = ["--lock", str(args.lock)] if args.lock else []
        rc = px4.main(["--px4-dir", args.px4_dir, "--out", str(args.flights), "--shots",
                       *[str(ROOT / "shots" / f"{s}.yaml") for s in SHOTS], "--modes", *MODES,
                       "--json", str(args.flights / "flights.json"), *lock])
        if rc == 2:
            return rc
        probe_gimbal(args.px4_dir, args.flights, args.lock)
    done, failed = trim_flights(args.flights)
    for src, dst in done:
        print(f"{dst}: {dst.stat().st_size} bytes (from {src.stat().st_size})")
    for flight in failed:
        print(f"not trimmed, fly failed (fly it again): {flight}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
