"""Re-create the trimmed real ArduCopter SITL logs of this folder from the full ones.

    .venv/bin/python tests/data/sitl/trim.py [SOURCE_DIR] [--terrain FLIGHTS_DIR]

SOURCE_DIR defaults to /work/shared/data/ardupilot-sitl (its README says how they were flown);
FLIGHTS_DIR is the --out folder of `tests/sitl/flights.py --shots shots/hillside.yaml`, whose
flights over the terrain model are trimmed with their TERR messages too (TERRAIN_LOGS). The tests
read the trimmed copies (tests/e2e/test_real_logs.py, tests/e2e/test_terrain_flights.py) and never
run this script. It keeps, byte for byte, only what the readers read:

- DataFlash .BIN: the format and unit definitions (FMT, FMTU, UNIT, MULT), every parameter (PARM:
  the reader takes the mount type MNT1_TYPE from them), and the messages `dataflash.TYPES` names
  (POS, GPS, ATT, MNT) from FLIGHT_PAD before take-off to FLIGHT_PAD after landing;
- .tlog: the records of the messages `tlog.TYPES` names, all of them (the ground part too: the
  reader's cleaning is part of what the tests exercise).
"""

from __future__ import annotations

import os
import struct
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = Path("/work/shared/data/ardupilot-sitl")
LOGS = {  # source file -> trimmed copy
    "stream-guided.BIN": "stream-guided.trimmed.BIN",
    "mission-auto.BIN": "mission-auto.trimmed.BIN",
    "orbit-stream-gcs.tlog": "orbit-stream-gcs.trimmed.tlog",
}
# flights.py's flight folder -> trimmed copy: flown over the terrain model, with the vehicle's terrain
TERRAIN_LOGS = {"hillside-mission": "hillside-mission.trimmed.BIN", "hillside-stream": "hillside-stream.trimmed.BIN"}
TERRAIN_TYPES = ("TERR",)  # the vehicle's terrain height under it (TerrH) and its database's state
# The vehicle's own terrain database that fly filled (AP_Terrain's disk file, 2048-byte blocks), kept
# as its written blocks only
TERRAIN_DAT = ("hillside-mission", "S36E149.DAT", "hillside-mission.S36E149.trimmed.DAT")
DAT_BLOCK = 2048
DEFINITIONS = {"FMT", "FMTU", "UNIT", "MULT", "PARM"}  # kept from the whole log
FLIGHT_PAD = 10.0  # s kept before take-off and after landing
AIRBORNE = 1.0  # m above home: in flight
FMT_TYPE, FMT_LENGTH = 128, 89  # the FMT message defines itself with this id and length


def _flight_window(path: Path) -> tuple[float, float]:
    """TimeUS (s) from FLIGHT_PAD before the first POS above AIRBORNE to FLIGHT_PAD after the last."""
    from pymavlink import DFReader

    log = DFReader.DFReader_binary(str(path))
    airborne = []
    while (m := log.recv_match(type=["POS"])) is not None:
        if m.RelHomeAlt > AIRBORNE:
            airborne.append(m.TimeUS * 1e-6)
    return airborne[0] - FLIGHT_PAD, airborne[-1] + FLIGHT_PAD


def trim_dataflash(src: Path, dst: Path, extra: tuple[str, ...] = ()) -> None:
    from wyfiwyg_cli.recordings.dataflash import TYPES

    lo, hi = _flight_window(src)
    timed = (set(TYPES) | set(extra)) - DEFINITIONS
    data = src.read_bytes()
    lengths, names = {FMT_TYPE: FMT_LENGTH}, {FMT_TYPE: "FMT"}
    out = bytearray()
    i = 0
    while i + 3 <= len(data):
        size = lengths.get(data[i + 2]) if data[i : i + 2] == b"\xa3\x95" else None
        if size is None:  # not at a message (a damaged byte): step on to the next header
            i += 1
            continue
        msg = data[i : i + size]
        if data[i + 2] == FMT_TYPE:
            kind, length, name = struct.unpack_from("<BB4s", msg, 3)
            lengths[kind], names[kind] = length, name.rstrip(b"\0").decode()
        name = names[data[i + 2]]
        # Every message read by time starts with its TimeUS (uint64).
        if name in DEFINITIONS or (name in timed and lo <= struct.unpack_from("<Q", msg, 3)[0] * 1e-6 <= hi):
            out += msg
        i += size
    dst.write_bytes(bytes(out))


def trim_terrain_dat(src: Path, dst: Path) -> None:
    """The blocks of an AP_Terrain degree file that hold data (a non-zero bitmap), byte for byte."""
    data = src.read_bytes()
    blocks = (data[k : k + DAT_BLOCK] for k in range(0, len(data) - DAT_BLOCK + 1, DAT_BLOCK))
    dst.write_bytes(b"".join(b for b in blocks if struct.unpack_from("<Q", b)[0]))


def _packet_size(data: bytes, i: int) -> tuple[int, int]:
    """Length and message id of the MAVLink 1 or 2 packet at data[i]."""
    if data[i] == 0xFE:
        return 8 + data[i + 1], data[i + 5]
    signed = data[i + 2] & 0x01
    return 12 + data[i + 1] + 13 * signed, int.from_bytes(data[i + 7 : i + 10], "little")


def trim_tlog(src: Path, dst: Path) -> None:
    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import ardupilotmega

    from wyfiwyg_cli.recordings.tlog import TYPES

    ids = {getattr(ardupilotmega, f"MAVLINK_MSG_ID_{t}") for t in TYPES}
    data = src.read_bytes()
    out = bytearray()
    i = 0
    while i + 10 <= len(data):
        size, msgid = _packet_size(data, i + 8)
        if msgid in ids:
            out += data[i : i + 8 + size]
        i += 8 + size
    dst.write_bytes(bytes(out))


def main(source: Path = SOURCE, flights: Path | None = None) -> None:
    done = []
    if flights is None:
        for name, trimmed in LOGS.items():
            (trim_tlog if name.endswith(".tlog") else trim_dataflash)(source / name, HERE / trimmed)
            done.append((source / name, HERE / trimmed))
    else:
        for folder, trimmed in TERRAIN_LOGS.items():
            src = max((flights / folder / "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
            trim_dataflash(src, HERE / trimmed, TERRAIN_TYPES)
            done.append((src, HERE / trimmed))
        folder, name, trimmed = TERRAIN_DAT
        trim_terrain_dat(flights / folder / "terrain" / name, HERE / trimmed)
        done.append((flights / folder / "terrain" / name, HERE / trimmed))
    for src, dst in done:
        print(f"{dst}: {dst.stat().st_size} bytes (from {src.stat().st_size})")


if __name__ == "__main__":
    args = sys.argv[1:]
    terrain = Path(args.pop(args.index("--terrain") + 1)) if "--terrain" in args else None
    if "--terrain" in args:
        args.remove("--terrain")
    main(Path(args[0]) if args else SOURCE, terrain)
