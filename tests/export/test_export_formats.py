"""Every format: a golden file (exact output) and a read-back through the consumer's own rules.

Regenerate the goldens after an intended change with WYFIWYG_UPDATE_GOLDEN=1.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lxml import etree

from tests.conftest import TESTS
from tests.export.test_export_common import ORIGIN, arc_trajectory
from wyfiwyg_cli.base.geo import geodetic_to_enu
from wyfiwyg_cli.export.formats import FORMATS, ExportOptions, export_trajectory
from wyfiwyg_cli.export.wpl import wpl_text
from wyfiwyg_cli.mission.items import MissionItem
from wyfiwyg_cli.shotfile.types import Limits

GOLDEN = TESTS / "golden" / "export"
FENCE = np.array([[-20.0, -20.0], [50.0, -20.0], [50.0, 50.0], [-20.0, 50.0]])
LIMITS = Limits(min_altitude=5.0, max_altitude=60.0, fence=FENCE, max_distance=100.0)
KML = "{http://www.opengis.net/kml/2.2}"
GX = "{http://www.google.com/kml/ext/2.2}"
WPML = "{http://www.dji.com/wpmz/1.0.2}"


@pytest.fixture(scope="module")
def traj():
    return arc_trajectory()


def _export(traj, name, **options):
    return export_trajectory(traj, FORMATS[name], ORIGIN, "arc & test", LIMITS, ExportOptions(**options))


def _golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if os.environ.get("WYFIWYG_UPDATE_GOLDEN"):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    assert path.exists(), f"missing golden {path}; run with WYFIWYG_UPDATE_GOLDEN=1"
    assert text == path.read_text(encoding="utf-8"), f"{name} differs from its golden file"


def _kmz_members(data: bytes) -> dict[str, str]:
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        return {n: zf.read(n).decode("utf-8") for n in zf.namelist()}


@pytest.mark.parametrize("name,golden", [
    ("qgc-plan", "arc.plan"), ("wpl", "arc.waypoints"), ("litchi", "arc.litchi.csv"), ("kml", "arc.kml"),
    ("csv", "arc.csv"), ("geojson", "arc.geojson"),
])
def test_text_formats_match_golden(traj, name, golden):
    _golden(golden, _export(traj, name).data)


def test_px4_plan_matches_golden(traj):
    _golden("arc.px4.plan", _export(traj, "qgc-plan", firmware="px4", end="rtl").data)


def test_kmz_members_match_golden(traj):
    members = _kmz_members(_export(traj, "dji-kmz").data)
    assert sorted(members) == ["wpmz/template.kml", "wpmz/waylines.wpml"]
    _golden("arc.template.kml", members["wpmz/template.kml"])
    _golden("arc.waylines.wpml", members["wpmz/waylines.wpml"])


def test_kmz_is_deterministic(traj):
    assert _export(traj, "dji-kmz").data == _export(traj, "dji-kmz").data


def test_wpl_reads_back_through_pymavlink(traj, tmp_path):
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavwp

    exp = _export(traj, "wpl")
    path = tmp_path / "m.waypoints"
    path.write_text(exp.data)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == exp.mission_items + 1
    home = loader.wp(0)
    assert (home.frame, home.command, home.current) == (0, 16, 1)
    assert (home.x, home.y, home.z) == pytest.approx((ORIGIN.lat, ORIGIN.lon, ORIGIN.alt))
    lines = exp.data.splitlines()
    assert lines[0] == "QGC WPL 110" and all(len(line.split("\t")) == 12 for line in lines[1:])
    navs = [loader.wp(i) for i in range(1, loader.count()) if loader.wp(i).command == 16]
    plan = exp.plan
    for wp, w in zip(navs, plan.waypoints, strict=True):
        assert wp.frame == 3
        back = geodetic_to_enu(wp.x, wp.y, ORIGIN.alt + wp.z, ORIGIN)
        assert np.allclose(back, w.position, atol=2e-3)  # 8 decimals: about a millimetre


def test_qgc_plan_has_qgc_required_keys(traj):
    exp = _export(traj, "qgc-plan")
    doc = json.loads(exp.data)  # strict JSON: json.loads would accept NaN, so check the text too
    assert "NaN" not in exp.data
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and "groundStation" in doc
    mission = doc["mission"]
    assert mission["version"] == 2 and mission["firmwareType"] == 3
    assert mission["plannedHomePosition"] == pytest.approx([ORIGIN.lat, ORIGIN.lon, ORIGIN.alt])
    assert len(mission["items"]) == exp.mission_items
    for seq, item in enumerate(mission["items"], start=1):
        assert {"type", "frame", "command", "autoContinue", "params"} <= item.keys()
        assert item["type"] == "SimpleItem" and len(item["params"]) == 7 and item["doJumpId"] == seq
        assert isinstance(item["autoContinue"], bool)
    # ArduPilot refuses NaN in mission items: none reach the file, not even as null
    assert all(p is not None for i in mission["items"] for p in i["params"][:4])
    fence = doc["geoFence"]
    assert fence["version"] == 2 and len(fence["polygons"]) == 1 and len(fence["circles"]) == 1
    poly = np.array(fence["polygons"][0]["polygon"])
    enu = geodetic_to_enu(poly[:, 0], poly[:, 1], np.full(len(poly), ORIGIN.alt), ORIGIN)[:, :2]
    assert np.allclose(enu, LIMITS.fence[::-1], atol=1e-3)
    area = 0.5 * np.sum(enu[:, 0] * np.roll(enu[:, 1], -1) - np.roll(enu[:, 0], -1) * enu[:, 1])
    assert area < 0  # clockwise, as QGC winds fences
    assert fence["circles"][0]["circle"]["radius"] == 100.0
    assert fence["altitudeBand"] == {"min": 5.0, "max": 60.0, "reference": "home"}


def test_kmz_parses_with_lon_lat_order(traj):
    exp = _export(traj, "dji-kmz")
    for member, height in (("wpmz/template.kml", "height"), ("wpmz/waylines.wpml", "executeHeight")):
        root = etree.fromstring(_kmz_members(exp.data)[member].encode())
        marks = root.findall(f"{KML}Document/{KML}Folder/{KML}Placemark")
        assert len(marks) == exp.plan.count
        for mark, w in zip(marks, exp.plan.waypoints, strict=True):
            lon, lat = map(float, mark.find(f"{KML}Point/{KML}coordinates").text.split(","))
            back = geodetic_to_enu(lat, lon, ORIGIN.alt + w.position[2], ORIGIN)
            assert np.allclose(back, w.position, atol=2e-3)
            assert float(mark.find(f"{WPML}{height}").text) == pytest.approx(w.position[2], abs=0.01)
            angle = float(mark.find(f"{WPML}waypointHeadingParam/{WPML}waypointHeadingAngle").text)
            assert -180 <= angle <= 180
            assert (angle - w.heading_deg + 180) % 360 - 180 == pytest.approx(0, abs=0.01)
    funcs = [e.text for e in root.iter(f"{WPML}actionActuatorFunc")]
    assert funcs[0] == "startRecord" and funcs[-1] == "stopRecord"
    assert funcs.count("gimbalEvenlyRotate") == exp.plan.count - 1


def test_kml_parses_path_and_tour(traj):
    root = etree.fromstring(_export(traj, "kml").data.encode())
    coords = root.find(f".//{KML}LineString/{KML}coordinates").text.split()
    assert len(coords) == len(traj.t)
    lon, lat, alt = map(float, coords[-1].split(","))
    assert np.allclose(geodetic_to_enu(lat, lon, alt, ORIGIN), traj.position[-1], atol=2e-3)
    cams = root.findall(f".//{GX}Tour/{GX}Playlist/{GX}FlyTo/{KML}Camera")
    assert len(cams) == int(traj.duration * 5) + 1
    tilt = float(cams[-1].find(f"{KML}tilt").text)
    assert tilt == pytest.approx(90 + math.degrees(traj.pitch_rad[-1]), abs=0.01)  # 50: 40 deg down
    assert float(cams[-1].find(f"{KML}heading").text) == pytest.approx(200.0, abs=0.5)
    assert root.find(f"{KML}Document/{KML}name").text == "arc & test"


def test_geojson_positions_are_lon_lat(traj):
    doc = json.loads(_export(traj, "geojson").data)
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds[0] == "trajectory" and "fence" in kinds and kinds.count("keyframe") == 3
    lon, lat, alt = doc["features"][0]["geometry"]["coordinates"][0]
    assert (lon, lat) == pytest.approx((ORIGIN.lon, ORIGIN.lat), abs=1e-8) and alt == pytest.approx(508.0)
    fence = next(f for f in doc["features"] if f["properties"]["kind"] == "fence")
    ring = fence["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and len(ring) == 5
    end = doc["features"][0]["geometry"]["coordinates"][-1]
    assert np.allclose(geodetic_to_enu(end[1], end[0], end[2], ORIGIN), traj.position[-1], atol=2e-3)


def test_litchi_rows_have_46_columns(traj):
    exp = _export(traj, "litchi")
    rows = list(csv.reader(io.StringIO(exp.data)))
    assert all(len(r) == 46 for r in rows) and len(rows) == exp.plan.count + 1
    head = rows[0]
    first = dict(zip(head, rows[1], strict=True))
    assert (first["actiontype1"], first["actiontype2"]) == ("2", "0")  # record, then stay for the hold
    assert int(first["actionparam2"]) == round(exp.plan.waypoints[0].hold_s * 1000)
    assert float(first["speed(m/s)"]) == pytest.approx(exp.plan.waypoints[1].speed, abs=0.005)
    last = dict(zip(head, rows[-1], strict=True))
    assert last["actiontype1"] == "3" and float(last["gimbalpitchangle"]) == pytest.approx(-40.0)


def test_csv_columns_and_values(traj):
    rows = list(csv.reader(io.StringIO(_export(traj, "csv").data)))
    head = rows[0]
    assert head[:4] == ["t_s", "east_m", "north_m", "up_m"] and "heading_deg" in head and "lat_deg" in head
    table = np.array(rows[1:], float)
    assert len(table) == len(traj.t)
    assert np.allclose(table[:, 1:4], traj.position, atol=1e-4)
    no_origin = export_trajectory(traj, FORMATS["csv"], None, "x")
    assert "lat_deg" not in no_origin.data.splitlines()[0]


finite = st.floats(-1e4, 1e4, allow_nan=False)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([16, 22, 115, 178, 1000, 2500]), st.sampled_from([2, 3]),
                          st.tuples(finite, finite, finite, st.one_of(finite, st.just(math.nan))),
                          st.floats(-90, 90), st.floats(-180, 180), finite, st.booleans()),
                min_size=1, max_size=8))
def test_wpl_round_trips_any_items(tmp_path_factory, raw):
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavwp

    items = [MissionItem(c, f, p, x, y, z, a) for c, f, p, x, y, z, a in raw]
    path = tmp_path_factory.mktemp("wpl") / "m.waypoints"
    path.write_text(wpl_text(items, ORIGIN))
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(items) + 1
    for seq, item in enumerate(items, start=1):
        wp = loader.wp(seq)
        assert (wp.seq, wp.command, wp.frame, wp.autocontinue, wp.current) == (
            seq, item.command, item.frame, int(item.autocontinue), 0)
        got = (wp.param1, wp.param2, wp.param3, wp.param4, wp.x, wp.y, wp.z)
        want = (*item.params, item.x, item.y, item.z)
        for g, w in zip(got, want, strict=True):
            # MISSION_ITEM carries float32: compare at its precision; NaN stays NaN
            assert (math.isnan(g) and math.isnan(w)) or g == pytest.approx(w, rel=1e-6, abs=1e-8)
