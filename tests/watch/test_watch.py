"""`wyfiwyg watch`'s library against real files, a real server and real re-timing processes: what a save
publishes, that a broken save keeps the last good plan, that a newer save supersedes an older re-plan
(and kills an older re-timing), and that the server answers only its own addresses, on 127.0.0.1."""

from __future__ import annotations

import http.client
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests.conftest import SHOTS_DIR
from wyfiwyg_cli.commands.plan import format_table
from wyfiwyg_cli.watch.replan import Hub, PlanOptions, Replanner

BROKEN = "version: 1\nname: half typed\nkeyframes:\n  - {position: [0, 0, 10], heading: 0\n"


@pytest.fixture
def shot(tmp_path) -> Path:
    path = tmp_path / "r.yaml"
    shutil.copy(SHOTS_DIR / "reveal.yaml", path)
    return path


def _replanner(files, optimize_time=False):
    hub = Hub([str(f) for f in files])
    return hub, Replanner(hub, PlanOptions(optimize_time=optimize_time), lambda s: format_table([s]))


def test_a_save_publishes_the_plan_with_its_summary_and_samples(shot):
    from wyfiwyg_cli.base.fileio import dumps_strict_json

    hub, replanner = _replanner([shot])
    replanner.saved(0)
    assert replanner.step()
    section = hub.sections[0]
    state = section.state()
    assert state["status"] == "ok" and state["errors"] == [] and state["version"] == 1
    plan = state["plan"]
    assert plan["name"] == "church reveal" and "church reveal  20.0" in plan["table"]
    assert plan["duration_s"] == pytest.approx(20.0)
    series = plan["series"]
    assert {len(v) for v in series.values()} == {401} and series["t"][-1] == pytest.approx(20.0)
    assert series["path"][0] == 0 and series["path"][-1] == pytest.approx(1.0)
    assert [k["name"] for k in plan["keyframes"]] == [k.name for k in section.frames.result.shot.keyframes]
    assert json.loads(dumps_strict_json(state))["plan"]["keyframes"][0]["asked"] == [0.0, -60.0, 3.0]
    assert not replanner.step()  # nothing more pending


def test_the_map_gets_solids_as_they_stand_and_their_clearance(tmp_path):
    # orbit's lighthouse is a cylinder: a circle on the map, and a wider one for its clearance
    orbit = tmp_path / "o.yaml"
    shutil.copy(SHOTS_DIR / "orbit.yaml", orbit)
    hub, replanner = _replanner([orbit])
    replanner.saved(0)
    replanner.step()
    (tower,) = [o for o in hub.sections[0].state()["plan"]["scene"] if o["kind"] == "cylinder"]
    shot_object = next(o for o in hub.sections[0].frames.result.shot.scene if o.kind == "cylinder")
    centre = np.array(tower["center"][:2])
    for key, radius in (("footprint", shot_object.radius), ("grown", shot_object.radius + shot_object.clearance)):
        r = np.linalg.norm(np.array(tower[key]) - centre, axis=1)
        assert len(r) >= 16 and r.min() >= radius - 0.01 and r.max() <= radius * 1.02 + 0.01, key


def test_a_broken_save_shows_its_error_and_keeps_the_last_good_plan(shot):
    hub, replanner = _replanner([shot])
    replanner.saved(0)
    replanner.step()
    good = hub.sections[0].state()
    shot.write_text(BROKEN)
    replanner.saved(0)
    replanner.step()
    state = hub.sections[0].state()
    assert state["status"] == "error" and state["plan"] is good["plan"] and state["plan_version"] == 1
    assert state["errors"] == [f"error: {shot}:5:1: invalid YAML: expected ',' or '}}', but got '<stream end>'"]
    shot.write_text((SHOTS_DIR / "reveal.yaml").read_text().replace("church reveal", "edited"))
    replanner.saved(0)
    replanner.step()
    state = hub.sections[0].state()
    assert state["status"] == "ok" and state["errors"] == [] and state["plan"]["name"] == "edited"
    assert state["plan_version"] == 2


def test_saves_coalesce_and_a_newer_save_drops_an_older_plan(shot):
    hub, replanner = _replanner([shot])
    replanner.saved(0)
    replanner.saved(0)
    assert replanner.step() and not replanner.step()  # two saves before the worker got to them: one plan
    section = hub.sections[0]
    assert section.version == 1
    replanner.saved(0)  # generation 3 while generation 2's plan is (as if) still running
    replanner._plan(section, 2)
    assert section.version == 1  # the older plan ended after the newer save: not shown
    assert replanner.step() and section.version == 2


@pytest.mark.parametrize("n", [1, 2, 401, 1500, 1501, 12001])
def test_plotted_series_are_thinned_to_a_screen_keeping_both_ends(n):
    from wyfiwyg_cli.watch.payload import MAX_POINTS, _thin

    at = _thin(n)
    assert at[0] == 0 and at[-1] == n - 1 and len(at) == min(n, MAX_POINTS) and np.all(np.diff(at) > 0)


def test_several_shots_are_one_section_each(shot, tmp_path):
    other = tmp_path / "o.yaml"
    shutil.copy(SHOTS_DIR / "orbit.yaml", other)
    hub, replanner = _replanner([shot, other])
    replanner.saved(1)
    replanner.step()
    assert hub.sections[0].plan is None and hub.sections[1].plan["name"] != "church reveal"


def test_optimize_time_shows_the_plain_plan_then_the_retimed_one_and_a_save_kills_an_older_retiming(shot):
    hub, replanner = _replanner([shot], optimize_time=True)
    section = hub.sections[0]
    try:
        replanner.saved(0)
        replanner.step()
        assert section.status == "re-timing" and section.plan is not None
        first = replanner._retimes[0]
        replanner.saved(0)  # a newer save: the older re-timing ends at once
        assert first.wait(timeout=30) != 0
        replanner.step()
        plain = section.plan
        assert section.status == "re-timing"
        replanner.step(wait=True)  # the re-timed shot's plan
        assert section.status == "ok" and section.notes[0].startswith("--optimize-time: moved")
        assert section.plan["keyframes"][2]["time_s"] != plain["keyframes"][2]["time_s"]
        assert section.generation == 2
    finally:
        replanner.stop()
    assert not replanner._retimes


# ---- the server
@pytest.fixture
def served(shot, tmp_path):
    from wyfiwyg_cli.watch.server import WatchServer

    (tmp_path / "secret.txt").write_text("SECRET-CONTENTS\n")
    hub, replanner = _replanner([shot])
    replanner.saved(0)
    replanner.step()
    server = WatchServer(hub, 0)
    server.start()
    yield server, replanner
    server.stop()


def _get(server, path: str, host: str | None = None):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    conn.putrequest("GET", path, skip_host=host is not None, skip_accept_encoding=True)
    if host is not None:
        conn.putheader("Host", host)
    conn.endheaders()
    resp = conn.getresponse()
    body = resp.read()
    conn.close()
    return resp.status, resp.getheader("Content-Type"), body


def test_the_server_is_bound_to_loopback_and_serves_the_page_and_its_script(served):
    server, _ = served
    assert server.httpd.server_address[0] == "127.0.0.1"
    status, kind, body = _get(server, "/")
    assert status == 200 and kind.startswith("text/html") and b"/watch.js" in body
    status, kind, body = _get(server, "/watch.js")
    assert status == 200 and kind.startswith("text/javascript") and b"EventSource" in body


def test_camera_frames_are_pngs_of_the_plan(served):
    from PIL import Image

    server, _ = served
    status, kind, body = _get(server, "/frame?shot=0&t=12.5&v=1")
    assert status == 200 and kind == "image/png"
    image = Image.open(io.BytesIO(body))
    pixels = np.asarray(image).reshape(-1, 3)
    assert image.size == (640, 360) and len(np.unique(pixels, axis=0)) > 20  # a scene, not one colour
    asked = _get(server, "/keyframe?shot=0&k=3&view=asked")
    delivered = _get(server, "/keyframe?shot=0&k=3&view=delivered")
    assert asked[0] == delivered[0] == 200 and Image.open(io.BytesIO(asked[2])).size == (320, 180)
    for bad in ("/frame?shot=1&t=0", "/frame?shot=0", "/frame?shot=0&t=nan", "/frame?shot=x&t=1",
                "/keyframe?shot=0&k=9&view=asked", "/keyframe?shot=0&k=0&view=elsewhere", "/frame?%zz"):
        assert _get(server, bad)[0] == 400, bad


@pytest.mark.parametrize("path", [
    "/../../../../etc/passwd", "/etc/passwd", "//etc/passwd", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
    "/%2E%2E%2F%2E%2E%2Fetc%2Fpasswd", "/..%2f..%2fsecret.txt", "/secret.txt", "/r.yaml", "/static/index.html",
    "/index.html", "/watch.js/../../secret.txt", "/watch.js%2F..%2F..%2Fsecret.txt", "/server.py",
    "/wyfiwyg_cli/watch/server.py", "/frame/../../secret.txt", "/events/../secret.txt", "/%00",
    "http://127.0.0.1/../../etc/passwd", "/.%2e/.%2e/secret.txt", "/%252e%252e/secret.txt",
])
def test_nothing_else_is_served_from_disk(served, path, shot):
    server, _ = served
    probes = [path] + ([path.replace("/secret.txt", str(shot.parent / "secret.txt"))] if "secret" in path else [])
    for probe in probes:
        status, _, body = _get(server, probe)
        assert status in (400, 403, 404), (probe, status)
        assert b"SECRET" not in body and b"root:" not in body and b"keyframes" not in body and b"import" not in body


def test_a_request_for_another_host_name_is_refused(served):
    server, _ = served
    assert _get(server, "/", host="evil.example:80")[0] == 403
    assert _get(server, "/", host=f"localhost:{server.port}")[0] == 200


def test_the_event_stream_sends_each_section_then_each_change(served, shot):
    server, replanner = served
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    conn.request("GET", "/events")
    resp = conn.getresponse()
    assert resp.status == 200 and resp.getheader("Content-Type") == "text/event-stream"

    def event():
        while True:
            line = resp.fp.readline().decode()
            if line.startswith("data: "):
                resp.fp.readline()  # the blank line that ends the event
                return json.loads(line[6:])

    first = event()
    assert first["version"] == 1 and first["plan"]["name"] == "church reveal"
    shot.write_text(BROKEN)
    replanner.saved(0)
    replanner.step()
    second = event()
    assert second["version"] == 2 and second["status"] == "error" and second["plan"]["name"] == "church reveal"
    conn.close()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.text(alphabet="./%2eEfFcsrt?&=-_~:\\0aAyml", max_size=40))
def test_no_address_reaches_a_file(served, tail):
    from urllib.parse import urlsplit

    server, _ = served
    path = "/" + tail
    assume(urlsplit("/" + path.lstrip("/")).path != "/events")  # the stream (never ending), `//events` too
    status, kind, body = _get(server, path)
    if status == 200:  # the page (`//` is `/` to http.server), its script, a frame: nothing else
        assert body in (_get(server, "/")[2], _get(server, "/watch.js")[2]) or kind == "image/png", path
    assert b"SECRET" not in body and b"keyframes:" not in body


@pytest.mark.timeout(30)
def test_a_server_stopped_before_it_started_does_not_wait_for_it(shot):
    from wyfiwyg_cli.watch.server import WatchServer

    hub, _ = _replanner([shot])
    WatchServer(hub, 0).stop()  # Ctrl-C while the first plans run, before the server started
    assert hub.closed
