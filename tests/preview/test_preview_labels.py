"""What the shot sheet writes and where: map labels clear of each other and of the colour bar, every
limit line in a legend once, legends off the curves, one heading convention in every picture."""

from __future__ import annotations

import re
from itertools import combinations

import numpy as np
import pytest

from tests.conftest import ROOT
from tests.preview.test_preview_fixtures import CHURCH, make_result
from wyfiwyg_cli.preview import contact, plots, series

SHOTS = ROOT / "shots"
DPI = 40

# Keyframes named and placed to collide: two on one spot, one on a long-named wall, one at the map's
# east edge beside the colour bar, a scene point under a keyframe.
CROWDED = """\
version: 1
name: crowded
origin: {lat: 41.9022, lon: 12.4539, alt: 30}
limits: {max_altitude: 80}
keyframes:
  - {name: south, position: [0, -40, 20], heading: 0, time: 0}
  - {name: rising up, position: [1, -39, 22], heading: 10, time: 3}
  - {name: at the east edge, position: [40, 0, 25], heading: -90, time: 9}
  - {name: at the east edge again, position: [40, 1, 25], heading: -100, time: 12}
  - {name: back south, position: [0, -40, 20], heading: 200, time: 22}
scene:
  - {name: a wall with a long name, box: {center: [0, -40, 5], size: [30, 1, 10]}}
  - {name: post, point: [1, -40, 2]}
"""


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("shots")
    out = {name: make_result(tmp, (SHOTS / f"{name}.yaml").read_text(), f"{name}.yaml")
           for name in ("reveal", "orbit", "valley")}
    out["crowded"] = make_result(tmp, CROWDED, "crowded.yaml")
    return out


@pytest.fixture(scope="module")
def sheets(results):
    figs = {name: plots.shot_sheet([r], dpi=DPI) for name, r in results.items()}
    for fig in figs.values():
        fig.draw_without_rendering()  # measured as drawn, not as placed
    return figs


def colour_bar(ax_map):
    return next(c.colorbar.ax for c in ax_map.collections if getattr(c, "colorbar", None) is not None)


@pytest.mark.parametrize("name", ["reveal", "orbit", "valley", "crowded"])
def test_map_labels_overlap_nothing_and_stay_on_the_map(sheets, results, name):
    fig = sheets[name]
    ax_map = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    boxes = {t.get_text(): t.get_window_extent(renderer) for t in ax_map.texts}
    keyframes = [f"{k.name} ({k.time:.1f} s)" for k in results[name].shot.keyframes]
    assert set(keyframes) <= {text.split(", missed by")[0] for text in boxes}  # (a missed one says so)
    for (a, box_a), (b, box_b) in combinations(boxes.items(), 2):
        assert not box_a.overlaps(box_b), (a, b)
    bar = colour_bar(ax_map).get_window_extent(renderer)
    area = ax_map.get_window_extent(renderer)
    for text, box in boxes.items():
        assert not box.overlaps(bar), text
        assert area.contains(box.x0, box.y0) and area.contains(box.x1, box.y1), text


def test_labels_move_off_the_keyframe_markers(sheets, results):
    ax_map = sheets["crowded"].axes[0]
    renderer = sheets["crowded"].canvas.get_renderer()
    points = ax_map.transData.transform([k.position[:2] for k in results["crowded"].shot.keyframes])
    for t in ax_map.texts:
        box = t.get_window_extent(renderer)
        assert not any(box.contains(x, y) for x, y in points), t.get_text()


@pytest.mark.parametrize("name", ["reveal", "valley", "crowded"])
def test_keyframe_names_over_the_progress_panel_overlap_nothing(sheets, results, name):
    fig = sheets[name]
    ax = next(a for a in fig.axes if a.get_title().startswith("progress"))
    renderer = fig.canvas.get_renderer()
    names = {t.get_text(): t.get_window_extent(renderer) for t in ax.texts}
    assert list(names) == [k.name for k in results[name].shot.keyframes]
    title = ax.title.get_window_extent(renderer)
    for (a, box_a), (b, box_b) in combinations(names.items(), 2):
        assert not box_a.overlaps(box_b), (a, b)
    for text, box in names.items():
        assert not box.overlaps(title) and box.y0 >= ax.get_window_extent(renderer).y1, text


def limit_lines(ax):
    return [line for line in ax.lines if line.get_color() == plots.LIMIT["color"]]


@pytest.fixture(scope="module")
def overlay(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("overlay")
    a = make_result(tmp, CHURCH, "a.yaml")
    b = make_result(tmp, CHURCH.replace("time: 14", "time: 20"), "b.yaml")
    lower = make_result(tmp, CHURCH.replace("max_altitude: 80", "max_altitude: 60"), "c.yaml")
    return plots.shot_sheet([a], dpi=DPI), plots.shot_sheet([a, b], dpi=DPI), plots.shot_sheet([a, lower], dpi=DPI)


def test_every_limit_line_has_one_legend_entry(overlay):
    for fig in overlay:
        drawn = [ax for ax in fig.axes if limit_lines(ax)]
        assert len(drawn) == 6  # altitude, speed, acceleration, gimbal yaw, pitch, input use
        for ax in drawn:
            legend = [t.get_text() for t in ax.get_legend().get_texts()]
            assert len(legend) == len(set(legend)), legend
            for line in limit_lines(ax):
                assert line.get_linestyle() in ("--", "-.")
                assert not line.get_label().startswith("_") and line.get_label() in legend


def test_limits_are_drawn_once_not_once_per_plan(overlay):
    one, same_vehicle, lower = overlay
    count = [[len(limit_lines(ax)) for ax in fig.axes] for fig in overlay]
    assert count[1] == count[0]
    altitude = [t.get_text() for t in lower.axes[1].get_legend().get_texts()]
    assert {"max altitude 80 m", "max altitude 60 m"} <= set(altitude)
    speed = {t.get_text() for t in one.axes[3].get_legend().get_texts()}
    assert speed == {"max horizontal 12 m/s", "max climb 5 m/s", "max descent 3 m/s"}


def covered(ax, legend_box) -> int:
    """Data vertices (curves, not limit or keyframe lines) of `ax` under its legend."""
    paths = [line.get_transform().transform_path(line.get_path()) for line in ax.lines
             if line.get_color() != plots.LIMIT["color"] and len(line.get_xydata()) > 2]
    paths += [p.get_transform().transform_path(p.get_path()) for p in ax.patches]
    xy = np.concatenate([p.vertices for p in paths])
    inside = (xy >= legend_box.p0) & (xy <= legend_box.p1)
    return int(np.count_nonzero(inside.all(axis=1)))


@pytest.mark.parametrize("name", ["orbit", "valley"])
def test_input_use_legend_covers_no_curve(sheets, name):
    fig = sheets[name]
    ax = next(a for a in fig.axes if a.get_title().startswith("input use"))
    assert covered(ax, ax.get_legend().get_window_extent(fig.canvas.get_renderer())) == 0


@pytest.mark.parametrize(("deg", "text"), [(-30, "-30"), (330, "-30"), (180, "180"), (-180, "180"),
                                           (540, "180"), (179.6, "180"), (-179.6, "180"), (-0.2, "0"),
                                           (-360, "0"), (200, "-160"), (90.4, "90")])
def test_headings_are_written_in_one_convention(deg, text):
    assert series.compass_text(deg) == text


@pytest.mark.parametrize("name", ["reveal", "orbit", "valley"])
def test_sheet_and_contact_sheet_write_the_same_headings(sheets, results, name):
    ax = next(a for a in sheets[name].axes if a.get_ylabel().startswith("heading"))
    on_sheet = [ax.yaxis.get_major_formatter()(y) for y in ax.collections[0].get_offsets()[:, 1]]
    fig = contact.contact_sheet(results[name], width=32, dpi=20)
    titles = [a.get_title() for a in fig.axes if a.get_title() and " asked: " in a.get_title()]
    on_contact = [re.search(r"heading (\S+)°", t).group(1) for t in titles]
    assert on_contact == on_sheet
    ticks = [ax.yaxis.get_major_formatter()(y) for y in ax.get_yticks()]
    assert all(-180 < int(t) <= 180 for t in ticks)


def test_title_quotes_each_speed_against_its_own_limit(results):
    r = results["reveal"]
    s = r.summary
    title = plots.sheet_title(r)
    assert "max speed" not in title
    assert (f"horizontal speed {s['max_horizontal_speed_mps']:.1f}/12, climb {s['max_ascent_speed_mps']:.1f}/5, "
            f"descent {s['max_descent_speed_mps']:.1f}/3 m/s") in title
    older = {k: v for k, v in s.items() if not k.startswith(("max_horizontal", "max_ascent", "max_descent",
                                                                "speed_limits"))}
    assert plots.sheet_title(type(r)(shot=r.shot, trajectory=r.trajectory, summary=older)) == title
