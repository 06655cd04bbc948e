"""Which height each export writes (export/heights.py, docs/cli.md's table): the waypoint formats
relative to the take-off point in the frame their engines fly it, KML AMSL on the ground, CSV and
GeoJSON both AMSL and above the ground; a shot over a model without origin.alt takes off at the
model's ground, and `export --terrain` of a plan refuses another model than the plan's."""

from __future__ import annotations

import csv
import io
import json
import re
import zipfile
from types import SimpleNamespace

import numpy as np
import pytest
from lxml import etree

from tests.conftest import ROOT, run_cli
from tests.export.test_export_common import ORIGIN, arc_trajectory
from wyfiwyg_cli.export.formats import FORMATS, ExportOptions, export_trajectory
from wyfiwyg_cli.export.heights import REFERENCES
from wyfiwyg_cli.mission.items import FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION
from wyfiwyg_cli.shotfile.types import Limits
from wyfiwyg_cli.terrain.model import Terrain

TILE = ROOT / "shots" / "terrain" / "S36E149.hgt.zip"
CMAC = {"lat": -35.363261, "lon": 149.165230}
KML = "{http://www.opengis.net/kml/2.2}"
WPML = "{http://www.dji.com/wpmz/1.0.2}"


def slope() -> Terrain:
    """Ground rising 0.2 m per metre east from the take-off point's 488 m AMSL."""
    e = np.arange(-100.0, 200.01, 10.0)
    n = np.arange(-100.0, 200.01, 10.0)
    ee, _ = np.meshgrid(e, n)
    return Terrain.from_grid(ORIGIN.alt + 0.2 * ee, 10.0, e[0], n[0])


GROUND = SimpleNamespace(terrain=slope(), ground_alt=ORIGIN.alt, limits=Limits(ground_clearance=10.0))


@pytest.fixture(scope="module")
def traj():
    return arc_trajectory()


def _export(traj, name, ground=GROUND):
    return export_trajectory(traj, FORMATS[name], ORIGIN, "arc", None, ExportOptions(), ground=ground)


@pytest.mark.parametrize("name", sorted(FORMATS))
def test_every_format_says_which_height_it_writes(traj, name):
    assert _export(traj, name).summary()["heights"] == REFERENCES[name]


@pytest.mark.parametrize("name", ["qgc-plan", "wpl"])
def test_mavlink_missions_fly_heights_above_home_and_give_home_amsl(traj, name):
    data = _export(traj, name).data
    if name == "qgc-plan":
        doc = json.loads(data)
        assert doc["mission"]["plannedHomePosition"][2] == ORIGIN.alt
        rows = [(it["frame"], it["params"][6]) for it in doc["mission"]["items"]]
    else:
        lines = [ln.split("\t") for ln in data.splitlines()[1:]]
        assert int(lines[0][2]) == FRAME_GLOBAL and float(lines[0][10]) == ORIGIN.alt
        rows = [(int(f[2]), float(f[10])) for f in lines[1:]]
    frames = {f for f, _ in rows}
    assert frames <= {FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION}
    # the shot's 20 m above the take-off point, not AMSL and not above the sloping ground
    assert max(z for f, z in rows if f == FRAME_GLOBAL_RELATIVE_ALT) == pytest.approx(20.0, abs=1e-6)


def test_litchi_altitudes_are_above_the_take_off_point(traj):
    rows = list(csv.DictReader(io.StringIO(_export(traj, "litchi").data)))
    assert {r["altitudemode"] for r in rows} == {"0"}
    assert {float(r["altitude(m)"]) for r in rows} == {20.0}


def test_dji_heights_are_relative_to_the_start_point(traj):
    with zipfile.ZipFile(io.BytesIO(_export(traj, "dji-kmz").data)) as zf:
        template = etree.fromstring(zf.read("wpmz/template.kml"))
        waylines = etree.fromstring(zf.read("wpmz/waylines.wpml"))
    assert [e.text for e in template.iter(f"{WPML}heightMode")] == ["relativeToStartPoint"]
    assert [e.text for e in waylines.iter(f"{WPML}executeHeightMode")] == ["relativeToStartPoint"]
    assert {float(e.text) for e in waylines.iter(f"{WPML}executeHeight")} == {20.0}


def test_kml_is_absolute_at_the_take_off_height_plus_up(traj):
    root = etree.fromstring(_export(traj, "kml").data.encode())
    assert {e.text for e in root.iter(f"{KML}altitudeMode")} == {"absolute"}
    alts = [float(e.text) for e in root.iter(f"{KML}altitude")]
    assert alts == pytest.approx([ORIGIN.alt + 20.0] * len(alts), abs=0.01)


def test_csv_carries_amsl_and_above_the_ground(traj):
    rows = list(csv.DictReader(io.StringIO(_export(traj, "csv").data)))
    e = np.array([float(r["east_m"]) for r in rows])
    amsl = np.array([float(r["alt_amsl_m"]) for r in rows])
    above = np.array([float(r["above_ground_m"]) for r in rows])
    assert amsl == pytest.approx(ORIGIN.alt + 20.0, abs=1e-3)
    assert above == pytest.approx(20.0 - 0.2 * e, abs=1e-3)  # the ground rises east under the arc
    flat = list(csv.DictReader(io.StringIO(_export(traj, "csv", ground=None).data)))
    assert [r["above_ground_m"] for r in flat] == [r["up_m"] for r in flat]


def test_geojson_carries_amsl_and_above_the_ground(traj):
    doc = json.loads(_export(traj, "geojson").data)
    path = doc["features"][0]
    lon_e = np.array([c[0] for c in path["geometry"]["coordinates"]])
    assert path["properties"]["alt_amsl_m"] == [c[2] for c in path["geometry"]["coordinates"]]
    above = np.array(path["properties"]["above_ground_m"])
    assert above[0] == pytest.approx(20.0, abs=0.01) and above[-1] < above[0] - 5  # east, up the slope
    assert np.all(np.diff(above[lon_e.argsort()]) <= 0.02)
    for f in doc["features"][1:]:
        if f["properties"]["kind"] in ("waypoint", "keyframe"):
            assert f["properties"]["alt_amsl_m"] == f["geometry"]["coordinates"][2]
            assert "above_ground_m" in f["properties"]


def _shot(tmp_path, terrain: str | None = None, alt: float | None = None) -> str:
    origin = {**CMAC, **({"alt": alt} if alt is not None else {})}
    data = {"version": 2, "origin": origin, "keyframes": [
        {"position": [0, 0, 20], "heading": 270}, {"position": [-150, 0, 30], "heading": 270, "time": 20}]}
    if terrain:
        data["terrain"] = terrain
    path = tmp_path / "up.yaml"
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def test_a_shot_without_origin_alt_exports_on_the_models_ground(tmp_path, cwd):
    from wyfiwyg_cli.shotfile.load import load_shot

    shot = load_shot(_shot(tmp_path, str(TILE)))
    at_origin = float(shot.terrain.height(0.0, 0.0))
    assert shot.origin.alt == shot.ground_alt == pytest.approx(at_origin)
    result = run_cli("export", _shot(tmp_path, str(TILE)), "--format", "kml", "-o", "up.kml")
    assert result.exit_code == 0, result.stderr
    first = re.search(r"<coordinates>[^,]+,[^,]+,([-\d.]+)", (cwd / "up.kml").read_text()).group(1)
    assert float(first) == pytest.approx(at_origin + 20.0, abs=0.05)  # on the ground, not at sea level


def test_export_takes_terrain_and_refuses_a_plan_over_another_model(tmp_path, cwd):
    shot = _shot(tmp_path, alt=585.0)
    result = run_cli("export", shot, "--format", "csv", "--terrain", TILE, "-o", "up.csv", "--json")
    assert result.exit_code == 0, result.stderr
    rows = list(csv.DictReader(io.StringIO((cwd / "up.csv").read_text())))
    assert float(rows[0]["above_ground_m"]) == pytest.approx(20.0, abs=1.5)
    assert run_cli("plan", shot, "--terrain", TILE, "-o", "up.plan.json").exit_code == 0
    other = tmp_path / "other" / "S36E149.hgt"  # the same heights, unzipped: another file
    other.parent.mkdir()
    with zipfile.ZipFile(TILE) as zf:
        other.write_bytes(zf.read("S36E149.hgt"))
    refused = run_cli("export", "up.plan.json", "--format", "csv", "--terrain", other, "-o", "x.csv")
    assert refused.exit_code == 2 and "is not the terrain model the plan" in refused.stderr
    assert not (cwd / "x.csv").exists()
    same = run_cli("export", "up.plan.json", "--format", "csv", "--terrain", TILE, "-o", "y.csv")
    assert same.exit_code == 0, same.stderr


def test_export_and_compare_refuse_a_plan_whose_model_is_gone(tmp_path, cwd):
    tile = tmp_path / "gone" / "S36E149.hgt.zip"
    tile.parent.mkdir()
    tile.write_bytes(TILE.read_bytes())
    assert run_cli("plan", _shot(tmp_path, str(tile), alt=585.0), "-o", "up.plan.json").exit_code == 0
    assert run_cli("export", "up.plan.json", "--format", "csv", "-o", "up.csv").exit_code == 0
    tile.unlink()
    for args in (("export", "up.plan.json", "--format", "csv", "-o", "x.csv"), ("compare", "up.plan.json", "up.csv")):
        refused = run_cli(*args)
        assert refused.exit_code == 2 and "terrain" in refused.stderr, refused.stderr
    assert not (cwd / "x.csv").exists()
