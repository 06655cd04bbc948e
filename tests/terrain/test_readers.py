"""Every reader on real ground: the repository's SRTM tile around ArduPilot SITL's home gives the
heights measured there, plain or zipped, 1 or 3 arc-second, alone or in a folder, and the same tile
written as GeoTIFFs in WGS84, UTM, a national grid and a turned national projection gives the same
ground within 1 m at the tile's own sample points."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tests.conftest import ROOT
from tests.terrain.conftest import CMAC, N3, TILE, tile_samples, tile_transform, write_geotiff
from wyfiwyg_cli.base.geo import Origin, geodetic_to_enu
from wyfiwyg_cli.terrain.load import load_terrain
from wyfiwyg_cli.terrain.model import Extent

AROUND = Extent(-4500, 1000, -1000, 4500)
WEST = {0: 585.0, 2000: 631.0, 3000: 711.0}  # the data's README (nearest sample); bilinear differs a little


def tile_points(half: float):
    """The tile's own samples within `half` metres of CMAC: (east, north, height)."""
    r, c = np.meshgrid(np.arange(N3), np.arange(N3), indexing="ij")
    enu = geodetic_to_enu(-35 - r / (N3 - 1), 149 + c / (N3 - 1), np.zeros(r.shape), CMAC)
    near = (np.abs(enu[..., 0]) < half) & (np.abs(enu[..., 1]) < half)
    return enu[..., 0][near], enu[..., 1][near], tile_samples()[near].astype(float)


@pytest.mark.parametrize("kind", ["zip", "hgt"])
def test_srtm_gives_the_ground_measured_around_cmac(kind, hgt):
    terrain = load_terrain(TILE if kind == "zip" else hgt, CMAC, AROUND)
    for west, expected in WEST.items():
        assert terrain.height(-west, 0.0) == pytest.approx(expected, abs=2.0), west
    north = terrain.height(0.0, np.linspace(0, 4000, 41))
    assert north.min() > 560 and north.max() < 590  # due north it stays between 566 and 585 m
    assert terrain.vertical_error_m == 16.0
    assert terrain.spacing == pytest.approx(25.2)  # a third of 3" at 35 deg S (75.6 m east-west)
    assert terrain.description.startswith('SRTM 3" tile S36E149')
    assert [f.path for f in terrain.files] == [TILE if kind == "zip" else hgt]


def test_at_its_own_samples_the_grid_keeps_the_tiles_heights():
    e, n, h = tile_points(4000)
    got = load_terrain(TILE, CMAC, Extent(-4500, 4500, -4500, 4500)).height(e, n)
    assert np.abs(got - h).max() < 4.0 and np.percentile(np.abs(got - h), 99) < 1.5  # peaks rounded off
    fine = load_terrain(TILE, CMAC, Extent(-4500, 4500, -4500, 4500), spacing=5.0).height(e, n)
    assert np.abs(fine - h).max() < 0.6


def test_every_reader_gives_the_same_ground_at_the_tiles_samples(geotiffs, hgt):
    e, n, h = tile_points(2500)  # the GeoTIFFs hold 3 km around CMAC: away from their edges
    area = Extent(-2800, 2800, -2800, 2800)
    reference = load_terrain(TILE, CMAC, area, spacing=5.0).height(e, n)
    assert np.abs(reference - h).max() < 0.6
    for name, path in {"hgt": hgt, **geotiffs}.items():
        got = load_terrain(path, CMAC, area, spacing=5.0).height(e, n)
        assert np.abs(got - reference).max() < 1.0, name
        assert np.abs(got - h).max() < 1.0, name


def test_a_geotiff_of_the_tiles_own_samples_is_the_tile(geotiffs):
    srtm, tif = (load_terrain(p, CMAC, AROUND) for p in (TILE, geotiffs["wgs84"]))
    assert tif.spacing == srtm.spacing and tif.heights.shape == srtm.heights.shape
    assert np.abs(tif.heights - srtm.heights).max() < 1e-3
    assert "EPSG:4326, 3 arc-second samples" in tif.description


@pytest.mark.parametrize("name", ["utm55s", "albers"])
def test_a_projected_geotiff_samples_at_a_third_of_its_step(geotiffs, name):
    terrain = load_terrain(geotiffs[name], CMAC, Extent(-1000, 1000, -1000, 1000))
    assert terrain.spacing == pytest.approx(5.0 / 3, rel=1e-2)
    assert terrain.height(0.0, 0.0) == pytest.approx(585.0, abs=2.0)


def test_a_one_arc_second_tile(tmp_path):
    """3601^2 samples: the 3" tile refined threefold (its bilinear ground, rounded to metres)."""
    coarse = tile_samples().astype(float)
    x = np.arange(3601) / 3
    i = np.minimum(x.astype(int), N3 - 2)
    f = x - i
    rows = coarse[i] * (1 - f)[:, None] + coarse[i + 1] * f[:, None]
    fine = rows[:, i] * (1 - f) + rows[:, i + 1] * f
    path = tmp_path / "S36E149.SRTMGL1.hgt"
    path.write_bytes(np.round(fine).astype(">i2").tobytes())
    one = load_terrain(path, CMAC, AROUND)
    assert one.description.startswith('SRTM 1" tile S36E149') and one.spacing == pytest.approx(8.4)
    three = load_terrain(TILE, CMAC, AROUND, spacing=one.spacing)
    assert np.abs(one.heights - three.heights).max() < 0.6


def test_a_folder_takes_the_tiles_that_cover_the_area(tmp_path):
    """Two tiles across 149 deg E (a made-up western one sharing the real one's edge), and a broken
    tile far away that is never opened since its name says it is not needed."""
    west = np.full((N3, N3), 600, dtype=">i2")
    west[:, -1] = tile_samples()[:, 0]  # neighbours share their edge samples
    (tmp_path / "cache" / "SRTM3").mkdir(parents=True)
    (tmp_path / "cache" / "SRTM3" / "S36E148.hgt").write_bytes(west.tobytes())
    shutil.copy(TILE, tmp_path / "cache" / "SRTM3")
    (tmp_path / "cache" / "N10E010.hgt").write_bytes(b"not a tile")
    (tmp_path / "cache" / "README.txt").write_text("ignored")
    edge = float(geodetic_to_enu(CMAC.lat, 149.0, 0.0, CMAC)[0])
    area = Extent(edge - 2000, edge + 2000, -500, 500)
    terrain = load_terrain(tmp_path / "cache", CMAC, area)
    assert sorted(f.path.name for f in terrain.files) == ["S36E148.hgt", "S36E149.hgt.zip"]
    assert terrain.description.startswith(f"2 files in {tmp_path / 'cache'}")
    assert terrain.height(edge - 1500, 0.0) == pytest.approx(600.0)
    alone = load_terrain(TILE, CMAC, Extent(edge + 100, edge + 2000, -500, 500), spacing=terrain.spacing)
    assert terrain.height(edge + 1000, 0.0) == pytest.approx(alone.height(edge + 1000, 0.0), abs=1e-3)
    only_east = load_terrain(tmp_path / "cache", CMAC, Extent(edge + 100, edge + 2000, -500, 500))
    assert [f.path.name for f in only_east.files] == ["S36E149.hgt.zip"]


def test_a_folder_mixing_a_fine_geotiff_and_srtm_takes_the_finer_where_it_has_it(tmp_path, geotiffs):
    shutil.copy(TILE, tmp_path)
    shutil.copy(geotiffs["utm55s"], tmp_path / "dtm.tif")
    terrain = load_terrain(tmp_path, CMAC, Extent(-6000, 6000, -6000, 6000), spacing=5.0)
    assert sorted(f.path.name for f in terrain.files) == ["S36E149.hgt.zip", "dtm.tif"]
    dtm = load_terrain(tmp_path / "dtm.tif", CMAC, Extent(-1000, 1000, -1000, 1000), spacing=5.0)
    srtm = load_terrain(TILE, CMAC, Extent(-6000, 6000, -6000, 6000), spacing=5.0)
    inside, outside = np.linspace(-900, 900, 37), np.linspace(4000, 5900, 37)
    assert np.array_equal(terrain.height(inside, inside), dtm.height(inside, inside))
    assert np.array_equal(terrain.height(outside, outside), srtm.height(outside, outside))


def test_the_content_hash_is_the_files_sha256(tmp_path, geotiffs):
    terrain = load_terrain(TILE, CMAC, AROUND)
    assert terrain.sha256 == hashlib.sha256(TILE.read_bytes()).hexdigest()
    shutil.copy(TILE, tmp_path)
    shutil.copy(geotiffs["utm55s"], tmp_path / "dtm.tif")
    both = load_terrain(tmp_path, CMAC, Extent(-6000, 6000, -6000, 6000), spacing=50.0)
    listing = "".join(sorted(f"{hashlib.sha256(p.read_bytes()).hexdigest()}  {p.name}\n"
                             for p in (tmp_path / "S36E149.hgt.zip", tmp_path / "dtm.tif")))
    assert both.sha256 == hashlib.sha256(listing.encode()).hexdigest()


def test_a_given_vertical_error_replaces_the_files(geotiffs):
    area = Extent(-1000, 1000, -1000, 1000)
    assert load_terrain(geotiffs["utm55s"], CMAC, area).vertical_error_m == 16.0
    lidar = load_terrain(geotiffs["utm55s"], CMAC, area, vertical_error_m=0.2)
    assert lidar.vertical_error_m == 0.2 and "error about 0.2 m" in lidar.description


def test_heights_in_feet_are_metres_inside(tmp_path):
    import rasterio

    metres = tile_samples().astype(np.float32)
    path = write_geotiff(tmp_path / "feet.tif", metres / np.float32(0.3048), tile_transform(), "EPSG:4326")
    with rasterio.open(path, "r+") as ds:
        ds.units = ["ft"]
    got = load_terrain(path, CMAC, AROUND).height(-2000.0, 0.0)
    assert got == pytest.approx(load_terrain(TILE, CMAC, AROUND).height(-2000.0, 0.0), abs=1e-3)


def test_a_large_window_of_a_geotiff_is_read_averaged(tmp_path, monkeypatch, geotiffs):
    from wyfiwyg_cli.terrain import load

    monkeypatch.setattr(load, "MAX_WINDOW_SAMPLES", 100_000)
    terrain = load_terrain(geotiffs["utm55s"], CMAC, Extent(-2000, 2000, -2000, 2000), spacing=20.0)
    assert "utm55s.tif averaged over 3 x 3 samples" in terrain.description  # 671,580 samples in its window
    monkeypatch.undo()
    whole = load_terrain(geotiffs["utm55s"], CMAC, Extent(-2000, 2000, -2000, 2000), spacing=20.0)
    assert np.abs(terrain.heights - whole.heights).max() < 5.0  # a 20 m mean of 5 m samples
    assert np.median(np.abs(terrain.heights - whole.heights)) < 0.5


def test_another_origin_on_the_same_tile():
    """A home of its own 6 km east, on one of the tile's samples (582 m): the grid is that origin's."""
    origin = Origin(-35.35, 149.23, 0.0)
    here = load_terrain(TILE, origin, Extent(-500, 500, -500, 500))
    assert here.height(0.0, 0.0) == 582.0  # a node on the sample
    cmac = load_terrain(TILE, CMAC, Extent(4000, 7000, -500, 2500), spacing=5.0)
    e, n = geodetic_to_enu(origin.lat, origin.lon, 0.0, CMAC)[:2]
    assert here.height(0.0, 0.0) == pytest.approx(cmac.height(e, n), abs=1.0)


@pytest.mark.parametrize("name", ["albers", "utm55s"])
def test_the_lattice_puts_every_node_where_the_exact_transform_does(geotiffs, name):
    """Positions interpolated from exact transforms every 250 m agree with the exact ones everywhere."""
    from wyfiwyg_cli.base.geo import enu_to_geodetic
    from wyfiwyg_cli.terrain.geotiff import GeoTiff
    from wyfiwyg_cli.terrain.load import _Lattice

    grid = _Lattice(CMAC, Extent(-10_000, 10_000, -10_000, 10_000), 10.0)
    src = GeoTiff(geotiffs[name])
    col, row = src.pixel(grid.lat, grid.lon)
    e, n = np.meshgrid(grid.east, grid.north)
    lat, lon, _ = enu_to_geodetic(np.stack([e, n, np.zeros_like(e)], -1), CMAC)
    exact_col, exact_row = src.pixel(lat, lon)
    src.close()
    rows = grid.north.size
    assert np.abs(grid.fine(grid.across(col), 0, rows) - exact_col).max() < 1e-3  # pixels of 5 m: 5 mm
    assert np.abs(grid.fine(grid.across(row), 0, rows) - exact_row).max() < 1e-3


def test_reading_terrain_loads_no_gdal_until_a_geotiff_is_read():
    code = ("import sys; from wyfiwyg_cli.terrain.load import load_terrain; from wyfiwyg_cli.terrain.model "
            "import Extent; from wyfiwyg_cli.base.geo import Origin; "
            f"load_terrain({str(TILE)!r}, Origin(-35.363261, 149.16523, 585), Extent(-100, 100, -100, 100)); "
            "print(sorted(m for m in ('rasterio', 'pyproj') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
