"""Pinhole projection and scene rendering: geometry, clipping, depth order."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wyfiwyg_cli.preview.camera import (
    BOX_COLOURS,
    FAR_GROUND,
    NEAR,
    Intrinsics,
    SceneRenderer,
    View,
    camera_axes,
    clip_near,
    horizon_row,
    project,
)
from wyfiwyg_cli.shotfile.types import SceneObject

INTR = Intrinsics.for_camera(math.radians(72), 16 / 9, 320)
angles = st.floats(-math.pi * 4, math.pi * 4, allow_nan=False)
pitches = st.floats(math.radians(-89), math.radians(89))
coords = st.floats(-500, 500, allow_nan=False)


def box(center, size, name="b"):
    return SceneObject("box", name, np.array(center, float), np.array(size, float))


@settings(max_examples=200, deadline=None)
@given(heading=angles, pitch=pitches, e=coords, n=coords, u=st.floats(0, 200), dist=st.floats(0.5, 1000))
def test_a_point_on_the_axis_projects_to_the_image_centre(heading, pitch, e, n, u, dist):
    view = View(np.array([e, n, u]), heading, pitch)
    forward = camera_axes(heading, pitch)[2]
    px, depth = project(view.position + dist * forward, view, INTR)
    assert np.allclose(px, [INTR.width / 2, INTR.height / 2], atol=1e-6)
    assert math.isclose(depth, dist, rel_tol=1e-9)


def test_image_axes_follow_the_conventions():
    # Looking north, level: east is to the right (x grows), up is up (y shrinks).
    view = View(np.zeros(3), 0.0, 0.0)
    (x_east, y_east), _ = project(np.array([1.0, 10.0, 0.0]), view, INTR)
    (x_up, y_up), _ = project(np.array([0.0, 10.0, 1.0]), view, INTR)
    assert x_east > INTR.width / 2 and math.isclose(y_east, INTR.height / 2)
    assert y_up < INTR.height / 2 and math.isclose(x_up, INTR.width / 2)
    # Half the horizontal field of view off the axis lands on the image's right edge.
    edge = np.array([math.tan(INTR.hfov / 2), 1.0, 0.0]) * 50
    assert math.isclose(project(edge, view, INTR)[0][0], INTR.width, rel_tol=1e-9)
    # Heading 90 (east): a point due east is on the axis, one to the south is to the right.
    east = View(np.zeros(3), math.pi / 2, 0.0)
    assert np.allclose(project(np.array([10.0, 0, 0]), east, INTR)[0], [INTR.width / 2, INTR.height / 2])
    assert project(np.array([10.0, -1.0, 0]), east, INTR)[0][0] > INTR.width / 2


def test_points_behind_the_camera_have_no_pixel():
    px, depth = project(np.array([[0.0, -5.0, 0.0]]), View(np.zeros(3), 0.0, 0.0), INTR)
    assert depth[0] < 0 and np.isnan(px).all()


@given(pitch=pitches, heading=angles, far=st.floats(1e4, 1e6))
def test_horizon_row_is_where_far_level_points_project(pitch, heading, far):
    view = View(np.array([0.0, 0.0, 0.0]), heading, pitch)
    level = far * np.array([math.sin(heading), math.cos(heading), 0.0])
    (_, y), depth = project(level, view, INTR)
    if depth > 0 and abs(pitch) < math.radians(80):
        assert math.isclose(y, horizon_row(view, INTR), abs_tol=1e-6 * INTR.height)


@given(st.lists(st.tuples(*[st.floats(-50, 50)] * 3), min_size=3, max_size=8))
def test_near_clipping_keeps_only_what_is_in_front(points):
    poly = np.array(points)
    clipped = clip_near(poly)
    assert np.all(clipped[:, 2] >= NEAR - 1e-9)
    if np.all(poly[:, 2] >= NEAR):
        assert np.array_equal(clipped, poly)
    if np.all(poly[:, 2] < NEAR):
        assert len(clipped) == 0


def renderer(scene):
    return SceneRenderer(scene, INTR, ground_size=200, supersample=1)


def test_render_has_the_stated_size_and_is_not_blank():
    img = renderer([box([0, 40, 10], [10, 10, 20])]).render(View(np.array([0, -20, 10.0]), 0.0, 0.0))
    assert img.shape == (INTR.height, INTR.width, 3) and img.dtype == np.uint8
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 4


def test_a_box_behind_the_camera_is_not_drawn():
    view = View(np.array([0, 0, 10.0]), 0.0, math.radians(-10))
    empty = renderer([]).render(view)
    behind = renderer([box([0, -30, 10], [10, 10, 20])]).render(view)
    in_front = renderer([box([0, 30, 10], [10, 10, 20])]).render(view)
    assert np.array_equal(behind, empty)
    assert not np.array_equal(in_front, empty)


def test_a_box_through_the_near_plane_is_clipped_not_dropped():
    # The camera stands just south of a wall that reaches far behind it on both sides.
    view = View(np.array([0, 0, 10.0]), math.radians(45), 0.0)
    img = renderer([box([0, 20, 10], [400, 10, 40])]).render(view)
    centre = img[INTR.height // 2, INTR.width // 2].astype(float)
    assert np.abs(centre - BOX_COLOURS[0]).max() < 128  # a shade of the box colour, not sky
    assert not np.array_equal(centre, FAR_GROUND)


def test_nearer_box_hides_the_farther_one_whatever_the_scene_order():
    near, far = box([0, 20, 10], [6, 6, 6], "near"), box([0, 60, 10], [40, 10, 40], "far")
    view = View(np.array([0, 0, 10.0]), 0.0, 0.0)
    only_near = SceneRenderer([near], INTR, 200, supersample=1).render(view)
    both = SceneRenderer([far, near], INTR, 200, supersample=1).render(view)
    reversed_order = SceneRenderer([near, far], INTR, 200, supersample=1).render(view)
    c = (INTR.height // 2, INTR.width // 2)
    # Colours come from the scene index, so compare the near box's face with the near-only image shade.
    shade = only_near[c].astype(float) / BOX_COLOURS[0]
    assert np.allclose(both[c], np.clip(BOX_COLOURS[1] * shade, 0, 255), atol=2)
    assert np.array_equal(reversed_order[c], only_near[c])
    # Beside the near box the far one shows.
    side = (INTR.height // 2, INTR.width // 2 + 60)
    assert not np.array_equal(both[side], only_near[side])


def test_horizon_splits_sky_and_ground():
    view = View(np.array([0, 0, 50.0]), 0.0, math.radians(-20))
    img = renderer([]).render(view)
    row = horizon_row(view, INTR)
    assert 0 < row < INTR.height / 2
    sky, ground = img[int(row) - 3, 5].astype(int), img[int(row) + 3, 5].astype(int)
    assert sky[2] > sky[0] + 30  # blue above
    assert np.array_equal(ground, FAR_GROUND)  # beyond the ground grid: the far ground colour


@given(heading=angles)
def test_looking_straight_down_the_heading_is_the_top_of_the_image(heading):
    view = View(np.array([0.0, 0.0, 50.0]), heading, -math.pi / 2)
    ahead = np.array([10 * math.sin(heading), 10 * math.cos(heading), 0.0])
    (x, y), _ = project(ahead, view, INTR)
    assert math.isclose(x, INTR.width / 2, abs_tol=1e-6) and y < INTR.height / 2


def _solid_columns(img) -> np.ndarray:
    """Image columns of the middle row that differ from the empty scene's."""
    empty = renderer([]).render(View(np.array([0, 0, 10.0]), 0.0, 0.0))
    return np.flatnonzero(np.any(img[INTR.height // 2] != empty[INTR.height // 2], axis=1))


def test_a_cylinder_and_a_turned_box_are_drawn_with_their_own_silhouettes():
    view = View(np.array([0, 0, 10.0]), 0.0, 0.0)
    mast = SceneObject("cylinder", "mast", np.array([0, 30, 10.0]), np.array([4, 4, 40.0]), radius=2.0)
    cols = _solid_columns(renderer([mast]).render(view))
    # Radius 2 m at 30 m: its silhouette's edges asin(2 / 30) off the axis, centred.
    expected = 2 * INTR.focal * math.tan(math.asin(2 / 30))
    assert abs(len(cols) - expected) <= 3 and abs(cols.mean() - INTR.width / 2) <= 1.5
    slab = box([0, 30, 10], [10, 1, 40])
    turned = SceneObject("box", "b", slab.center, slab.size, heading_rad=math.radians(90))
    wide, narrow = (len(_solid_columns(renderer([b]).render(view))) for b in (slab, turned))
    assert wide > 4 * narrow > 0  # end-on, a 10 m slab turned a quarter shows its 1 m edge
