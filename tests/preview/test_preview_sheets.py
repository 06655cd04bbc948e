"""Shot sheet and keyframe contact sheet: what is drawn, image sizes, determinism."""

from __future__ import annotations

import io
import math
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from tests.conftest import ROOT
from tests.preview.test_preview_fixtures import CHURCH, make_result
from wyfiwyg_cli.optimiser.metrics import force_use as summary_force_use
from wyfiwyg_cli.preview import contact, plots, series
from wyfiwyg_cli.preview.camera import TARGET


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return make_result(tmp_path_factory.mktemp("shot"))


@pytest.fixture(scope="module")
def sheet(result):
    return plots.shot_sheet([result], dpi=50)


def png_of(fig) -> Image.Image:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi)
    return Image.open(io.BytesIO(buf.getvalue())).convert("RGB")


def test_look_at_keyframe_view_has_the_target_at_the_centre_pixel(result):
    k = result.shot.keyframes[1]
    assert k.look_at is not None
    frames = contact.render_keyframes(result, width=301)
    asked, delivered = frames[1]
    h, w = asked.shape[:2]
    assert tuple(asked[h // 2, w // 2]) == TARGET
    # The synthetic flight reaches k2 within millimetres: the delivered frame is centred too.
    assert tuple(delivered[h // 2, w // 2]) == TARGET
    # The target is a marker, not a smear: the corners show the scene.
    assert tuple(asked[0, 0]) != TARGET and tuple(asked[-1, -1]) != TARGET


def test_delivered_frame_shows_a_missed_keyframe(tmp_path):
    r = make_result(tmp_path)
    # Turn the flown camera 10 degrees right of what k2 asked for.
    r.trajectory.body_heading_rad = r.trajectory.body_heading_rad + math.radians(10)
    asked, delivered = contact.render_keyframes(r, width=301)[1]
    h, w = asked.shape[:2]
    assert tuple(delivered[h // 2, w // 2]) != TARGET
    cols = np.flatnonzero(np.all(delivered[h // 2] == TARGET, axis=1))
    assert cols.size and cols.mean() < w / 2  # the camera turned right, so the target moved left


def test_shot_sheet_png_has_the_stated_size_and_content(sheet, tmp_path):
    fig = sheet
    path = plots.save_figure(fig, tmp_path / "s.png", "png")
    img = Image.open(path)
    assert img.size == (round(plots.SHEET_SIZE_IN[0] * 50), round(plots.SHEET_SIZE_IN[1] * 50))
    px = np.asarray(img.convert("RGB")).reshape(-1, 3)
    assert (px.min(axis=1) < 200).mean() > 0.03  # not a blank page
    titles = [a.get_title() for a in fig.axes]
    for word in ("map", "altitude", "progress", "speed", "acceleration", "jerk", "heading", "gimbal yaw",
                 "pitch", "input use"):
        assert any(word in t for t in titles), word
    labels = " ".join(a.get_ylabel() + a.get_xlabel() for a in fig.axes)
    for unit in ("[m]", "[m/s]", "[m/s²]", "[m/s³]", "[deg", "[s]"):
        assert unit in labels


def test_map_draws_the_path_the_fence_and_the_scene(result, sheet):
    ax_map = sheet.axes[0]
    legend = [t.get_text() for t in ax_map.get_legend().get_texts()]
    assert "fence" in legend and any(t.startswith("max distance 150") for t in legend)
    texts = [t.get_text() for t in ax_map.texts]
    assert any(t.startswith("dome") for t in texts) and "statue" in texts
    keyframes = [t for t in texts if t.startswith(("k1", "k2", "k3"))]
    assert keyframes == ["k1 (0.0 s)", "k2 (6.0 s)", "k3 (14.0 s)"]
    path = ax_map.lines[0].get_xydata()
    assert np.allclose(path, result.trajectory.position[:, :2])


def test_several_plans_overlay_on_one_sheet(tmp_path):
    a = make_result(tmp_path, CHURCH, "a.yaml")
    b = make_result(tmp_path, CHURCH.replace("time: 14", "time: 20"), "b.yaml")
    fig = plots.shot_sheet([a, b], dpi=40)
    ax_map, ax_alt = fig.axes[0], fig.axes[1]
    profiles = [line for line in ax_alt.lines
                if not line.get_label().startswith("_") and line.get_color() != plots.LIMIT["color"]]
    assert len(ax_map.lines) == 2 and len(profiles) == 2
    assert profiles[0].get_color() != profiles[1].get_color()
    legend = " ".join(t.get_text() for t in ax_alt.get_legend().get_texts())
    assert "a.yaml" in legend and "b.yaml" in legend and "20.0 s" in legend
    assert len([t for t in fig.texts if "church reveal" in t.get_text()]) == 2  # one summary line per plan


def test_shot_sheet_is_deterministic(result, tmp_path):
    one = plots.save_figure(plots.shot_sheet([result], dpi=50), tmp_path / "1.png", "png").read_bytes()
    two = plots.save_figure(plots.shot_sheet([result], dpi=50), tmp_path / "2.png", "png").read_bytes()
    assert one == two


@pytest.mark.parametrize("fmt", ["svg", "pdf"])
def test_vector_figures_are_deterministic(result, tmp_path, fmt):
    def once(name):
        fig = contact.contact_sheet(result, width=64, dpi=30)
        return plots.save_figure(fig, tmp_path / f"{name}.{fmt}", fmt).read_bytes()

    one, two = once("1"), once("2")
    assert one == two and len(one) > 1000


def test_contact_sheet_pairs_every_keyframe(result):
    fig = contact.contact_sheet(result, width=160, dpi=50)
    img = png_of(fig)
    w, h = fig.get_size_inches() * 50
    assert img.size == (round(w), round(h))
    shown = [a for a in fig.axes if a.images]
    assert len(shown) == 2 * len(result.shot.keyframes)
    titles = [a.get_title() for a in shown]
    assert titles[0].startswith("k1 asked") and titles[1].startswith("delivered at t = 0.00 s")
    assert np.asarray(img).std() > 20


def test_force_use_curves_agree_with_the_summary(result):
    use = series.force_use(result.trajectory, result.shot.vehicle)
    forces = np.max(np.column_stack([use.horizontal_force, use.thrust, use.yaw_torque]), axis=1)
    assert np.allclose(forces, summary_force_use(result.trajectory, result.shot.vehicle))


def test_progress_curves_run_from_zero_to_one(result):
    traj = result.trajectory
    path, turn = series.path_progress(traj), series.turn_progress(traj)
    for curve in (path, turn):
        assert curve[0] == 0 and math.isclose(curve[-1], 1.0) and np.all(np.diff(curve) >= -1e-12)
    i2 = np.searchsorted(traj.t, 6.0)
    lengths = np.linalg.norm(np.diff(traj.position, axis=0), axis=1)
    assert math.isclose(path[i2], lengths[:i2].sum() / lengths.sum(), rel_tol=1e-9)


def test_sheets_never_touch_pyplot_state(tmp_path):
    code = (
        "import sys, pathlib\n"
        "from tests.preview.test_preview_fixtures import make_result\n"
        "from wyfiwyg_cli.preview import contact, plots\n"
        f"r = make_result(pathlib.Path({str(tmp_path)!r}))\n"
        "plots.shot_sheet([r], dpi=20); contact.contact_sheet(r, width=32, dpi=20)\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
