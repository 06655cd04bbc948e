"""Bad ground is exit 2 naming the file and what is wrong, never a traceback and never a silent flat
ground: names that are not tiles', sizes that are not tiles', damaged zips, voids under the area,
GeoTIFFs without a CRS or unreadable, areas the files do not cover (naming the corner)."""

from __future__ import annotations

import os
import shutil
import zipfile

import numpy as np
import pytest

from tests.terrain.conftest import CMAC, N3, TILE, from_origin, tile_samples, tile_transform, write_geotiff
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import geodetic_to_enu
from wyfiwyg_cli.terrain.load import load_terrain
from wyfiwyg_cli.terrain.model import Extent

AREA = Extent(-1000, 1000, -1000, 1000)


def refused(path, match: str, area: Extent = AREA, **kw) -> InputError:
    with pytest.raises(InputError, match=match) as info:
        load_terrain(path, CMAC, area, **kw)
    assert info.value.exit_code == 2
    return info.value


@pytest.mark.parametrize("name", ["terrain.hgt.zip", "S36E149.zip", "S36E14.hgt", "S95E149.hgt", "X36E149.hgt",
                                  "S36E181.hgt"])
def test_a_name_that_is_not_a_tiles_is_exit_2(tmp_path, name):
    shutil.copy(TILE, tmp_path / name)
    error = refused(tmp_path / name, "not an SRTM tile's name")
    assert str(tmp_path / name) in error.message


@pytest.mark.parametrize("samples, says", [(1000 * 1000, "1000 x 1000 samples"),
                                           (N3 * N3 + 1, "not a square of 16-bit samples")])
def test_a_size_that_is_not_a_tiles_is_exit_2(tmp_path, samples, says):
    path = tmp_path / "S36E149.hgt"
    path.write_bytes(np.zeros(samples, ">i2").tobytes())
    error = refused(path, f"{samples * 2:,} bytes of heights \\({says}\\)")
    assert "1201 x 1201" in error.message and str(path) in error.message


def test_a_zipped_tile_of_the_wrong_size_is_exit_2(tmp_path):
    path = tmp_path / "S36E149.hgt.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("S36E149.hgt", np.zeros(1200 * 1200, ">i2").tobytes())
    refused(path, "1200 x 1200 samples")


def test_a_damaged_zip_is_exit_2(tmp_path):
    data = bytearray(TILE.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(b ^ 0x5A for b in data[middle:middle + 64])
    path = tmp_path / "S36E149.hgt.zip"
    path.write_bytes(bytes(data))
    refused(path, "S36E149.hgt.zip: a damaged zip archive")


def test_a_stored_zip_with_a_changed_sample_fails_its_crc(tmp_path):
    samples = tile_samples().copy()
    path = tmp_path / "S36E149.hgt.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as zf:
        zf.writestr("S36E149.hgt", samples.tobytes())
    data = bytearray(path.read_bytes())
    at = data.index(samples[600].tobytes())  # a row in the middle, stored as it is
    data[at] ^= 0x01
    path.write_bytes(bytes(data))
    refused(path, "a damaged zip archive \\(Bad CRC-32")


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 not really", "truncated"])
def test_a_zip_that_is_not_one_is_exit_2(tmp_path, content):
    path = tmp_path / "S36E149.hgt.zip"
    path.write_bytes(TILE.read_bytes()[: len(TILE.read_bytes()) // 2] if content == "truncated" else content)
    refused(path, "S36E149.hgt.zip: not a readable zip archive")


@pytest.mark.parametrize("members, says", [([], "holds one .hgt file, this one 0"),
                                           (["S36E149.hgt", "S36E150.hgt"], "this one 2"),
                                           (["N10E010.hgt"], "holds N10E010.hgt, another tile")])
def test_a_zip_holding_another_tile_or_none_is_exit_2(tmp_path, members, says):
    path = tmp_path / "S36E149.hgt.zip"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("readme.txt", "no tile")
        for m in members:
            zf.writestr(m, tile_samples().tobytes())
    refused(path, says)


def with_voids(path, rows: slice, cols: slice):
    samples = tile_samples().copy()
    samples[rows, cols] = -32768
    path.write_bytes(samples.tobytes())
    return path


def cmac_sample() -> tuple[int, int]:
    return round((-35 - CMAC.lat) * 1200), round((CMAC.lon - 149) * 1200)


def test_voids_under_the_area_are_exit_2_naming_where(tmp_path):
    r, c = cmac_sample()
    path = with_voids(tmp_path / "S36E149.hgt", slice(r - 3, r - 1), slice(c + 2, c + 5))
    error = refused(path, r"S36E149.hgt: voids \(no data\) under the area asked for")
    assert "the first at" in error.message and "lat -35.3" in error.message


def test_voids_beyond_the_area_are_no_matter(tmp_path):
    r, c = cmac_sample()
    path = with_voids(tmp_path / "S36E149.hgt", slice(r - 300, r - 200), slice(c, c + 100))
    assert load_terrain(path, CMAC, AREA).height(0.0, 0.0) == pytest.approx(585.0, abs=1.0)


def test_a_void_a_coarser_file_holds_is_filled_from_it(tmp_path, geotiffs):
    """A fine GeoTIFF with a hole (water, a LIDAR gap), the SRTM tile under it in the folder."""
    import rasterio

    with rasterio.open(geotiffs["utm55s"]) as ds:
        fine, transform, crs = ds.read(1), ds.transform, ds.crs
    r, c = (i // 2 for i in fine.shape)
    fine[r - 20:r + 20, c - 20:c + 20] = -9999.0  # 200 m square at CMAC
    (tmp_path / "models").mkdir()
    write_geotiff(tmp_path / "models" / "dtm.tif", fine, transform, crs, nodata=-9999.0)
    refused(tmp_path / "models" / "dtm.tif", r"dtm.tif: voids \(no data\)")
    shutil.copy(TILE, tmp_path / "models")
    terrain = load_terrain(tmp_path / "models", CMAC, AREA)
    assert terrain.spacing == pytest.approx(5 / 3, rel=1e-2)  # the GeoTIFF's
    assert terrain.height(0.0, 0.0) == pytest.approx(585.0, abs=1.0)
    assert sorted(f.path.name for f in terrain.files) == ["S36E149.hgt.zip", "dtm.tif"]


def test_geotiff_nodata_under_the_area_is_exit_2(tmp_path):
    r, c = cmac_sample()
    samples = tile_samples().astype(np.float32)
    samples[r, c] = np.nan
    path = write_geotiff(tmp_path / "dsm.tif", samples, tile_transform(), "EPSG:4326")
    refused(path, r"dsm.tif: voids \(no data\) under the area asked for: the ground is unknown at")


def test_a_geotiff_without_a_crs_is_exit_2(tmp_path):
    path = write_geotiff(tmp_path / "nocrs.tif", tile_samples().astype(np.int16), from_origin(690e3, 6.09e6, 90.0),
                         None)  # metres of some grid, but whose?
    refused(path, "nocrs.tif: a GeoTIFF without a coordinate reference system")


@pytest.mark.parametrize("content", [b"", b"II*\x00 garbage", b"<not a tiff/>"])
def test_a_geotiff_rasterio_cannot_read_is_exit_2(tmp_path, content):
    (tmp_path / "dtm.tif").write_bytes(content)
    refused(tmp_path / "dtm.tif", "dtm.tif: not a GeoTIFF rasterio can read")


def test_a_geotiff_of_one_row_is_exit_2(tmp_path):
    path = write_geotiff(tmp_path / "line.tif", tile_samples()[:1].astype(np.int16), tile_transform(), "EPSG:4326",
                         tiled=False)
    refused(path, "line.tif: 1201 x 1 samples, too few to interpolate between")


def test_heights_in_an_unknown_unit_are_exit_2(tmp_path):
    import rasterio

    path = write_geotiff(tmp_path / "dm.tif", tile_samples().astype(np.int16), tile_transform(), "EPSG:4326")
    with rasterio.open(path, "r+") as ds:
        ds.units = ["decimetre"]
    refused(path, "dm.tif: heights in 'decimetre', a unit this reader does not know")


def test_an_area_beyond_the_tile_is_exit_2_naming_the_corner():
    north_edge = float(geodetic_to_enu(-35.0, CMAC.lon, 0.0, CMAC)[1])
    error = refused(TILE, "does not cover the area asked for, its north-east corner \\(and north-west\\)",
                    Extent(-1000, 1000, north_edge - 2000, north_edge + 500))
    assert f"{north_edge + 500:.0f} m north of the origin" in error.message
    assert "lat -36..-35, lon 149..150" in error.message and str(TILE) in error.message
    refused(TILE, "its south-west corner \\(and north-west\\)", Extent(-20000, 0, 0, 1000))  # 149 E at -15 km


def test_an_area_off_every_file_of_a_folder_is_exit_2(tmp_path):
    shutil.copy(TILE, tmp_path)
    error = refused(tmp_path, "its south-west corner", Extent(-500_000, -400_000, 0, 1000), spacing=1000.0)
    assert "no file near it" in error.message


def test_a_gap_between_a_folders_files_is_exit_2_naming_a_point_inside(tmp_path):
    r, c = cmac_sample()
    samples = tile_samples().astype(np.float32)
    for name, cols in (("west.tif", slice(c - 40, c - 5)), ("east.tif", slice(c + 5, c + 40))):
        write_geotiff(tmp_path / name, samples[r - 40:r + 40, cols],
                      from_origin(149 + (cols.start - 0.5) / 1200, -35 - (r - 40.5) / 1200, 1 / 1200), "EPSG:4326")
    refused(tmp_path, "does not cover the area asked for, a point inside it", Extent(-2000, 2000, -500, 500))


def test_a_folder_without_elevation_files_is_exit_2(tmp_path):
    (tmp_path / "notes.txt").write_text("nothing here")
    refused(tmp_path, "a folder without SRTM tiles")


def test_a_tile_in_a_folder_whose_name_says_nothing_is_exit_2(tmp_path):
    shutil.copy(TILE, tmp_path)
    shutil.copy(TILE, tmp_path / "canberra.hgt.zip")
    refused(tmp_path, "canberra.hgt.zip: not an SRTM tile's name")


def test_a_missing_file_is_exit_2(tmp_path):
    refused(tmp_path / "S36E149.hgt.zip", "no such file")
    refused(tmp_path / "dtm.tif", "no such file")


def test_a_grid_of_too_many_points_is_exit_2_and_a_default_one_coarsens(monkeypatch):
    from wyfiwyg_cli.terrain import load

    refused(TILE, "is 400,040,001 points, more than", Extent(-10_000, 10_000, -10_000, 10_000), spacing=1.0)
    monkeypatch.setattr(load, "MAX_POINTS", 10_000)
    wide = load_terrain(TILE, CMAC, Extent(-2000, 2000, -2000, 2000))
    assert wide.spacing > 40 and wide.heights.size <= 10_000 and "sampled every 41.6 m" in wide.description
    assert "coarser than the 25.2 m the files would give, to keep within 10,000 points" in wide.description


def test_the_hash_of_a_file_changed_since_it_was_read_is_exit_2(tmp_path):
    shutil.copy(TILE, tmp_path)
    terrain = load_terrain(tmp_path / TILE.name, CMAC, AREA)
    stat = os.stat(tmp_path / TILE.name)
    os.utime(tmp_path / TILE.name, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))
    with pytest.raises(InputError, match="changed since its heights were read"):
        print(terrain.sha256)


def test_a_damaged_geotiff_tile_is_exit_2_when_read(tmp_path):
    path = write_geotiff(tmp_path / "dtm.tif", tile_samples().astype(np.float32), tile_transform(), "EPSG:4326")
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 4096] = bytes(4096)
    path.write_bytes(bytes(data))
    with pytest.raises(InputError) as info:
        load_terrain(path, CMAC, Extent(-40_000, 40_000, -40_000, 40_000), spacing=500.0)
    assert "dtm.tif" in info.value.message
