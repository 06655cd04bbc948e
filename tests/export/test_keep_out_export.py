"""Waypoint exports keep a version 2 shot's keep-out clearance: their straight legs (or, for an
ArduPilot mission, the flight its engine model predicts) and a MAVLink mission's take-off."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from tests.export.test_export_common import arc_trajectory
from wyfiwyg_cli.cli import app
from wyfiwyg_cli.export.ardupilot_mission import tune
from wyfiwyg_cli.export.waypoints import choose_waypoints
from wyfiwyg_cli.shotfile.scene import closest_approach, signed_distance
from wyfiwyg_cli.shotfile.types import SceneObject

CLEARANCE = 2.0


def _positions(plan) -> np.ndarray:
    return np.array([w.position for w in plan.waypoints])


@pytest.fixture(scope="module")
def corner():
    """The arc trajectory, and a box whose corner points at the arc where the straight legs of its
    1 m waypoints cut deepest, 20 cm outside the clearance of the arc itself."""
    traj = arc_trajectory(dt=0.05)
    pos = _positions(choose_waypoints(traj, 1.0, 3.0))
    mids = (pos[:-1] + pos[1:]) / 2
    i = int(np.argmax(30.0 - np.hypot(mids[:, 0], mids[:, 1] - 30.0)))  # the leg furthest inside the arc
    u = mids[i, :2] - [0.0, 30.0]
    u /= np.linalg.norm(u)
    side = 6.0
    centre = np.array([0.0, 30.0]) + (30.0 - CLEARANCE - 0.2 - side / math.sqrt(2)) * u
    heading = math.pi / 4 + math.atan2(-u[1], u[0])  # a diagonal along u: a corner towards the arc
    box = SceneObject("box", "corner", np.array([*centre, 20.0]), np.array([side, side, 10.0]), heading_rad=heading,
                      clearance=CLEARANCE, keep_out=True)
    return traj, box


def test_straight_legs_that_would_clip_a_corner_get_the_waypoints_that_keep_the_clearance(corner):
    traj, box = corner
    own = float(np.min(signed_distance(traj.position, [box], grown=False)))
    assert CLEARANCE < own < CLEARANCE + 0.25
    plain = choose_waypoints(traj, 1.0, 3.0)
    assert closest_approach(_positions(plain), [box]).distance < CLEARANCE - 0.3  # the legs cut the corner
    kept = choose_waypoints(traj, 1.0, 3.0, objects=[box])
    assert closest_approach(_positions(kept), [box]).distance >= CLEARANCE - 0.05
    assert kept.within_tolerance and kept.count <= plain.count + 3


@pytest.mark.slow
def test_an_ardupilot_mission_keeps_it_as_its_engine_flies(corner):
    traj, box = corner
    tuned = tune(traj, 1.0, 3.0, objects=[box])
    assert tuned.clearance.object is box and tuned.clearance.distance >= CLEARANCE - 0.05
    assert closest_approach(_positions(tuned.plan), [box]).distance >= CLEARANCE - 0.05


TOWER = """version: 2
name: round the tower
origin: {lat: 47.3977, lon: 8.5456, alt: 488}
vehicle: default
limits: {%(limits)s}
keyframes:
  - {name: k0, position: [30.000, -7.500, 8], heading: 90, pitch: -5, time: 0}
  - {name: k1, position: [35.304, -5.304, 8], heading: 45, pitch: -5}
  - {name: k2, position: [37.500, 0.000, 8], heading: 0, pitch: -5}
  - {name: k3, position: [35.304, 5.304, 8], heading: 315, pitch: -5}
  - {name: k4, position: [30.000, 7.500, 8], heading: 270, pitch: -5}
  - {name: k5, position: [24.696, 5.304, 8], heading: 225, pitch: -5}
  - {name: k6, position: [22.500, 0.000, 8], heading: 180, pitch: -5}
scene:
  - {name: tower, box: {center: [30, 0, 15], size: [6, 6, 30], heading: 45}, clearance: 2.9}
  - {name: wall, box: {center: [15, 0, 5], size: [1, 40, 10]}}
"""


@pytest.fixture(scope="module")
def tower_plan(tmp_path_factory):
    """A plan that circles a tower (its corners 3.1 m from the path, clearance 2.9 m) behind a wall
    between it and the origin."""
    folder = tmp_path_factory.mktemp("tower")
    shot = folder / "tower.yaml"
    shot.write_text(TOWER % {"limits": "max_altitude: 60"})
    plan = folder / "tower.plan.json"
    assert CliRunner().invoke(app, ["plan", str(shot), "-o", str(plan)]).exit_code == 0
    return plan


def export(source, fmt, *extra):
    r = CliRunner().invoke(app, ["export", str(source), "-f", fmt, "-o", str(source.parent / f"out.{fmt}"),
                                 "--tolerance-m", "2", "--tolerance-deg", "30", "--json", *extra])
    return r, json.loads(r.stdout) if r.stdout.startswith("{") else None


@pytest.mark.parametrize("fmt", ["geojson", "litchi", "dji-kmz"])
def test_every_waypoint_export_reports_and_keeps_the_clearance(tower_plan, fmt):
    r, summary = export(tower_plan, fmt)
    assert r.exit_code == 0, r.stderr
    assert summary["clearance_object"] == "tower" and summary["min_clearance_m"] >= 2.9 - 0.05


def test_a_mavlink_missions_take_off_climbs_over_the_wall(tower_plan):
    r, summary = export(tower_plan, "wpl", "--accept-timing")  # ArduPilot: judged by its engine's flight
    assert r.exit_code == 0, r.stderr
    assert summary["clearance_object"] == "tower" and summary["min_clearance_m"] >= 2.9 - 0.05
    lines = (tower_plan.parent / "out.wpl").read_text().splitlines()[1:]
    fields = [line.split("\t") for line in lines]
    takeoff = next(f for f in fields if f[3] == "22")
    # The wall's 10 m and its 2 m clearance, above the first waypoint's 8 m: a waypoint at 12 m first.
    assert float(takeoff[10]) == pytest.approx(12.0)
    after = fields[fields.index(takeoff) + 1]
    assert after[3] == "16" and float(after[10]) == pytest.approx(12.0)


def test_a_take_off_that_can_neither_climb_over_the_wall_nor_go_around_is_exit_3_and_writes_nothing(tmp_path):
    shot = tmp_path / "low.yaml"
    # The wall's ends, 20 m either side, are outside the fence: no way around it either.
    shot.write_text(TOWER % {"limits": "max_altitude: 11, fence: [[-5, -15], [45, -15], [45, 15], [-5, 15]]"})
    r, summary = export(shot, "qgc-plan", "--firmware", "px4")
    assert r.exit_code == 3 and not (tmp_path / "out.qgc-plan").exists()
    assert "to pass over scene box 'wall'" in r.stderr and "above max_altitude 11 m" in r.stderr
