"""ArduCopter SITL flew `hillside` over the real hills with `fly` serving its terrain database from
the shot's model (tests/sitl/flights.py, in both modes): the autopilot's own DataFlash logs, trimmed
into tests/data/sitl by trim.py --terrain, read again here, where there is no SITL. The vehicle's
terrain heights (TERR.TerrH, its database resampled every TERRAIN_SPACING in whole metres) agree
with the model, and the whole flight after the take-off climb kept limits.ground_clearance above
the model's ground."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from tests.conftest import ROOT, TESTS
from tests.sitl.flights import TERRH_TOLERANCE_M, terrain_figures
from wyfiwyg_cli.mavlink.terrain import Ground
from wyfiwyg_cli.shotfile.load import load_shot

DATA = TESTS / "data" / "sitl"
LOGS = [DATA / "hillside-mission.trimmed.BIN", DATA / "hillside-stream.trimmed.BIN"]
DATABASE = DATA / "hillside-mission.S36E149.trimmed.DAT"
HILLSIDE = ROOT / "shots" / "hillside.yaml"
LATLON_TO_M = 0.011131884502145034  # AP_Math: metres per 1e-7 degree


def test_the_trimmed_terrain_logs_stay_small():
    assert sum(p.stat().st_size for p in [*LOGS, DATABASE]) < 1e6


def _blocks(path):
    """AP_Terrain's grid_block, as it writes them (AP_Terrain.h): bitmap, SW corner, crc, version,
    spacing, height[28 north][32 east], grid_idx_x, grid_idx_y, lon_degrees, lat_degrees."""
    data = path.read_bytes()
    for k in range(0, len(data), 2048):
        bitmap, lat, lon, _, _, spacing = struct.unpack_from("<QiiHHH", data, k)
        heights = np.frombuffer(data, "<i2", 28 * 32, k + 22).reshape(28, 32)
        gx, gy, lon_deg, lat_deg = struct.unpack_from("<HHhb", data, k + 22 + 28 * 32 * 2)
        yield bitmap, spacing, heights, gx, gy, lat_deg, lon_deg


def test_the_vehicles_own_database_holds_the_models_ground():
    """The terrain file SITL wrote from what fly sent: every node of its 9 grids (5 km around home,
    126 m of relief) is the model's ground where the vehicle reads it, rounded to the metre. Each node
    is placed here from its indices alone, as Location::get_distance_NE measures from the degree,
    so a block sent to the wrong place or turned would show."""
    ground = Ground(load_shot(HILLSIDE).terrain)
    blocks = list(_blocks(DATABASE))
    assert len(blocks) == 9 and all(b[0] == (1 << 56) - 1 for b in blocks)
    x, y = np.meshgrid(np.arange(28), np.arange(32), indexing="ij")
    worst, relief = 0.0, []
    for _, spacing, heights, gx, gy, lat_deg, lon_deg in blocks:
        north, east = (gx * 24 + x) * spacing, (gy * 28 + y) * spacing
        lat = lat_deg * 1e7 + north / LATLON_TO_M
        lon = lon_deg * 1e7 + east / (LATLON_TO_M * np.cos(np.radians((lat + lat_deg * 1e7) / 2 * 1e-7)))
        model = ground.heights(lat * 1e-7, lon * 1e-7, spacing)
        worst = max(worst, float(np.max(np.abs(heights - model))))
        relief += [heights.min(), heights.max()]
    assert worst <= 0.5 + 1e-3
    assert max(relief) - min(relief) > 100 and math.isfinite(worst)


@pytest.mark.parametrize("log", LOGS, ids=lambda p: p.name)
def test_sitl_flew_over_the_models_ground(log):
    figures = terrain_figures(HILLSIDE, log)
    assert figures["terr_samples"] >= 100  # TERR at 1 Hz with the ground loaded, over the whole flight
    assert figures["terrh_minus_model_max_m"] <= TERRH_TOLERANCE_M
    assert figures["lowest_above_ground_m"] >= figures["clearance_m"]

