"""The approach over the ground (mission/route.py, legs.py, and the MAVLink missions' take-off): with
a terrain model its level legs keep limits.ground_clearance above the model, over a ridge between the
take-off point and the first pose, where the flat-ground route flies into it."""

from __future__ import annotations

import dataclasses
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.export.test_export_common import ORIGIN, arc_trajectory
from wyfiwyg_cli.export.formats import FORMATS, ExportOptions, export_trajectory
from wyfiwyg_cli.mission import legs
from wyfiwyg_cli.mission.route import ground_floor, route_to
from wyfiwyg_cli.optimiser.ground import height_above
from wyfiwyg_cli.shotfile.types import Limits, SceneObject
from wyfiwyg_cli.shotfile.vehicle import PROFILES
from wyfiwyg_cli.terrain.model import Terrain

CLEARANCE = 10.0
RIDGE_M = 40.0  # above the take-off point, 150 m east of it


def ridge(top: float = RIDGE_M) -> Terrain:
    """Flat at the take-off height but for a north-south ridge at east 150 m (hillside-like)."""
    e = np.arange(-200.0, 500.01, 5.0)
    n = np.arange(-300.0, 300.01, 5.0)
    ee, _ = np.meshgrid(e, n)
    return Terrain.from_grid(ORIGIN.alt + top * np.exp(-((ee - 150.0) ** 2) / (2 * 25.0 ** 2)), 5.0, e[0], n[0])


def ground(top: float = RIDGE_M, **limits):
    return SimpleNamespace(terrain=ridge(top), ground_alt=ORIGIN.alt,
                           limits=Limits(ground_clearance=CLEARANCE, **limits))


def _level(route) -> np.ndarray:
    """Points along the route's level legs (from the top of the climb to above the end), 1 m apart."""
    pts = route.points[1:-1]
    out = [np.linspace(a, b, max(2, int(np.linalg.norm(b - a)) + 1)) for a, b in zip(pts, pts[1:], strict=False)]
    return np.vstack(out)


def test_the_route_crosses_the_ridge_by_the_clearance_where_the_flat_one_flies_into_it():
    start, end = np.zeros(3), np.array([300.0, 0.0, 20.0])
    g = ground()
    flat = route_to(start, end, [])
    assert flat.cruise == 20.0 and height_above(g, _level(flat)).min() < 0  # into the ridge
    over = route_to(start, end, [], ground=g)
    assert over.blocked is None
    assert over.cruise == pytest.approx(RIDGE_M + CLEARANCE, abs=0.05)
    assert height_above(g, _level(over)).min() >= CLEARANCE - 0.05
    assert ground_floor(np.array([[0.0, 0.0], [300.0, 0.0]]), None) == -math.inf


def test_no_ground_to_cross_leaves_the_route_as_it_was():
    flat = route_to(np.zeros(3), np.array([100.0, 0.0, 20.0]), [], ground=ground(top=0.0))
    assert flat.cruise == 20.0 and flat.blocked is None


def test_a_crossing_above_the_ceiling_is_blocked_saying_why():
    route = route_to(np.zeros(3), np.array([300.0, 0.0, 20.0]), [], ceiling=30.0, ground=ground())
    assert route.blocked and "ground_clearance" in route.blocked and "max_altitude 30" in route.blocked


def test_a_way_round_an_object_is_raised_over_the_ground_too():
    wall = SceneObject("box", "wall", np.array([80.0, 0.0, 30.0]), np.array([4.0, 400.0, 60.0]), clearance=2.0,
                       keep_out=True)
    g = ground()
    route = route_to(np.zeros(3), np.array([300.0, 0.0, 20.0]), [wall], ground=g)
    assert route.blocked is None and route.cruise >= RIDGE_M + CLEARANCE - 0.05
    assert height_above(g, _level(route)).min() >= CLEARANCE - 0.05


def test_the_streamed_approach_keeps_the_clearance_off_the_climb():
    traj = arc_trajectory()
    traj = dataclasses.replace(traj, position=traj.position + np.array([300.0, 0.0, 0.0]))
    g = ground()
    route = route_to(np.zeros(3), traj.position[0], [], ground=g)
    sp = legs.approach(PROFILES["default"], np.zeros(3), 0.0, traj, 10.0, route)
    climbing = np.array([sp.phase_at(float(t)) == "climb" for t in sp.t])
    above = height_above(g, sp.position)
    assert above[~climbing].min() >= CLEARANCE - 0.05
    assert sp.position[:, 2].max() == pytest.approx(RIDGE_M + CLEARANCE, abs=0.05)


def test_a_mavlink_missions_take_off_climbs_over_the_ridge():
    traj = arc_trajectory()
    traj = dataclasses.replace(traj, position=traj.position + np.array([300.0, 0.0, 0.0]))
    exported = export_trajectory(traj, FORMATS["qgc-plan"], ORIGIN, "ridge", None, ExportOptions(), ground=ground())
    items = json.loads(exported.data)["mission"]["items"]
    takeoff = next(it for it in items if it["command"] == 22)
    assert takeoff["params"][6] == pytest.approx(RIDGE_M + CLEARANCE, abs=0.05)
    flat = export_trajectory(traj, FORMATS["qgc-plan"], ORIGIN, "ridge", None, ExportOptions())
    assert next(it for it in json.loads(flat.data)["mission"]["items"] if it["command"] == 22)["params"][6] == 20.0


def test_a_dji_missions_safe_take_off_height_crosses_the_ridge():
    import io
    import zipfile

    traj = arc_trajectory()
    traj = dataclasses.replace(traj, position=traj.position + np.array([300.0, 0.0, 0.0]))
    heights = {}
    for key, g in (("over", ground()), ("flat", None)):
        data = export_trajectory(traj, FORMATS["dji-kmz"], ORIGIN, "ridge", None, ExportOptions(), ground=g).data
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            text = zf.read("wpmz/waylines.wpml").decode()
        heights[key] = float(text.split("<wpml:takeOffSecurityHeight>")[1].split("<")[0])
    assert heights == pytest.approx({"over": RIDGE_M + CLEARANCE, "flat": 20.0}, abs=0.05)


@pytest.mark.parametrize("name", ["qgc-plan", "litchi", "dji-kmz", "ardupilot-onboard"])
def test_a_missions_legs_are_measured_over_the_ground(name):
    traj = arc_trajectory()
    traj = dataclasses.replace(traj, position=traj.position + np.array([300.0, 0.0, 0.0]))
    summary = export_trajectory(traj, FORMATS[name], ORIGIN, "ridge", None, ExportOptions(),
                                ground=ground()).summary()
    # the arc flies 20 m over flat ground; a MAVLink or DJI take-off's crossing over the ridge keeps its
    # clearance (Litchi flies from wherever it is: its waypoints only)
    assert summary["mission_min_above_ground_m"] == pytest.approx(20.0 if name == "litchi" else 10.0, abs=0.1)
    assert "mission_min_above_ground_m" not in export_trajectory(traj, FORMATS[name], ORIGIN, "ridge", None,
                                                                 ExportOptions()).summary()


@pytest.mark.parametrize("mode", ["stream", "mission"])
def test_fly_routes_its_approach_over_the_ridge_and_passes_the_ground_check(mode):
    from wyfiwyg_cli.base.geo import Origin
    from wyfiwyg_cli.mavlink.flight import FlyOptions, prepare
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.shotfile.load import parse_shot
    from wyfiwyg_cli.shotfile.yamlmarks import Marks

    shot = parse_shot({"version": 2, "keyframes": [{"position": [300, 0, 20], "heading": 90},
                                                   {"position": [400, 0, 20], "heading": 90, "time": 15}]},
                      Marks(file="<ridge>"))
    g = ground()
    shot.origin = Origin(ORIGIN.lat, ORIGIN.lon, ORIGIN.alt)
    shot.terrain, shot.ground_alt = g.terrain, g.ground_alt
    shot.limits = dataclasses.replace(shot.limits, ground_clearance=CLEARANCE, min_altitude=-1e4, max_altitude=1e4)
    prepared = prepare(plan_shot(shot), FlyOptions(mode=mode, accept_timing=True), "ardupilot")
    assert prepared.route.cruise == pytest.approx(RIDGE_M + CLEARANCE, abs=0.05)
    check = next(c for c in prepared.checks if c.name == "ground clearance")
    assert check.status == "pass", check.detail
    if mode == "mission":
        takeoff = next(it for it in prepared.items if it.command == 22)
        assert takeoff.z == pytest.approx(RIDGE_M + CLEARANCE, abs=0.05)


@settings(max_examples=25, deadline=None)
@given(top=st.floats(0.0, 80.0), east=st.floats(-50.0, 350.0), north=st.floats(-150.0, 150.0),
       up=st.floats(5.0, 60.0))
def test_no_ridge_brings_the_routes_level_legs_below_the_clearance(top, east, north, up):
    g = ground(top)
    route = route_to(np.zeros(3), np.array([east, north, up]), [], ground=g)
    assert route.blocked is None and route.cruise >= up
    assert height_above(g, _level(route)).min() >= CLEARANCE - 1e-6


def test_a_vehicle_reporting_itself_a_little_below_the_ground_at_an_objects_foot_is_not_under_it():
    """PX4 SIH reported -0.1 m at its home, which the orbit puts inside the lighthouse it circles."""
    from wyfiwyg_cli.mission import route
    from wyfiwyg_cli.shotfile.scene import SceneObject

    tower = SceneObject("cylinder", "lighthouse", np.array([0.0, 0.0, 11.0]), np.array([6.0, 6.0, 22.0]),
                        radius=3.0, clearance=2.0, keep_out=True)
    on_ground = route.route_to(np.array([0.0, 0.0, -0.1]), np.array([40.0, 0.0, 25.0]), [tower], ceiling=120)
    assert on_ground.blocked is None and on_ground.inside == (tower,)
    under = route.route_to(np.array([0.0, 0.0, -0.5]), np.array([40.0, 0.0, 25.0]), [tower], ceiling=120)
    assert under.blocked is not None and "0.5 m below scene cylinder 'lighthouse'" in under.blocked
