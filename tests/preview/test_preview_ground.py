"""The pictures show the ground (issue 22 item 5): the map's relief, the side view with the ground
profile, the clearance band and the keep-out objects passed, heights above ground on every picture,
the terrain in the camera's view; and the sheet's layout fixes of issue 23 item 10."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from tests.conftest import SHOTS_DIR, planned
from tests.preview.test_preview_fixtures import CHURCH, make_result
from wyfiwyg_cli.preview import contact, plots, profile
from wyfiwyg_cli.preview.camera import Intrinsics, SceneRenderer, View
from wyfiwyg_cli.terrain.model import Terrain

DPI = 40


@pytest.fixture(scope="module")
def hillside():
    return planned("hillside")


@pytest.fixture(scope="module")
def hill_sheet(hillside):
    fig = plots.shot_sheet([hillside], dpi=DPI)
    fig.draw_without_rendering()
    return fig


def side_axes(fig):
    return next(a for a in fig.axes if a.get_title().startswith("side view"))


def legend_texts(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_side_view_of_a_shot_over_a_model_is_amsl_over_its_ground(hillside):
    prof = profile.side_view(hillside)
    shot, p = hillside.shot, hillside.trajectory.position
    assert prof.amsl and prof.model == "S36E149.hgt.zip" and prof.clearance == shot.limits.ground_clearance
    assert np.all(np.diff(prof.distance) >= 0)
    assert prof.distance[-1] == pytest.approx(np.sum(np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1)))
    assert np.allclose(prof.ground, shot.terrain.height(p[:, 0], p[:, 1]))
    assert np.allclose(prof.height, p[:, 2] + shot.ground_alt)
    # The keyframes were given above the ground: the side view gives those heights back.
    assert np.allclose(prof.keyframe_above_ground, [15, 30, 40, 35], atol=0.01)
    assert (prof.height - prof.ground).min() >= prof.clearance - 0.1


def test_side_view_without_a_model_stands_on_the_take_off_plane_and_finds_the_objects_passed():
    reveal = planned("reveal")
    prof = profile.side_view(reveal)
    assert not prof.amsl and prof.clearance is None and prof.model is None
    assert np.all(prof.ground == 0)
    assert np.allclose(prof.keyframe_above_ground, [k.position[2] for k in reveal.shot.keyframes])
    (wall,) = [o for o in prof.passed if o.name == "wall"]
    assert (wall.bottom, wall.top) == (0.0, 10.0) and 0 < wall.start < wall.end < prof.distance[-1]
    assert "dome" not in [o.name for o in prof.passed]  # the path holds off the dome


def test_sheet_draws_the_relief_and_the_side_view_with_the_clearance_band(hill_sheet):
    ax_map = hill_sheet.axes[0]
    assert len(ax_map.images) == 1  # the hillshade
    legend = legend_texts(ax_map)
    assert "relief: S36E149.hgt.zip" in legend and any(t.startswith("contours every") for t in legend)
    side = side_axes(hill_sheet)
    legend = legend_texts(side)
    assert "ground under the path (S36E149.hgt.zip)" in legend and "ground clearance 12 m" in legend
    assert side.get_ylabel() == "height AMSL [m]"
    names = sorted(t.get_text() for t in side.texts)
    assert names == sorted(["field: 15 m above ground", "first rise: 30 m above ground",
                            "over the slope: 40 m above ground", "crest view: 35 m above ground"])


def test_altitude_panel_over_a_model_shows_the_height_above_ground_not_the_unlimited_altitudes(hill_sheet):
    ax_alt = hill_sheet.axes[1]
    legend = legend_texts(ax_alt)
    assert "above the ground" in legend and "ground clearance 12 m" in legend and "max above ground 100 m" in legend
    assert not any(t.startswith(("min altitude", "max altitude")) for t in legend)
    assert ax_alt.get_ylim()[1] < 1000  # not stretched to the ±100 km that stands for no limit


def test_side_view_marks_the_objects_passed_and_the_flat_ground(tmp_path):
    fig = plots.shot_sheet([planned("reveal")], dpi=DPI)
    side = side_axes(fig)
    legend = legend_texts(side)
    assert "keep-out objects passed over" in legend
    assert "ground (flat at the take-off point: no terrain model)" in legend
    assert side.get_ylabel() == "height up [m]"
    assert any(t.get_text().startswith("behind wall: 3 m above the take-off ground") for t in side.texts)


def test_contact_sheet_gives_each_keyframe_its_height_above_ground(hillside):
    fig = contact.contact_sheet(hillside, width=96, dpi=DPI)
    titles = " ".join(a.get_title() for a in fig.axes)
    for agl in (15, 30, 40, 35):
        assert f", {agl} m above ground" in titles


# ---- the camera sees the ground
def hill_ahead() -> Terrain:
    """A ridge 200 m high 400 m north of the origin, flat ground at 0 elsewhere."""
    east = np.arange(-1000, 1001, 20.0)
    north = np.arange(-1000, 1001, 20.0)
    ee, nn = np.meshgrid(east, north)
    return Terrain.from_grid(200.0 * np.exp(-(((nn - 400) / 120) ** 2)), 20.0, east[0], north[0])


def test_a_hill_that_fills_the_frame_fills_the_rendered_frame():
    intr = Intrinsics(160, 90, np.radians(70))
    view = View(np.array([0.0, 0.0, 10.0]), 0.0, 0.0)  # looking north, level
    flat = SceneRenderer([], intr, 2000.0, supersample=1).render(view)
    hill = SceneRenderer([], intr, 2000.0, supersample=1, terrain=hill_ahead(), ground_alt=0.0).render(view)
    sky_rows = slice(5, 35)  # above the horizon (row 45)

    def blue(img):
        px = img[sky_rows].reshape(-1, 3).astype(float)
        return float(np.mean(px[:, 2] > px[:, 1] + 10))

    assert blue(flat) > 0.95  # the flat plane leaves the sky above the horizon
    assert blue(hill) < 0.05  # the ridge rises into it
    # and the camera over the ridge's far side looks down on its slope, shaded (not one flat colour)
    over = View(np.array([0.0, 100.0, 260.0]), 0.0, np.radians(-30))
    seen = SceneRenderer([], intr, 2000.0, supersample=1, terrain=hill_ahead(), ground_alt=0.0).render(over)
    assert len(np.unique(seen.reshape(-1, 3), axis=0)) > 8


def test_the_renderer_of_a_plan_over_a_model_draws_that_model_and_its_horizon(hillside):
    from wyfiwyg_cli.preview.ground_mesh import HORIZON_M

    near, far = SceneRenderer.for_plan(hillside, 64).meshes
    terrain = hillside.shot.terrain
    g = terrain.grid_extent
    assert near.vertices[:, 0].min() == pytest.approx(g.east_min)
    assert near.vertices[:, 2].max() == pytest.approx(float(terrain.heights.max()) - hillside.shot.ground_alt, abs=15)
    # The horizon's ring reaches HORIZON_M further, and leaves the near mesh's area to it.
    assert far.vertices[:, 0].min() <= g.east_min - HORIZON_M + 1
    corners = far.vertices[far.quads]
    inside = ((corners[..., 0] >= g.east_min) & (corners[..., 0] <= g.east_max)
              & (corners[..., 1] >= g.north_min) & (corners[..., 1] <= g.north_max)).all(axis=1)
    assert not inside.any() and len(far.quads) < (48 * 48)


def test_a_model_without_files_has_no_horizon():
    renderer = SceneRenderer([], Intrinsics(64, 36, 1.0), 200.0, terrain=hill_ahead(), ground_alt=0.0)
    assert len(renderer.meshes) == 1


# ---- issue 23 item 10: the map's layout
ROAD = """\
version: 2
name: road chase
origin: {lat: 51.5007, lon: -0.1246, alt: 10}
limits: {min_altitude: 2, max_altitude: 50, max_distance: 2000}
keyframes:
  - {name: start, position: [0, 0, 4], heading: 90, pitch: -10, time: 0}
  - {name: bend, position: [100, 0, 4], heading: 90, pitch: -10, time: 14}
  - {name: over trees, position: [140, 15, 12], heading: 70, pitch: -20, time: 20}
  - {name: straight, position: [300, 25, 6], heading: 90, pitch: -8, time: 36}
  - {name: pull up, position: [330, 25, 20], heading: 120, pitch: -25, time: 44}
scene:
  - {name: oak, cylinder: {center: [120, 8, 6], radius: 4, height: 12}}
"""


@pytest.fixture(scope="module")
def road(tmp_path_factory):
    return make_result(tmp_path_factory.mktemp("road"), textwrap.dedent(ROAD), "road.yaml")


def test_a_long_road_gets_a_low_wide_map_not_a_strip_in_a_tall_one(road):
    fig = plots.shot_sheet([road], dpi=DPI)
    square = plots.shot_sheet([planned("reveal")], dpi=DPI)
    low, tall = (f.axes[0].get_position() for f in (fig, square))
    assert low.height < 0.6 * tall.height
    assert side_axes(fig).get_position().height > side_axes(square).get_position().height


def test_a_limit_outside_the_view_leaves_the_legend(road):
    fig = plots.shot_sheet([road], dpi=DPI)
    assert not any(t.startswith("max distance") for t in legend_texts(fig.axes[0]))


def test_map_legend_covers_no_keyframe_nor_the_origin(road):
    for result in (road, planned("reveal")):
        fig = plots.shot_sheet([result], dpi=DPI)
        fig.draw_without_rendering()
        ax = fig.axes[0]
        box = ax.get_legend().get_window_extent(fig.canvas.get_renderer())
        points = ax.transData.transform([[0.0, 0.0]] + [k.position[:2] for k in result.shot.keyframes])
        assert not any(box.contains(x, y) for x, y in points)


def test_reveal_labels_near_the_wall_do_not_pile_onto_each_other():
    fig = plots.shot_sheet([planned("reveal")], dpi=80)
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    boxes = {t.get_text(): t.get_window_extent(renderer) for t in fig.axes[0].texts}
    wall = [name for name in boxes if name.startswith(("rising", "wall", "closest"))]
    assert len(wall) == 3
    for i, a in enumerate(wall):
        for b in wall[i + 1:]:
            assert not boxes[a].overlaps(boxes[b]), (a, b)


def test_an_overlay_names_each_plan_in_its_colour_and_keeps_the_closest_labels_apart(tmp_path):
    a = make_result(tmp_path, CHURCH.replace("{name: statue, point: [0, -20, 2]}",
                                             "{name: wall, box: {center: [0, -50, 4], size: [20, 1, 8]}}")
                    .replace("version: 1", "version: 2"), "a.yaml")
    b = make_result(tmp_path, CHURCH.replace("{name: statue, point: [0, -20, 2]}",
                                             "{name: wall, box: {center: [0, -50, 4], size: [20, 1, 8]}}")
                    .replace("version: 1", "version: 2").replace("time: 14", "time: 20"), "b.yaml")
    fig = plots.shot_sheet([a, b], dpi=DPI)
    fig.draw_without_rendering()
    titles = [t for t in fig.texts if "church reveal" in t.get_text()]
    assert [("a.yaml" in t.get_text(), "b.yaml" in t.get_text()) for t in titles] == [(True, False), (False, True)]
    assert [t.get_color() for t in titles] == list(plots.PLAN_COLOURS[:2])
    renderer = fig.canvas.get_renderer()
    closest = [t for t in fig.axes[0].texts if t.get_text().startswith("closest")]
    assert len(closest) == 2 and {t.get_color() for t in closest} == set(plots.PLAN_COLOURS[:2])
    assert not closest[0].get_window_extent(renderer).overlaps(closest[1].get_window_extent(renderer))
    side = " ".join(legend_texts(side_axes(fig)))
    assert "a.yaml" in side and "b.yaml" in side


def test_hillside_is_bundled_with_its_tile():
    assert (SHOTS_DIR / "terrain" / "S36E149.hgt.zip").exists()
