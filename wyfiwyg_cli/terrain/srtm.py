"""SRTM tiles as ground stations cache them: `S36E149.hgt`, or `S36E149.hgt.zip` holding it.

A tile is a square of n x n big-endian int16 heights (n = 1201 at 3 arc-seconds, 3601 at 1), rows
from the north edge to the south edge, each row west to east; it is named after its south-west corner
and its edges are samples shared with its neighbours; -32768 is a void. The name is the only
georeference, so a name that is not a tile's, or a size that is not n^2 samples, is exit 2. Heights
are metres above the EGM96 geoid, taken as metres AMSL.
"""

from __future__ import annotations

import math
import re
import zipfile
import zlib
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.fileio import check_input
from wyfiwyg_cli.terrain.model import TerrainFile

SAMPLES = {1201: 3, 3601: 1}  # samples a side -> arc-seconds between them
VOID = -32768
# SRTM's specified absolute vertical error, 90% of points (Farr et al. 2007, Rev. Geophys. 45 RG2004:
# 16 m; measured 6 to 9 m over Australia). The ground model's error a clearance must allow for.
VERTICAL_ERROR_M = 16.0
EARTH_M_PER_DEG = 111_195.0  # mean-radius metres per degree of latitude (for spacings, not positions)
NAME = re.compile(r"^([NS])(\d{2})([EW])(\d{3})(?:[._-].*)?\.hgt(?:\.zip)?$", re.IGNORECASE)


def is_tile_file(path: Path) -> bool:
    name = path.name.lower()
    return name.endswith(".hgt") or name.endswith(".hgt.zip")


def tile_corner(path: Path) -> tuple[int, int]:
    """The (lat, lon) of the tile's south-west corner from its name, or exit 2."""
    m = NAME.match(path.name)
    lat = lon = None
    if m:
        lat = int(m[2]) * (1 if m[1].upper() == "N" else -1)
        lon = int(m[4]) * (1 if m[3].upper() == "E" else -1)
    if lat is None or not (-90 <= lat <= 89 and -180 <= lon <= 179):
        raise InputError(f"{path}: not an SRTM tile's name: a tile is named after its south-west corner, "
                         "like S36E149.hgt or N45W123.hgt.zip, and that name is its only georeference")
    return lat, lon


def _samples(path: Path, nbytes: int) -> int:
    n = next((n for n in SAMPLES if 2 * n * n == nbytes), None)
    if n is None:
        side = math.isqrt(nbytes // 2)
        shape = f"{side} x {side} samples" if 2 * side * side == nbytes else "not a square of 16-bit samples"
        raise InputError(f"{path}: {nbytes:,} bytes of heights ({shape}): an SRTM tile is 1201 x 1201 "
                         "(3 arc-second, 2,884,802 bytes) or 3601 x 3601 (1 arc-second, 25,934,402 bytes)")
    return n


class SrtmTile:
    """One tile (plain or zipped); opening reads only its name and size, `read` its samples."""

    decimates = False  # a whole tile is 26 MB at most
    block_rows = 1

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.lat0, self.lon0 = tile_corner(self.path)
        check_input(self.path, "an SRTM tile")
        self._file = TerrainFile.of(self.path)
        self.zipped = self.path.name.lower().endswith(".zip")
        self._grid: np.ndarray | None = None
        if self.zipped:
            self._member, nbytes = self._zip_member()
        else:
            nbytes = self._file.size
        self.rows = self.cols = n = _samples(self.path, nbytes)
        ns, ew = "N" if self.lat0 >= 0 else "S", "E" if self.lon0 >= 0 else "W"
        tile = f"{ns}{abs(self.lat0):02d}{ew}{abs(self.lon0):03d}"
        self.label = f'SRTM {SAMPLES[n]}" tile {tile} ({self.path.name})'
        self.vertical_error_m = VERTICAL_ERROR_M

    def _zip_member(self) -> tuple[str, int]:
        try:
            with zipfile.ZipFile(self.path) as zf:
                members = [i for i in zf.infolist() if i.filename.lower().endswith(".hgt")]
        except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
            raise InputError(f"{self.path}: not a readable zip archive ({exc})") from None
        if len(members) != 1:
            found = ", ".join(i.filename for i in members) or "none"
            raise InputError(f"{self.path}: a zipped SRTM tile holds one .hgt file, this one {len(members)} ({found})")
        inner = Path(members[0].filename)
        if NAME.match(inner.name) and tile_corner(inner) != (self.lat0, self.lon0):
            raise InputError(f"{self.path}: holds {inner.name}, another tile than its name says")
        return members[0].filename, members[0].file_size

    def file(self) -> TerrainFile:
        return self._file

    def pixel(self, lat, lon):
        step = self.rows - 1
        return (np.asarray(lon, float) - self.lon0) * step, (self.lat0 + 1 - np.asarray(lat, float)) * step

    def spacing_m(self, lat: float) -> float:
        return EARTH_M_PER_DEG / (self.rows - 1) * min(1.0, math.cos(math.radians(lat)))

    def coverage(self) -> str:
        return f"lat {self.lat0}..{self.lat0 + 1}, lon {self.lon0}..{self.lon0 + 1}"

    def read(self, r0: int, r1: int, c0: int, c1: int, out_shape=None) -> np.ndarray:
        n = self.cols
        if self.zipped:
            rows = self._unzipped()[r0:r1]
        else:  # only the rows asked for, from their offset
            want = 2 * n * (r1 - r0)
            try:
                with open(self.path, "rb") as fh:
                    fh.seek(2 * n * r0)
                    data = fh.read(want)
            except OSError as exc:
                raise InputError(f"{self.path}: cannot read: {exc.strerror or exc}") from None
            if len(data) != want:
                raise InputError(f"{self.path}: shorter than its {n} x {n} samples (changed while read?)")
            rows = np.frombuffer(data, dtype=">i2").reshape(r1 - r0, n)
        window = rows[:, c0:c1]
        out = window.astype(np.float32)
        out[window == VOID] = np.nan
        return out

    def _unzipped(self) -> np.ndarray:
        """The whole tile (a zip's member inflates only from its start, and to its end to check its CRC)."""
        if self._grid is None:
            n = self.rows
            grid = np.empty((n, n), dtype=">i2")
            into, done = memoryview(grid).cast("B"), 0
            try:  # inflated a MiB at a time straight into the grid (the member's size was checked)
                with zipfile.ZipFile(self.path) as zf, zf.open(self._member) as fh:
                    while done < len(into) and (got := fh.readinto(into[done:done + (1 << 20)])):
                        done += got
                    extra = fh.read(1)  # the end, where zipfile checks the CRC
            except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, NotImplementedError) as exc:
                raise InputError(f"{self.path}: a damaged zip archive ({exc})") from None
            if done != len(into) or extra:
                raise InputError(f"{self.path}: {self._member} does not inflate to its {2 * n * n:,} bytes")
            self._grid = grid
        return self._grid

    def close(self) -> None:
        self._grid = None
