"""`wyfiwyg preview` end to end: files written and listed, overlays, video, error exits."""

from __future__ import annotations

import json

import pytest
from PIL import Image
from typer.testing import CliRunner

from wyfiwyg_cli.cli import app

SHOT = """\
version: 1
name: {name}
{origin}
keyframes:
  - {{position: [0, -30, 5], heading: 0, pitch: 0}}
  - {{position: [10, -10, 15], look_at: [0, 20, 10], time: {t}}}
scene:
  - {{name: tower, box: {{center: [0, 20, 10], size: [8, 8, 20]}}}}
"""
ORIGIN = "origin: {lat: 46.5, lon: 7.9, alt: 600}"


def write_shot(path, name="hop", t=6, origin=ORIGIN):
    path.write_text(SHOT.format(name=name, origin=origin, t=t))
    return path


def run(*args):
    return CliRunner().invoke(app, ["preview", *map(str, args)])


@pytest.fixture(scope="module")
def hop(tmp_path_factory):
    return write_shot(tmp_path_factory.mktemp("shots") / "hop.yaml")


def test_preview_writes_and_lists_sheet_contact_sheet_and_tour(hop, tmp_path):
    r = run(hop, "--out-dir", tmp_path, "--dpi", "40", "--json")
    assert r.exit_code == 0, r.stderr
    files = json.loads(r.stdout)["files"]
    kinds = {f["kind"]: f["path"] for f in files}
    assert kinds == {"sheet": str(tmp_path / "hop.sheet.png"), "contact": str(tmp_path / "hop.contact.png"),
                     "kml": str(tmp_path / "hop.tour.kml")}
    for path in kinds.values():
        assert f"wrote {path}" in r.stderr
    with Image.open(kinds["sheet"]) as img:
        assert img.size == (720, 500)
    kml = (tmp_path / "hop.tour.kml").read_text()
    assert "<gx:Tour>" in kml and "<gx:FlyTo>" in kml and "<LineString>" in kml


def test_several_inputs_overlay_on_one_sheet(hop, tmp_path):
    plan = tmp_path / "hop.plan.json"
    planned = CliRunner().invoke(app, ["plan", str(hop), "-o", str(plan)])
    assert planned.exit_code == 0, planned.stderr
    slow = write_shot(tmp_path / "slow.yaml", name="slow hop", t=10, origin="")
    r = run(plan, slow, "--out-dir", tmp_path / "out", "--dpi", "30", "--json")
    assert r.exit_code == 0, r.stderr
    files = json.loads(r.stdout)["files"]
    sheets = [f["path"] for f in files if f["kind"] == "sheet"]
    assert sheets == [str(tmp_path / "out" / "hop+slow.sheet.png")]
    assert [f["input"] for f in files if f["kind"] == "contact"] == [str(plan), str(slow)]
    # The shot without an origin gets no tour, and says why.
    assert [f["input"] for f in files if f["kind"] == "kml"] == [str(plan)]
    assert "no origin" in r.stderr


def test_video_is_written_with_its_frames(hop, tmp_path):
    import imageio_ffmpeg

    r = run(hop, "--out-dir", tmp_path, "--dpi", "30", "--video", "--fps", "5", "--width", "80", "--json")
    assert r.exit_code == 0, r.stderr
    videos = [f["path"] for f in json.loads(r.stdout)["files"] if f["kind"] == "video"]
    assert videos == [str(tmp_path / "hop.mp4")]
    frames = imageio_ffmpeg.read_frames(videos[0])
    meta = next(frames)
    assert tuple(meta["size"]) == (80, 44)  # 16:9 default camera: 45 rounded to an even height
    assert sum(1 for _ in frames) >= 6 * 5  # the planned shot lasts at least 6 s


@pytest.mark.parametrize(("args", "message"), [
    (["missing.yaml"], "missing.yaml: no such file"),
    (["{hop}", "--format", "jpg"], "--format: expected one of png, svg, pdf, found 'jpg'"),
    (["{hop}", "--video-format", "avi"], "--video-format: expected one of mp4, gif"),
    (["{hop}", "{other}"], "would both be previewed as"),
])
def test_bad_input_is_exit_2_with_nothing_written(hop, tmp_path, args, message):
    other = tmp_path / "sub" / "hop.yaml"
    other.parent.mkdir()
    write_shot(other)
    out = tmp_path / "out"
    r = run(*[a.format(hop=hop, other=other) for a in args], "--out-dir", out)
    assert r.exit_code == 2
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()
