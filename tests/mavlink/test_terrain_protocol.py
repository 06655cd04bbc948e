"""ArduPilot's terrain protocol (mavlink/terrain.py): `fly` fills the vehicle's terrain database from
the shot's terrain model, against the simulated vehicle's own port of AP_Terrain (tests/mav_peer.py),
and preflight's checks of the vehicle's terrain features (TERRAIN_ENABLE, RTL_ALT_TYPE; PX4's
RTL_RETURN_ALT over the ground)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pymap3d
import pytest

from tests.conftest import ROOT, run_cli
from tests.mav_peer import PX4, Faults, Peer
from tests.mav_peer import Terrain as VehicleTerrain
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.mavlink import preflight, terrain
from wyfiwyg_cli.mavlink.state import VehicleInfo
from wyfiwyg_cli.mission import legs
from wyfiwyg_cli.optimiser.trajectory import GRAVITY, Trajectory
from wyfiwyg_cli.shotfile.load import parse_shot
from wyfiwyg_cli.shotfile.yamlmarks import Marks
from wyfiwyg_cli.terrain.load import load_terrain
from wyfiwyg_cli.terrain.model import Extent, Terrain

pytestmark = pytest.mark.timeout(60)  # real time: its 2 s readiness limits leave the vehicle no slack at 4x
TILE = ROOT / "shots" / "terrain" / "S36E149.hgt.zip"
CMAC = (-35.363261, 149.165230, 584.0)
NEAR_EDGE = (-35.0125, 149.165230, 739.2)  # 1.4 km south of the tile's north edge, on its ground


def _plan(tmp_path, origin, name="short") -> str:
    """A short shot above the real ground, planned over the tile."""
    lat, lon, alt = origin
    shot = tmp_path / f"{name}.yaml"
    shot.write_text(f"version: 2\nname: {name}\norigin: {{lat: {lat}, lon: {lon}}}\nterrain: {TILE}\n"
                    "limits: {ground_clearance: 12, max_above_ground: 100}\nkeyframes:\n"
                    "  - {position: [0, 0], above_ground: 15, heading: 270}\n"
                    "  - {position: [-40, 5], above_ground: 20, heading: 275, time: 8}\n", encoding="utf-8")
    plan = tmp_path / f"{name}.plan.json"
    assert run_cli("plan", shot, "-o", plan).exit_code == 0
    return str(plan)


@pytest.fixture(scope="module")
def cmac_plan(tmp_path_factory):
    return _plan(tmp_path_factory.mktemp("terrain"), CMAC)


def _fly(peer, plan, *extra):
    return run_cli("fly", plan, "--connect", peer.url, "--waypoints", "--accept-timing", "--json", *extra)


def _checks(r) -> dict:
    return {c["name"]: c for c in json.loads(r.stdout)["checks"]}


def test_block_points_are_where_the_vehicle_reads_them():
    """Every sample of every block lands on its node of the vehicle's grid, as the vehicle's own
    AP_Terrain maths (ported independently in the peer) places it: a whole number of spacings north
    and east of the degree, the block's and the sample's offsets from the grid's corner."""
    vehicle = VehicleTerrain(100)
    for lat, lon in [(-35.363261, 149.16523), (-35.9, 149.99), (47.3977, 8.5456), (0.4, -0.3)]:
        corner, *_ = vehicle.info(round(lat * 1e7), round(lon * 1e7))
        _, (n0, e0) = vehicle.offset_from_degree(*corner)
        la, lo = terrain.block_points(*corner, 100, range(56))
        for b in range(56):
            for i in range(16):
                _, (n, e) = vehicle.offset_from_degree(round(la[b, i] * 1e7), round(lo[b, i] * 1e7))
                # metres; 1e-7 degrees is 1 cm, and the corner itself was rounded so
                assert n - n0 == pytest.approx(100 * (4 * (b // 8) + i // 4), abs=0.03)
                assert e - e0 == pytest.approx(100 * (4 * (b % 8) + i % 4), abs=0.03)
                assert round(n / 100) == round(n0 / 100) + 4 * (b // 8) + i // 4


def test_fly_fills_the_vehicles_terrain_database_from_the_model(cmac_plan):
    with Peer(ekf_origin=CMAC) as peer:
        r = _fly(peer, cmac_plan)
        assert r.exit_code == 0, r.stderr
        assert peer.intervals.get(133, 0) > 0  # TERRAIN_REQUEST asked for (Copter's EXTRA3 is off)
        pending, loaded = peer.terrain.statistics()
    report = json.loads(r.stdout)
    checks = _checks(r)
    assert checks["vehicle terrain"]["status"] == "pass" and checks["terrain database"]["status"] == "pass"
    assert pending == 0 and loaded >= 9 * 56 and report["terrain_blocks_sent"] == len(peer.terrain_data)
    # The vehicle's heights are the model's, resampled every 100 m in whole metres.
    model = load_terrain(TILE, Origin(*CMAC), Extent(-2000, 2000, -2000, 2000))
    e, n = np.meshgrid(np.linspace(-1900, 1900, 20), np.linspace(-1900, 1900, 20))
    lat, lon, _ = pymap3d.enu2geodetic(e, n, 0 * e, *CMAC)
    vehicle = np.array([peer.terrain.height_amsl(round(a * 1e7), round(b * 1e7))
                        for a, b in zip(lat.ravel(), lon.ravel(), strict=True)])
    diff = vehicle - model.height(e, n).ravel()
    assert np.all(np.abs(diff) < 6.0) and np.sqrt(np.mean(diff ** 2)) < 1.5


def test_a_vehicle_that_never_gets_the_ground_times_out_naming_what_is_missing(cmac_plan):
    with Peer(ekf_origin=CMAC, faults=Faults(terrain_data_lost=True)) as peer:
        r = _fly(peer, cmac_plan, "--ready-timeout", "2")
    assert r.exit_code == 3
    assert "vehicle terrain: after 2 s the vehicle has no terrain data at" in r.stderr
    assert "home" in r.stderr and "still waits for" in r.stderr and "nothing was sent" in r.stderr


def test_ground_the_model_does_not_cover_is_not_sent_and_named(tmp_path):
    plan = _plan(tmp_path, NEAR_EDGE, "edge")
    with Peer(ekf_origin=NEAR_EDGE) as peer:
        r = _fly(peer, plan, "--ready-timeout", "2")
        sent = list(peer.terrain_data)
    assert r.exit_code == 3
    assert "the terrain model does not cover" in r.stderr and "blocks of the grid at -35.0" in r.stderr
    # What the tile covers went, of the grids across its edge too; no sample past it (north of -35).
    north = [terrain.block_points(m.lat, m.lon, m.grid_spacing, [m.gridbit])[0].max() for m in sent]
    assert max(north) < -35.0 and len({(m.lat, m.lon) for m in sent}) >= 6


def test_terrain_enable_0_is_said_and_nothing_is_sent(cmac_plan):
    with Peer(ekf_origin=CMAC, params={"TERRAIN_ENABLE": 0.0}) as peer:
        r = _fly(peer, cmac_plan)
    assert r.exit_code == 0, r.stderr
    checks = _checks(r)
    assert checks["terrain database"]["status"] == "skipped"
    assert "TERRAIN_ENABLE 0: the vehicle's terrain features are off" in checks["terrain database"]["detail"]
    assert "vehicle terrain" not in checks and not peer.terrain_data


def test_a_px4_vehicle_gets_no_terrain_protocol(cmac_plan):
    with Peer(PX4, ekf_origin=CMAC) as peer:
        r = _fly(peer, cmac_plan)
        assert r.exit_code == 0, r.stderr
        assert 133 not in peer.intervals and not peer.terrain_data
    checks = _checks(r)
    assert "terrain database" not in checks and "vehicle terrain" not in checks
    assert "RTL_RETURN_ALT 30 m" in checks["RTL over the ground"]["detail"]
    assert "PX4 has no terrain protocol" in checks["RTL over the ground"]["detail"]


def _line(east: float, north: float, up: float, duration: float = 20.0, speed: float = 10.0):
    """Setpoints of a flight east at `speed` from (east, north, up)."""
    n_t = int(duration * 10) + 1
    t = np.linspace(0.0, duration, n_t)
    pos = np.column_stack([east + speed * t, np.full(n_t, north), np.full(n_t, up)])
    traj = Trajectory(t=t, position=pos, velocity=np.tile([speed, 0, 0], (n_t, 1)),
                      body_heading_rad=np.full(n_t, np.pi / 2), body_yaw_rate=np.zeros(n_t),
                      gimbal_yaw_rad=np.zeros(n_t), gimbal_pitch_rad=np.zeros(n_t),
                      force=np.tile(-1.5 * GRAVITY, (n_t - 1, 1)), yaw_torque=np.zeros(n_t - 1),
                      gimbal_rates=np.zeros((n_t - 1, 2)), mass=1.5, yaw_inertia=0.03)
    return legs.from_trajectory(traj, 10.0)


def test_terrain_checks_are_one_a_block_along_the_flight_and_the_way_home():
    sp = _line(30.0, 1030.0, 20.0, duration=100.0)  # 1 km east, 1 km north of home (off the blocks' edges)
    hold = terrain.check_points(sp, Origin(*CMAC), np.zeros(3), 100.0, "hold")
    assert hold[0].where == "home" and 3 <= len(hold) <= 5  # one point in each 400 m block: home and 3 of the line
    rtl = terrain.check_points(sp, Origin(*CMAC), np.zeros(3), 100.0, "rtl")
    assert rtl[: len(hold)] == hold and any(p.where.startswith("the way home") for p in rtl)
    # Every 400 m block the flight and the straight way home cross has its point.
    e, n, _ = pymap3d.geodetic2enu([p.lat for p in rtl], [p.lon for p in rtl], CMAC[2], *CMAC)
    checked = {(int(a // 400), int(b // 400)) for a, b in zip(e, n, strict=True)}
    s = np.linspace(0.0, 1.0, 500)[:, None]
    crossed = np.vstack([sp.position[:, :2], sp.position[-1, :2] * (1 - s)])
    assert {(int(a // 400), int(b // 400)) for a, b in crossed} == checked


# ---- preflight over a ridge between the shot and home


def _ridge_shot():
    """Flat ground at 500 m with a 40 m ridge across north 450 to 650 m; the shot flies east-west at
    20 m above it 1 km north of home: a straight return crosses the ridge."""
    e = np.arange(-500.0, 500.01, 10.0)
    n = np.arange(-200.0, 1300.01, 10.0)
    h = 500.0 + 40.0 * ((n >= 450) & (n <= 650))[:, None] * np.ones_like(e)[None, :]
    shot = parse_shot({"version": 2, "origin": {"lat": CMAC[0], "lon": CMAC[1], "alt": 500.0},
                       "keyframes": [{"position": [-100, 1000, 20], "heading": 90},
                                     {"position": [100, 1000, 20], "heading": 90, "time": 20}]}, Marks(file="<r>"))
    shot.terrain, shot.ground_alt = Terrain.from_grid(h, 10.0, e[0], n[0]), 500.0
    shot.limits = dataclasses.replace(shot.limits, ground_clearance=12.0)
    return shot, preflight.FlightPlan(_line(-100.0, 1000.0, 20.0), "hold", "stream", True)


def _ground_checks(firmware: str, rtl: tuple, **capabilities) -> dict:
    shot, flight = _ridge_shot()
    info = VehicleInfo(firmware, False, None, None, None, rtl_altitude=rtl, capabilities=capabilities)
    return {c.name: c for c in preflight._ground(shot, flight, info)}


def test_rtl_alt_type_1_with_terrain_is_checked_above_the_ground():
    above_home = _ground_checks("ardupilot", ("RTL_ALT", 15.0), RTL_ALT_TYPE=0.0, TERRAIN_ENABLE=1.0)
    rtl = above_home["RTL over the ground"]
    assert rtl.status == "fail" and "it needs RTL_ALT >= 52 m" in rtl.detail and "RTL_ALT_TYPE 1" in rtl.detail
    terrain_relative = _ground_checks("ardupilot", ("RTL_ALT", 15.0), RTL_ALT_TYPE=1.0, TERRAIN_ENABLE=1.0,
                                      TERRAIN_SPACING=100.0)
    rtl = terrain_relative["RTL over the ground"]
    assert rtl.status == "pass" and "RTL_ALT_TYPE 1 (terrain-relative)" in rtl.detail
    assert terrain_relative["terrain database"].status == "pass"
    # Without the vehicle's terrain database ArduCopter returns at RTL_ALT above home after all.
    no_database = _ground_checks("ardupilot", ("RTL_ALT", 15.0), RTL_ALT_TYPE=1.0, TERRAIN_ENABLE=0.0)
    assert no_database["RTL over the ground"].status == "fail"
    assert "terrain features are off" in no_database["terrain database"].detail


def test_px4s_return_altitude_is_checked_over_the_ground():
    checks = _ground_checks("px4", ("RTL_RETURN_ALT", 30.0))
    rtl = checks["RTL over the ground"]
    assert rtl.status == "fail" and "it needs RTL_RETURN_ALT >= 52 m" in rtl.detail
    assert "PX4 has no terrain protocol" in rtl.detail and "terrain database" not in checks
    assert _ground_checks("px4", ("RTL_RETURN_ALT", 60.0))["RTL over the ground"].status == "pass"
