"""`load_terrain`: the files that cover a shot's area, sampled onto a regular local ENU grid.

The grid's nodes sit at whole multiples of the spacing from the origin, so that one spacing gives the
same nodes whatever the extent. Each node's height is the bilinear interpolation of its source's
four samples around it; where a node is, on each source's grid, is interpolated from a coarse lattice
of exact transforms (ENU -> WGS84 -> the file's CRS every LATTICE_M, errors below a millimetre over
kilometres), so that pyproj sees a few thousand points however fine the grid. The grid is filled a
strip of rows at a time, from bands of the file's rows read as the strips reach them.
"""

from __future__ import annotations

import contextlib
import math
import os
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin, enu_to_geodetic
from wyfiwyg_cli.terrain import geotiff, srtm
from wyfiwyg_cli.terrain.model import CORNERS, Extent, Terrain
from wyfiwyg_cli.terrain.source import Source

OVERSAMPLE = 3  # grid nodes per source sample step: resampling then errs by ~2 m p99 on 3" SRTM hills
MIN_SPACING_M = 1.0
MAX_POINTS = 16_000_000  # 64 MB of float32 heights; a default spacing coarsens to fit, a given one is exit 2
LATTICE_M = 250.0
CHUNK_POINTS = 1 << 16  # grid nodes sampled at a time (their temporaries: ~5 MB)
MAX_WINDOW_SAMPLES = 64 << 20  # a GeoTIFF window of more is read averaged down (time: ~2 s of inflating)
BAND_ROWS = 256  # rows of a file read at once (at least; whole blocks of it)
_EDGE = 1e-9  # of a sample step: a node this far past a file's last sample (rounding) is on it


def load_terrain(path: str | os.PathLike, origin: Origin, extent: Extent, *, spacing: float | None = None,
                 vertical_error_m: float | None = None) -> Terrain:
    """The ground over `extent` (ENU metres around `origin`) from an SRTM tile (.hgt, .hgt.zip), a
    GeoTIFF, or a folder of them (searched recursively; the finest files first, coarser ones filling
    what they leave). `spacing` is the grid's in metres (default: a third of the finest source's sample
    step, at least 1 m); `vertical_error_m` replaces the files' own figures. Exit 2 for a file that
    cannot be read, a void under the area or an area the files do not cover, naming the corner."""
    path = Path(path)
    if not all(math.isfinite(v) for v in (origin.lat, origin.lon, origin.alt)):
        raise ValueError(f"an origin needs finite coordinates, found {origin}")
    if spacing is not None and not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"a grid spacing must be a positive number of metres, found {spacing}")
    with contextlib.ExitStack() as stack:
        span = max(extent.east_max - extent.east_min, extent.north_max - extent.north_min)
        probe = _Lattice(origin, extent, max(LATTICE_M / 4, span / 256))  # where the files must reach
        sources = _open(path, probe, stack)
        step, notes = (spacing, []) if spacing else _default_spacing(sources, origin, extent)
        grid = _Lattice(origin, extent, step)
        if grid.points > MAX_POINTS:
            raise InputError(f"{path}: the ground over {_km(extent)} every {step:g} m is {grid.points:,} points, "
                             f"more than {MAX_POINTS:,}: a coarser spacing or a smaller area")
        heights, used, read_notes = _sample(path, sources, grid)
    error = vertical_error_m if vertical_error_m is not None else max(s.vertical_error_m for s in used)
    what = used[0].label if len(used) == 1 else f"{len(used)} files in {path} ({', '.join(s.label for s in used)})"
    heights.flags.writeable = False
    description = (f"{what}, sampled every {step:.3g} m over {_km(extent)}, ground "
                   f"{heights.min():.0f} to {heights.max():.0f} m AMSL (error about {error:g} m)"
                   + "".join(f"; {n}" for n in notes + read_notes))
    return Terrain(origin, extent, grid.east[0], grid.north[0], float(step), heights, float(error), description,
                   tuple(s.file() for s in used), path)


class _Lattice:
    """The grid's nodes, and a coarse lattice of them (every k-th, and the last) whose WGS84 positions
    are exact (`lat`, `lon`); `across` and `fine` interpolate a value at each lattice node onto grid rows."""

    def __init__(self, origin: Origin, extent: Extent, step: float):
        self.origin, self.extent, self.step = origin, extent, step
        i0, j0 = math.floor(extent.east_min / step), math.floor(extent.north_min / step)
        i1, j1 = max(math.ceil(extent.east_max / step), i0 + 1), max(math.ceil(extent.north_max / step), j0 + 1)
        self.east, self.north = np.arange(i0, i1 + 1) * step, np.arange(j0, j1 + 1) * step
        self.points = self.east.size * self.north.size
        k = max(1, int(LATTICE_M // step))
        self._cols, self._col_w = _coarse(self.east.size, k)
        self._rows, self._row_w = _coarse(self.north.size, k)
        ce, cn = np.meshgrid(self.east[self._cols[1]], self.north[self._rows[1]])
        lat, lon, _ = enu_to_geodetic(np.stack([ce, cn, np.zeros_like(ce)], axis=-1), origin)
        self.lat, self.lon = np.asarray(lat), np.asarray(lon)

    def across(self, coarse: np.ndarray) -> np.ndarray:
        """`coarse` (a value at each lattice node) interpolated along the lattice's rows to every column."""
        cols, w = self._cols[0], self._col_w
        return coarse[:, cols] * (1 - w) + coarse[:, cols + 1] * w

    def fine(self, across: np.ndarray, r0: int, r1: int) -> np.ndarray:
        """`across` (from `across`) interpolated between the lattice's rows to grid rows r0..r1-1."""
        cell, w = self._rows[0][r0:r1], self._row_w[r0:r1, None]
        return across[cell] * (1 - w) + across[cell + 1] * w


def _coarse(n: int, k: int):
    """For n nodes and a lattice of every k-th (and the last): ((each node's lattice cell, the lattice's
    node indices), each node's weight towards the next lattice node)."""
    nodes = np.unique(np.append(np.arange(0, n, k), n - 1))
    idx = np.arange(n)
    cell = np.clip(np.searchsorted(nodes, idx, side="right") - 1, 0, nodes.size - 2)
    w = (idx - nodes[cell]) / (nodes[cell + 1] - nodes[cell])
    return (cell, nodes), w


def _open(path: Path, probe: _Lattice, stack: contextlib.ExitStack) -> list[Source]:
    """The sources that may cover the area, finest first: the file named, or a folder's files whose
    grids reach the probe's lattice (SRTM tiles chosen by name before any is opened)."""
    if path.is_dir():
        files = sorted(p for p in path.rglob("*")
                       if p.is_file() and (srtm.is_tile_file(p) or geotiff.is_geotiff_file(p)))
        if not files:
            raise InputError(f"{path}: a folder without SRTM tiles (.hgt, .hgt.zip) or GeoTIFFs (.tif, .tiff)")
        lat = (probe.lat.min(), probe.lat.max())
        lon = (probe.lon.min(), probe.lon.max())
        wanted = []
        for p in files:
            if srtm.is_tile_file(p):
                la, lo = srtm.tile_corner(p)
                if la > lat[1] or la + 1 < lat[0] or lo > lon[1] or lo + 1 < lon[0]:
                    continue
            wanted.append(p)
    else:
        wanted = [path]
    sources = []
    for p in wanted:
        src = srtm.SrtmTile(p) if srtm.is_tile_file(p) or p.suffix.lower() == ".zip" else geotiff.GeoTiff(p)
        stack.callback(src.close)
        if path.is_dir() and _bounds(src, *src.pixel(probe.lat, probe.lon)) is None:
            continue
        sources.append(src)
    if not sources:
        raise _uncovered(path, [], probe, np.zeros((probe.north.size, probe.east.size), bool))
    return sorted(sources, key=lambda s: (s.spacing_m(probe.origin.lat), str(s.path)))


def _default_spacing(sources: list[Source], origin: Origin, extent: Extent) -> tuple[float, list[str]]:
    step = max(min(s.spacing_m(origin.lat) for s in sources) / OVERSAMPLE, MIN_SPACING_M)
    area = (extent.east_max - extent.east_min + 2 * step) * (extent.north_max - extent.north_min + 2 * step)
    if area / step**2 <= MAX_POINTS * 0.95:
        return float(f"{step:.3g}"), []
    coarse = float(f"{math.sqrt(area / (MAX_POINTS * 0.95)):.3g}")
    return coarse, [f"coarser than the {step:.3g} m the files would give, to keep within {MAX_POINTS:,} points"]


def _bounds(src: Source, col: np.ndarray, row: np.ndarray):
    """The window (r0, r1, c0, c1) of samples that points at these positions need, or None when they
    are all off the source's grid. A node's position is a weighted mean of the lattice's around it,
    so the bounds of those hold it."""
    ok = np.isfinite(col) & np.isfinite(row)
    if not ok.any():
        return None
    lo_c, hi_c, lo_r, hi_r = col[ok].min(), col[ok].max(), row[ok].min(), row[ok].max()
    if hi_c < -_EDGE or hi_r < -_EDGE or lo_c > src.cols - 1 + _EDGE or lo_r > src.rows - 1 + _EDGE:
        return None
    c0 = min(max(math.floor(lo_c), 0), src.cols - 2)
    r0 = min(max(math.floor(lo_r), 0), src.rows - 2)
    return r0, max(min(math.floor(hi_r) + 2, src.rows), r0 + 2), c0, max(min(math.floor(hi_c) + 2, src.cols), c0 + 2)


def _sample(path: Path, sources: list[Source], grid: _Lattice) -> tuple[np.ndarray, list[Source], list[str]]:
    """Each node from the first source (finest first) that holds it, a strip of grid rows at a time;
    exit 2 for a node left void or off every file. Also the sources used, and notes of windows read
    coarser than the file."""
    rows, cols = grid.north.size, grid.east.size
    heights = np.full((rows, cols), np.nan, dtype=np.float32)
    owner = None  # where some source is void: 1 + that source's number (allocated at the first void)
    used, notes = [], []
    per_chunk = max(1, CHUNK_POINTS // cols)
    for number, src in enumerate(sources):
        col, row = src.pixel(grid.lat, grid.lon)
        whole = _bounds(src, col, row)
        if whole is None:
            continue
        bands = _Bands(src, whole)
        if bands.every > 1:
            notes.append(f"{src.path.name} averaged over {bands.every} x {bands.every} samples (a window of "
                         f"{(whole[1] - whole[0]) * (whole[3] - whole[2]):,} samples)")
        col, row = grid.across(np.nan_to_num(col, nan=-1e9)), grid.across(np.nan_to_num(row, nan=-1e9))
        filled = False
        for a in range(0, rows, per_chunk):
            b = min(rows, a + per_chunk)
            todo = np.isnan(heights[a:b])
            if not todo.any():
                continue
            u, v = bands.position(grid.fine(col, a, b), grid.fine(row, a, b))
            on = todo & bands.holds(u, v)
            if not on.any():
                continue
            everywhere = bool(on.all())
            h = bands.bilinear(u, v) if everywhere else bands.bilinear(u[on], v[on])
            ok = np.isfinite(h)
            filled |= bool(ok.any())
            if everywhere and ok.all():
                heights[a:b] = h
                continue
            idx = np.flatnonzero(on)
            h, ok = h.ravel(), ok.ravel()
            heights[a:b].flat[idx[ok]] = h[ok]
            if not ok.all():
                owner = np.zeros((rows, cols), dtype=np.int16) if owner is None else owner
                mine = owner[a:b].flat[idx[~ok]]
                owner[a:b].flat[idx[~ok]] = np.where(mine == 0, number + 1, mine)
        del bands  # its samples, before the next file's
        if filled:
            used.append(src)
    missing = np.isnan(heights)
    if missing.any():
        if owner is not None and (missing & (owner > 0)).any():
            raise _voids(missing & (owner > 0), owner, sources, grid)
        raise _uncovered(path, sources, grid, ~missing)
    return heights, used, notes


class _Bands:
    """A source's samples under a window's columns, read a band of whole block rows at a time and kept
    while the grid's strips need them: strips move monotonically over the file, so each of its blocks
    is inflated once and memory holds a band or two, never the window. A window of more than
    MAX_WINDOW_SAMPLES is read averaged over `every` x `every` samples, in blocks counted from the
    file's corner (its last partial block dropped); positions u, v are on that grid (the file's own
    when every is 1)."""

    def __init__(self, src: Source, whole: tuple[int, int, int, int]):
        r0, r1, c0, c1 = whole
        self.src = src
        self.every = e = max(1, math.ceil(math.sqrt((r1 - r0) * (c1 - c0) / MAX_WINDOW_SAMPLES))) \
            if src.decimates else 1
        # An averaged sample's centre is half a block in: a block more each side holds the window's edges.
        self.c0 = max(c0 // e * e - e, 0) if e > 1 else c0
        self.cols = (min(-(-c1 // e) * e + e, src.cols // e * e) - self.c0) // e if e > 1 else c1 - c0
        self.rows = src.rows // e if e > 1 else src.rows
        height = src.block_rows * -(-BAND_ROWS // src.block_rows)
        while height % e:
            height += src.block_rows
        self.band = height // e  # rows of u, v a band holds
        self.held: dict[int, np.ndarray] = {}  # band -> its rows and the next band's first
        self.first_rows: dict[int, np.ndarray] = {}  # band -> its first row (the band before needs it)

    def position(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e = self.every
        return (x - self.c0 + 0.5) / e - 0.5, (y + 0.5) / e - 0.5

    def holds(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (u >= -_EDGE) & (u <= self.cols - 1 + _EDGE) & (v >= -_EDGE) & (v <= self.rows - 1 + _EDGE)

    def bilinear(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Heights at positions (u, v) on the band's grid, each from the band holding its row below."""
        band = np.clip(np.floor(v), 0, self.rows - 2).astype(np.intp) // self.band
        first, last = int(band.min()), int(band.max())
        for k in [k for k in self.held if not first <= k <= last]:
            del self.held[k]
        for k in range(first, last + 1):
            if k not in self.held:
                self.held[k] = self._extended(k)
        if first == last:
            return _bilinear(self.held[first], u, v - first * self.band)
        out = np.empty(u.shape)
        for k in range(first, last + 1):
            mine = band == k
            out[mine] = _bilinear(self.held[k], u[mine], v[mine] - k * self.band)
        return out

    def _extended(self, k: int) -> np.ndarray:
        """Band k's rows and the next band's first, so that every cell whose lower row is in band k is
        in it (that row read alone if the next band has not been: the first band, or a south-up file)."""
        rows = self._read(k, self.band)
        if (k + 1) * self.band >= self.rows:
            return rows
        if k + 1 not in self.first_rows:
            self.first_rows[k + 1] = self._read(k + 1, 1)
        return np.concatenate([rows, self.first_rows[k + 1]])

    def _read(self, k: int, count: int) -> np.ndarray:
        """The first `count` rows of band k."""
        e, top = self.every, k * self.band
        bottom = min(top + count, self.rows)
        if e == 1:
            rows = self.src.read(top, bottom, self.c0, self.c0 + self.cols)
        else:
            rows = self.src.read(top * e, bottom * e, self.c0, self.c0 + self.cols * e, (bottom - top, self.cols))
        self.first_rows[k] = rows[:1].copy()
        return rows


def _bilinear(samples: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    rows, cols = samples.shape
    i = np.clip(np.floor(x), 0, cols - 2).astype(np.intp)
    j = np.clip(np.floor(y), 0, rows - 2).astype(np.intp)
    fx, fy = np.clip(x - i, 0, 1), np.clip(y - j, 0, 1)
    top = samples[j, i] * (1 - fx) + samples[j, i + 1] * fx
    bottom = samples[j + 1, i] * (1 - fx) + samples[j + 1, i + 1] * fx
    return top * (1 - fy) + bottom * fy  # NaN where any of the four is void


def _where(grid: _Lattice, e: float, n: float) -> str:
    lat, lon, _ = enu_to_geodetic(np.array([e, n, 0.0]), grid.origin)
    return f"{e:.0f} m east, {n:.0f} m north of the origin; lat {float(lat):.6f}, lon {float(lon):.6f}"


def _voids(holes: np.ndarray, owner: np.ndarray, sources: list[Source], grid: _Lattice) -> InputError:
    first = int(np.flatnonzero(holes)[0])
    src = sources[int(owner.flat[first]) - 1]
    j, i = divmod(first, grid.east.size)
    return InputError(f"{src.path}: voids (no data) under the area asked for: the ground is unknown at "
                      f"{int(holes.sum()):,} of its {holes.size:,} points every {grid.step:g} m, the first at "
                      f"{_where(grid, grid.east[i], grid.north[j])}; fill them (gdal_fillnodata) or give a model "
                      "that holds them")


def _uncovered(path: Path, sources: list[Source], grid: _Lattice, covered: np.ndarray) -> InputError:
    """Exit 2 naming the first corner of the area off every file (or else a point inside it)."""
    corner_nodes = dict(zip(CORNERS, ((0, 0), (0, -1), (-1, -1), (-1, 0)), strict=True))
    off = [name for name, (j, i) in corner_nodes.items() if not covered[j, i]]
    if off:
        e, n = grid.extent.corners()[off[0]]
        where = f"its {off[0]} corner" + (f" (and {', '.join(off[1:])})" if off[1:] else "")
    else:
        j, i = divmod(int(np.flatnonzero(~covered)[0]), grid.east.size)
        e, n, where = grid.east[i], grid.north[j], "a point inside it"
    holds = "; ".join(f"{s.label}: {s.coverage()}" for s in sources[:4]) or "no file near it"
    more = f" and {len(sources) - 4} more" if len(sources) > 4 else ""
    return InputError(f"{path}: does not cover the area asked for, {where} ({_where(grid, e, n)}); "
                      f"it holds {holds}{more}")


def _km(extent: Extent) -> str:
    return f"{(extent.east_max - extent.east_min) / 1e3:.1f} x {(extent.north_max - extent.north_min) / 1e3:.1f} km"
