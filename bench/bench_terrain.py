"""Terrain benchmarks: reading the ground a shot needs, from an SRTM tile the first time (the
repository's real 3" tile, and a 1" tile made from it), and from a GeoTIFF of 1 GiB generated here:
16384 x 16384 float32 samples at 1 m (1.07 GB as a raster), tiled 512 x 512 and DEFLATE-compressed
(predictor 3) like a national LIDAR DTM, of which a shot needs 3 x 3 km. Targets (issue 22): the
tile at most 0.2 s; the GeoTIFF at most 1 s, its peak memory at most the window plus 50 MB.

Each figure is the median of fresh processes (imports done before the clock starts; the files are
in the page cache after the first), peak memory the rise of the process's VmHWM over its VmRSS
before the load. Run from the repository root: `python bench/bench_terrain.py`.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from _common import print_rows  # noqa: E402

TILE = ROOT / "shots" / "terrain" / "S36E149.hgt.zip"
CMAC = (-35.363261, 149.165230, 585.0)
SIDE = 16384  # samples a side of the large GeoTIFF: 16384^2 float32 = 1 GiB
STRIP = 512
MGA55_CMAC = (696_715.0, 6_084_514.0)  # CMAC in GDA2020 MGA zone 55 (EPSG:7855), rounded
REPEATS = 5

# One load in a fresh process; prints JSON: seconds, peak rise (MB), the grid's size.
PROBE = """
import json, sys, time
import numpy, pymap3d
{imports}
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.terrain.load import load_terrain
from wyfiwyg_cli.terrain.model import Extent

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) / 1024

origin = Origin({lat}, {lon}, {alt})
if sys.argv[6] == "warm":  # GDAL's and PROJ's own first-use set-up done: a load of 100 m first
    load_terrain(sys.argv[1], origin, Extent(-50.0, 50.0, -50.0, 50.0))
with open("/proc/self/clear_refs", "w") as fh:  # the peak from here on
    fh.write("5")
before = status("VmRSS:")
t0 = time.perf_counter()
terrain = load_terrain(sys.argv[1], origin, Extent(*map(float, sys.argv[2:6])))
seconds = time.perf_counter() - t0
print(json.dumps({{"s": seconds, "peak_mb": status("VmHWM:") - before, "grid": list(terrain.heights.shape),
                  "spacing": terrain.spacing, "description": terrain.description}}))
"""


def probe(path: Path, half: float, gdal: bool, warm: bool = False) -> dict:
    code = PROBE.format(imports="import rasterio, pyproj" if gdal else "", lat=CMAC[0], lon=CMAC[1], alt=CMAC[2])
    runs = []
    for _ in range(REPEATS):
        out = subprocess.run([sys.executable, "-c", code, str(path), *map(str, (-half, half, -half, half)),
                              "warm" if warm else "cold"],
                             cwd=ROOT, capture_output=True, text=True, check=True)
        runs.append(json.loads(out.stdout))
    return {"s": statistics.median(r["s"] for r in runs), "peak_mb": statistics.median(r["peak_mb"] for r in runs),
            "max_s": max(r["s"] for r in runs), "grid": runs[0]["grid"], "spacing": runs[0]["spacing"],
            "description": runs[0]["description"]}


def one_second_tile(folder: Path) -> Path:
    """A 1" tile (3601^2) made from the 3" one by bilinear refinement, zipped as ground stations keep it."""
    with zipfile.ZipFile(TILE) as zf:
        coarse = np.frombuffer(zf.read("S36E149.hgt"), dtype=">i2").reshape(1201, 1201).astype(float)
    x = np.arange(3601) / 3
    i = np.minimum(x.astype(int), 1199)
    f = x - i
    rows = coarse[i] * (1 - f)[:, None] + coarse[i + 1] * f[:, None]
    fine = rows[:, i] * (1 - f) + rows[:, i + 1] * f
    path = folder / "S36E149.hgt.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("S36E149.hgt", np.round(fine).astype(">i2").tobytes())
    return path


def large_geotiff(folder: Path) -> Path:
    """1 GiB of float32 heights at 1 m in MGA zone 55 centred on CMAC: hills (80 m over 3-5 km, 30 m
    over 900 m), 2 m bumps and 5 cm of noise, as a LIDAR DTM; written strip by strip."""
    import rasterio
    from affine import Affine
    from rasterio.windows import Window

    path = folder / "dtm_1m.tif"
    west, north = MGA55_CMAC[0] - SIDE / 2, MGA55_CMAC[1] + SIDE / 2
    profile = {"driver": "GTiff", "width": SIDE, "height": SIDE, "count": 1, "dtype": "float32",
               "crs": "EPSG:7855", "transform": Affine(1.0, 0.0, west, 0.0, -1.0, north), "tiled": True,
               "blockxsize": 512, "blockysize": 512, "compress": "deflate", "predictor": 3, "nodata": -9999.0,
               "BIGTIFF": "YES"}
    x = np.arange(SIDE, dtype=float)[None, :]
    with rasterio.open(path, "w", **profile) as dst:
        for r0 in range(0, SIDE, STRIP):
            y = np.arange(r0, r0 + STRIP, dtype=float)[:, None]
            h = (600 + 80 * np.sin(2 * np.pi * x / 3100) * np.cos(2 * np.pi * y / 4700)
                 + 30 * np.sin(2 * np.pi * (x + y) / 900) + 2 * np.sin(2 * np.pi * x / 37) * np.sin(2 * np.pi * y / 53))
            h += np.random.default_rng(r0).normal(0.0, 0.05, h.shape)
            dst.write(h.astype(np.float32), 1, window=Window(0, r0, SIDE, STRIP))
    return path


def run() -> list[tuple[str, str]]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_terrain_") as tmp:
        folder = Path(tmp)
        for name, path in (('SRTM 3" (real, S36E149.hgt.zip, 1.7 MB)', TILE),
                           ('SRTM 1" (S36E149.hgt.zip refined, 3601^2)', one_second_tile(folder))):
            for half in (2000.0, 5000.0):
                r = probe(path, half, gdal=False)
                rows.append((f"{name}: {2 * half / 1e3:g} x {2 * half / 1e3:g} km, first read (target 0.2 s)",
                             f"{r['s']:.3f} s (max {r['max_s']:.3f}), grid {r['grid'][0]} x {r['grid'][1]} every "
                             f"{r['spacing']:g} m, peak +{r['peak_mb']:.0f} MB"))
        t0 = time.perf_counter()
        big = large_geotiff(folder)
        made = time.perf_counter() - t0
        raster_gb = SIDE * SIDE * 4 / 1e9
        rows.append((f"GeoTIFF {SIDE} x {SIDE} float32 at 1 m (raster {raster_gb:.2f} GB), tiled, DEFLATE",
                     f"{big.stat().st_size / 1e9:.2f} GB on disk, written in {made:.0f} s"))
        half = 1500.0
        window_mb = (2 * half + 2) ** 2 * 4 / 1e6
        r, w = probe(big, half, gdal=True), probe(big, half, gdal=True, warm=True)
        rows.append((f"  a shot's 3 x 3 km of it (window {window_mb:.0f} MB of samples; target 1 s)",
                     f"{r['s']:.3f} s (max {r['max_s']:.3f}; {w['s']:.3f} s with GDAL set up), grid "
                     f"{r['grid'][0]} x {r['grid'][1]} every {r['spacing']:g} m "
                     f"({r['grid'][0] * r['grid'][1] * 4 / 1e6:.0f} MB)"))
        tiny = probe(big, 50.0, gdal=True)
        rows.append((f"  its peak memory (target: window + 50 MB = {window_mb + 50:.0f} MB)",
                     f"+{r['peak_mb']:.0f} MB in a process that had read no GeoTIFF (+{tiny['peak_mb']:.0f} MB of "
                     f"it GDAL's and PROJ's first use, as 100 m costs), +{w['peak_mb']:.0f} MB in one that had"))
        r = probe(big, 5000.0, gdal=True)
        rows.append(("  10 x 10 km of it (window 400 MB, read averaged over 2 x 2)",
                     f"{r['s']:.3f} s, grid every {r['spacing']:g} m ({r['grid'][0] * r['grid'][1] * 4 / 1e6:.0f} MB), "
                     f"peak +{r['peak_mb']:.0f} MB"))
        from wyfiwyg_cli.terrain.model import TerrainFile

        t0 = time.perf_counter()
        TerrainFile.of(big).sha256()
        rows.append(("  its content hash (sha256 of the file, when a plan records it)",
                     f"{time.perf_counter() - t0:.2f} s"))
    return rows


if __name__ == "__main__":
    print_rows(run())
