"""GeoTIFF elevation models in any coordinate reference system (a national LIDAR DTM or DSM, Copernicus
GLO-30), through rasterio, with pyproj for the transform from WGS84; only the window asked for is
read, a band of its rows at a time, so that a file of several GB costs the band's memory.

Band 1 holds the heights; its nodata value, NaN and any mask band are voids. Heights are scaled by the
band's scale and offset and converted to metres from the band's unit or the vertical CRS's (feet,
US survey feet), else taken as metres; their datum is taken as mean sea level, as SRTM's is.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.fileio import check_input
from wyfiwyg_cli.terrain.model import TerrainFile

SUFFIXES = (".tif", ".tiff")
# A GeoTIFF does not say how good its heights are: take SRTM's figure (16 m, see srtm.py), the
# safe side for a clearance; a LIDAR DTM is nearer 0.2 m and Copernicus GLO-30 about 4 m (LE90).
VERTICAL_ERROR_M = 16.0
EARTH_M_PER_DEG = 111_195.0
# GDAL's block cache while reading: the sampler reads whole rows of blocks, each once, so little.
CACHE_BYTES = 8 << 20  # (in bytes: rasterio hands the number to GDALSetCacheMax64 as it is)
UNITS_M = {"": None, "m": 1.0, "metre": 1.0, "metres": 1.0, "meter": 1.0, "meters": 1.0,
           "ft": 0.3048, "foot": 0.3048, "feet": 0.3048, "international foot": 0.3048,
           "us survey foot": 1200 / 3937, "us-ft": 1200 / 3937, "ftus": 1200 / 3937}


def is_geotiff_file(path: Path) -> bool:
    return path.name.lower().endswith(SUFFIXES)


class GeoTiff:
    """One raster, open from construction to `close`; its header is read at once, its samples by window."""

    decimates = True

    def __init__(self, path: str | Path, vertical_error_m: float = VERTICAL_ERROR_M):
        import rasterio

        self.path = Path(path)
        check_input(self.path, "a GeoTIFF elevation model")
        self._file = TerrainFile.of(self.path)
        try:
            self._ds = rasterio.open(self.path)
        except (rasterio.errors.RasterioError, OSError) as exc:
            raise InputError(f"{self.path}: not a GeoTIFF rasterio can read ({_gdal_text(exc)})") from None
        try:
            self._header()
        except BaseException:
            self._ds.close()
            raise
        self.vertical_error_m = vertical_error_m

    def _header(self) -> None:
        import pyproj
        from rasterio.enums import MaskFlags

        ds = self._ds
        if ds.crs is None:
            raise InputError(f"{self.path}: a GeoTIFF without a coordinate reference system: where its heights "
                             "are is unknown (give it one, e.g. gdal_edit.py -a_srs EPSG:…)")
        try:
            crs = pyproj.CRS.from_user_input(ds.crs.to_wkt())
        except pyproj.exceptions.CRSError as exc:
            raise InputError(f"{self.path}: a coordinate reference system pyproj does not know ({exc})") from None
        self.rows, self.cols = ds.height, ds.width
        if min(self.rows, self.cols) < 2:
            raise InputError(f"{self.path}: {self.cols} x {self.rows} samples, too few to interpolate between")
        self.block_rows = ds.block_shapes[0][0]
        self._horizontal = crs.to_2d() if crs.is_compound or len(crs.axis_info) > 2 else crs
        self._geographic = self._horizontal.is_geographic
        self._unit_m = 1.0 if self._geographic else self._horizontal.axis_info[0].unit_conversion_factor
        self._to_pixel = ~ds.transform
        self._transformer = None
        self._nodata = ds.nodata
        self._masked = bool({MaskFlags.per_dataset, MaskFlags.alpha} & set(ds.mask_flag_enums[0]))
        self._scale = (ds.scales[0] if ds.scales else 1.0) * self._vertical_unit(crs)
        self._offset = (ds.offsets[0] if ds.offsets else 0.0) * self._vertical_unit(crs)
        name = crs.to_epsg()
        res = min(math.hypot(ds.transform.a, ds.transform.d), math.hypot(ds.transform.b, ds.transform.e))
        unit = "deg" if self._geographic else "m"
        self.label = (f"GeoTIFF {self.path.name} ({f'EPSG:{name}' if name else crs.name}, "
                      f"{res * (3600 if self._geographic else self._unit_m):.3g} "
                      f"{'arc-second' if unit == 'deg' else 'm'} samples)")

    def _vertical_unit(self, crs) -> float:
        unit = (self._ds.units[0] or "").strip().lower() if self._ds.units else ""
        if unit not in UNITS_M:
            raise InputError(f"{self.path}: heights in {self._ds.units[0]!r}, a unit this reader does not "
                             "know (metres or feet)")
        if UNITS_M[unit] is not None:
            return UNITS_M[unit]
        vertical = [c for c in crs.sub_crs_list if c.is_vertical] if crs.is_compound else []
        return vertical[0].axis_info[0].unit_conversion_factor if vertical else 1.0

    def file(self) -> TerrainFile:
        return self._file

    def pixel(self, lat, lon):
        if self._transformer is None:
            import pyproj

            self._transformer = pyproj.Transformer.from_crs("EPSG:4326", self._horizontal, always_xy=True)
        x, y = self._transformer.transform(np.asarray(lon, float), np.asarray(lat, float), errcheck=False)
        x, y = np.asarray(x, float), np.asarray(y, float)
        bad = ~(np.isfinite(x) & np.isfinite(y))
        x, y = np.where(bad, np.nan, x), np.where(bad, np.nan, y)
        t = self._to_pixel
        # GDAL's transform is of pixel corners: sample (row, col) sits at the centre, +0.5.
        return t.a * x + t.b * y + t.c - 0.5, t.d * x + t.e * y + t.f - 0.5

    def spacing_m(self, lat: float) -> float:
        t = self._ds.transform
        col, row = math.hypot(t.a, t.d), math.hypot(t.b, t.e)
        if self._geographic:  # x is longitude: a column step shrinks with the latitude
            return EARTH_M_PER_DEG * min(col * math.cos(math.radians(lat)), row)
        return min(col, row) * self._unit_m

    def coverage(self) -> str:
        b = self._ds.bounds
        self.pixel(0.0, 0.0)  # the transformer
        west, south, east, north = self._transformer.transform_bounds(b.left, b.bottom, b.right, b.top,
                                                                      direction="INVERSE")
        return f"lat {south:.4f}..{north:.4f}, lon {west:.4f}..{east:.4f}"

    def read(self, r0: int, r1: int, c0: int, c1: int, out_shape=None) -> np.ndarray:
        import rasterio
        from rasterio.enums import Resampling
        from rasterio.windows import Window

        window = Window(c0, r0, c1 - c0, r1 - r0)
        how = {} if out_shape is None else {"out_shape": out_shape, "resampling": Resampling.average}
        try:
            with rasterio.Env(GDAL_CACHEMAX=CACHE_BYTES):
                out = self._ds.read(1, window=window, out_dtype="float32", **how)
                void = ~np.isfinite(out)
                if self._nodata is not None and math.isfinite(self._nodata):
                    void |= out == np.float32(self._nodata)
                if self._masked:
                    void |= self._ds.read_masks(1, window=window, **how) == 0
        except (rasterio.errors.RasterioError, OSError) as exc:
            raise InputError(f"{self.path}: cannot read its heights ({_gdal_text(exc)})") from None
        if self._scale != 1.0 or self._offset != 0.0:
            out *= np.float32(self._scale)
            out += np.float32(self._offset)
        out[void] = np.nan
        return out

    def close(self) -> None:
        self._ds.close()


def _gdal_text(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__
