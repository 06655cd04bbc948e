"""Real ground for the terrain tests: the repository's own SRTM tile around ArduPilot SITL's home
(CMAC), and the same heights written out as GeoTIFFs in other coordinate systems."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT
from wyfiwyg_cli.base.geo import Origin, enu_to_geodetic

TILE = ROOT / "shots" / "terrain" / "S36E149.hgt.zip"  # public domain (NASA SRTM, 3 arc-second)
CMAC = Origin(-35.363261, 149.165230, 585.0)  # ArduPilot SITL's default home; ground 585 m
N3 = 1201  # samples a side of a 3 arc-second tile
WARP_M = 5.0  # pixel of the reprojected GeoTIFFs: fine enough to keep the tile's bilinear ground
WARP_HALF_M = 3000.0  # they cover this far around CMAC
CRSS = {"utm55s": "EPSG:32755", "mga55": "EPSG:7855", "albers": "EPSG:3577"}


def tile_samples() -> np.ndarray:
    with zipfile.ZipFile(TILE) as zf:
        return np.frombuffer(zf.read("S36E149.hgt"), dtype=">i2").reshape(N3, N3)


def tile_transform(n: int = N3, lat0: int = -36, lon0: int = 149):
    """The tile as a raster of pixels centred on its samples (GDAL's transforms are of corners)."""
    step = 1.0 / (n - 1)
    return from_origin(lon0 - step / 2, lat0 + 1 + step / 2, step)


def from_origin(west: float, north: float, step: float):
    """A north-up transform of square pixels (rasterio's own builds it with a deprecated operator)."""
    from affine import Affine

    return Affine(step, 0.0, west, 0.0, -step, north)


def write_geotiff(path: Path, data: np.ndarray, transform, crs, nodata=None, **options) -> Path:
    import rasterio

    profile = {"driver": "GTiff", "width": data.shape[1], "height": data.shape[0], "count": 1,
               "dtype": data.dtype.name, "transform": transform, "tiled": True, "blockxsize": 256,
               "blockysize": 256, "compress": "deflate", **options}
    if crs is not None:
        profile["crs"] = crs
    if nodata is not None:
        profile["nodata"] = nodata
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(data, 1)
    return path


def warped(path: Path, crs: str) -> Path:
    """The tile around CMAC reprojected into `crs` at WARP_M (bilinear: the tile's own ground)."""
    from pyproj import Transformer
    from rasterio.warp import Resampling, reproject

    corners = np.array([[e, n, 0.0] for e in (-WARP_HALF_M, WARP_HALF_M) for n in (-WARP_HALF_M, WARP_HALF_M)])
    lat, lon, _ = enu_to_geodetic(corners, CMAC)
    x, y = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
    left, top = np.floor(min(x) / WARP_M) * WARP_M, np.ceil(max(y) / WARP_M) * WARP_M
    width, height = int(np.ceil((max(x) - left) / WARP_M)), int(np.ceil((top - min(y)) / WARP_M))
    out = np.full((height, width), -9999.0, dtype=np.float32)
    reproject(tile_samples().astype(np.float32), out, src_transform=tile_transform(), src_crs="EPSG:4326",
              dst_transform=from_origin(left, top, WARP_M), dst_crs=crs, resampling=Resampling.bilinear,
              src_nodata=-32768.0, dst_nodata=-9999.0)
    return write_geotiff(path, out, from_origin(left, top, WARP_M), crs, nodata=-9999.0, predictor=3)


@pytest.fixture(scope="session")
def geotiffs(tmp_path_factory) -> dict[str, Path]:
    """The tile as GeoTIFFs: its own samples in WGS84 (int16, as Copernicus GLO-30 is laid out), and
    reprojected around CMAC into UTM 55S, GDA2020 MGA zone 55 and Australian Albers (turned ~8 deg)."""
    folder = tmp_path_factory.mktemp("geotiffs")
    out = {"wgs84": write_geotiff(folder / "wgs84.tif", tile_samples().astype(np.int16), tile_transform(),
                                  "EPSG:4326", nodata=-32768)}
    for name, crs in CRSS.items():
        out[name] = warped(folder / f"{name}.tif", crs)
    return out


@pytest.fixture(scope="session")
def hgt(tmp_path_factory) -> Path:
    """The tile unzipped, as some ground stations keep it."""
    path = tmp_path_factory.mktemp("hgt") / "S36E149.hgt"
    path.write_bytes(tile_samples().tobytes())
    return path
