"""The ground in a shot's local frame: a regular ENU grid of heights (metres AMSL) with bilinear
queries, the area asked for (`Extent`), and the files it came from with their content hash."""

from __future__ import annotations

import functools
import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin

CORNERS = ("south-west", "south-east", "north-east", "north-west")
_EDGE = 1e-9  # of a grid step: a point this far past the last node (rounding) is still on the grid


@dataclass(frozen=True)
class Extent:
    """An ENU bounding box in metres from the origin (the caller adds its margins)."""

    east_min: float
    east_max: float
    north_min: float
    north_max: float

    def __post_init__(self):
        vals = (self.east_min, self.east_max, self.north_min, self.north_max)
        if not all(math.isfinite(v) for v in vals) or self.east_min > self.east_max or self.north_min > self.north_max:
            raise ValueError(f"an extent needs finite min <= max in east and north, found {vals}")

    @classmethod
    def around(cls, east, north, margin: float = 0.0) -> Extent:
        """The box around every point (east, north in metres) grown by `margin` metres on each side."""
        e, n = np.asarray(east, float).ravel(), np.asarray(north, float).ravel()
        if e.size == 0 or n.size == 0:
            raise ValueError("an extent around no points")
        return cls(float(e.min()) - margin, float(e.max()) + margin, float(n.min()) - margin, float(n.max()) + margin)

    def padded(self, margin: float) -> Extent:
        return Extent(self.east_min - margin, self.east_max + margin, self.north_min - margin, self.north_max + margin)

    def corners(self) -> dict[str, tuple[float, float]]:
        """Each corner's name ("south-west", …, counter-clockwise) -> (east, north)."""
        return dict(zip(CORNERS, ((self.east_min, self.north_min), (self.east_max, self.north_min),
                                  (self.east_max, self.north_max), (self.east_min, self.north_max)), strict=True))


_HASHES: dict[tuple[str, int, int], str] = {}


@dataclass(frozen=True)
class TerrainFile:
    """One file a model was read from, as it was when read (size and modification time)."""

    path: Path
    size: int
    mtime_ns: int

    @classmethod
    def of(cls, path: str | os.PathLike) -> TerrainFile:
        st = os.stat(path)
        return cls(Path(path), st.st_size, st.st_mtime_ns)

    def sha256(self) -> str:
        """sha256 of the file's bytes (hex), read in 1 MiB pieces (about 1 s a GB) and remembered.
        Exit 2 if the file has changed since its heights were read: the hash would not be of them."""
        key = (str(self.path), self.size, self.mtime_ns)
        if key not in _HASHES:
            try:
                if TerrainFile.of(self.path) != self:
                    raise InputError(f"{self.path}: changed since its heights were read; load the ground again")
                digest = hashlib.sha256()
                with open(self.path, "rb") as fh:
                    for block in iter(functools.partial(fh.read, 1 << 20), b""):
                        digest.update(block)
            except OSError as exc:
                raise InputError(f"{self.path}: cannot read: {exc.strerror or exc}") from None
            _HASHES[key] = digest.hexdigest()
        return _HASHES[key]


@dataclass(frozen=True, eq=False)
class Terrain:
    """The ground under a shot: heights (m AMSL) at the nodes east0 + i*spacing, north0 + j*spacing
    (`heights[j, i]`, rows from south to north), read-only, bilinear between them."""

    origin: Origin | None
    extent: Extent  # the area asked for; the grid's area (`grid_extent`) holds it
    east0: float
    north0: float
    spacing: float  # m between nodes, east and north alike
    heights: np.ndarray = field(repr=False)  # (rows north, cols east) float32, m AMSL
    vertical_error_m: float = 0.0  # the source's own error (1 sigma-ish, m): SRTM about 16
    description: str = "ground"
    files: tuple[TerrainFile, ...] = ()
    source: Path | None = None  # what the caller named: a file or a folder

    @classmethod
    def from_grid(cls, heights, spacing: float, east0: float = 0.0, north0: float = 0.0, *,
                  origin: Origin | None = None, vertical_error_m: float = 0.0,
                  description: str = "synthetic ground") -> Terrain:
        """A model from an array of heights (rows south to north), for tests and synthetic scenes."""
        h = np.array(heights, dtype=np.float32)
        if h.ndim != 2 or min(h.shape) < 2 or not np.isfinite(h).all() or not spacing > 0:
            raise ValueError("a ground grid needs at least 2 x 2 finite heights and a positive spacing")
        h.flags.writeable = False
        rows, cols = h.shape
        ext = Extent(east0, east0 + (cols - 1) * spacing, north0, north0 + (rows - 1) * spacing)
        return cls(origin, ext, float(east0), float(north0), float(spacing), h, vertical_error_m, description)

    @property
    def east(self) -> np.ndarray:
        return self.east0 + self.spacing * np.arange(self.heights.shape[1])

    @property
    def north(self) -> np.ndarray:
        return self.north0 + self.spacing * np.arange(self.heights.shape[0])

    @property
    def grid_extent(self) -> Extent:
        """The area every query may ask about (at least `extent`)."""
        rows, cols = self.heights.shape
        return Extent(self.east0, self.east0 + (cols - 1) * self.spacing,
                      self.north0, self.north0 + (rows - 1) * self.spacing)

    @functools.cached_property
    def sha256(self) -> str:
        """The content hash a plan records: for one file its sha256 (as `sha256sum` prints it), for
        several the sha256 of their `sha256sum` listing (`<hash>  <name>` lines, sorted by name, names
        relative to the folder named). Computed when first asked: a multi-GB GeoTIFF takes seconds."""
        if len(self.files) == 1:
            return self.files[0].sha256()
        base = self.source if self.source is not None and self.source.is_dir() else None
        lines = sorted(f"{f.sha256()}  {f.path.relative_to(base) if base else f.path}\n" for f in self.files)
        return hashlib.sha256("".join(lines).encode("utf-8")).hexdigest()

    def covers(self, e, n) -> np.ndarray:
        """Whether each point (m east, north) is on the grid (booleans, broadcast shape)."""
        x, y = self._fractional(e, n)
        rows, cols = self.heights.shape
        return (x >= -_EDGE) & (x <= cols - 1 + _EDGE) & (y >= -_EDGE) & (y <= rows - 1 + _EDGE)

    def height(self, e, n) -> np.ndarray:
        """Ground height (m AMSL) under each point, bilinear between the four nodes around it.
        Exit 2 naming the first point off the grid."""
        fx, fy, h00, h10, h01, h11 = self._cell(e, n)
        return _scalar((h00 * (1 - fx) + h10 * fx) * (1 - fy) + (h01 * (1 - fx) + h11 * fx) * fy)

    def above(self, p, takeoff_amsl: float) -> np.ndarray:
        """How far ENU points (..., 3), whose `up` is metres above a take-off point at `takeoff_amsl`
        (m AMSL), are above this ground: `takeoff_amsl + up - height(e, n)`."""
        p = np.asarray(p, float)
        return takeoff_amsl + p[..., 2] - self.height(p[..., 0], p[..., 1])

    def gradient(self, e, n) -> tuple[np.ndarray, np.ndarray]:
        """(d height / d east, d height / d north), dimensionless: the exact derivative of the bilinear
        patch under each point (on a line between cells, the cell east or north of it)."""
        fx, fy, h00, h10, h01, h11 = self._cell(e, n)
        s = self.spacing
        return (_scalar(((h10 - h00) * (1 - fy) + (h11 - h01) * fy) / s),
                _scalar(((h01 - h00) * (1 - fx) + (h11 - h10) * fx) / s))

    def _fractional(self, e, n) -> tuple[np.ndarray, np.ndarray]:
        e, n = np.broadcast_arrays(np.asarray(e, dtype=float), np.asarray(n, dtype=float))
        return (e - self.east0) / self.spacing, (n - self.north0) / self.spacing

    def _cell(self, e, n):
        x, y = self._fractional(e, n)
        rows, cols = self.heights.shape
        inside = (x >= -_EDGE) & (x <= cols - 1 + _EDGE) & (y >= -_EDGE) & (y <= rows - 1 + _EDGE)
        if not inside.all():
            k = np.flatnonzero(~inside.ravel())[0]
            g = self.grid_extent
            pe = self.east0 + x.ravel()[k] * self.spacing
            pn = self.north0 + y.ravel()[k] * self.spacing
            raise InputError(f"the point ({pe:.1f} m east, {pn:.1f} m north) is outside the ground model "
                             f"(east {g.east_min:.0f} to {g.east_max:.0f} m, north {g.north_min:.0f} to "
                             f"{g.north_max:.0f} m; {self.description}): load it over an area that holds "
                             "every point asked")
        i = np.clip(np.floor(x), 0, cols - 2).astype(np.intp)
        j = np.clip(np.floor(y), 0, rows - 2).astype(np.intp)
        fx, fy = np.clip(x - i, 0.0, 1.0), np.clip(y - j, 0.0, 1.0)
        h = self.heights
        return fx, fy, h[j, i].astype(float), h[j, i + 1].astype(float), h[j + 1, i].astype(float), \
            h[j + 1, i + 1].astype(float)


def _scalar(a: np.ndarray):
    """A 0-d result as a numpy float, any other as the array."""
    return a[()] if a.ndim == 0 else a
