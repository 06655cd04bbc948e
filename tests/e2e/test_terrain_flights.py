"""ArduCopter SITL flew `hillside` over the real hills with `fly` serving its terrain database from
the shot's model (tests/sitl/flights.py, in both modes): the autopilot's own DataFlash logs, trimmed
into tests/data/sitl by trim.py --terrain, read again here, where there is no SITL. The vehicle's
terrain heights (TERR.TerrH, its database resampled every TERRAIN_SPACING in whole metres) agree
with the model, and the whole flight after the take-off climb kept limits.ground_clearance above
the model's ground."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT, TESTS
from tests.sitl.flights import TERRH_TOLERANCE_M, terrain_figures

DATA = TESTS / "data" / "sitl"
LOGS = [DATA / "hillside-mission.trimmed.BIN", DATA / "hillside-stream.trimmed.BIN"]
HILLSIDE = ROOT / "shots" / "hillside.yaml"


def test_the_trimmed_terrain_logs_stay_small():
    assert sum(p.stat().st_size for p in LOGS) < 1e6


@pytest.mark.parametrize("log", LOGS, ids=lambda p: p.name)
def test_sitl_flew_over_the_models_ground(log):
    figures = terrain_figures(HILLSIDE, log)
    assert figures["terr_samples"] >= 100  # TERR at 1 Hz with the ground loaded, over the whole flight
    assert figures["terrh_minus_model_max_m"] <= TERRH_TOLERANCE_M
    assert figures["lowest_above_ground_m"] >= figures["clearance_m"]

