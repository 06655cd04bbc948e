"""Keep-out geometry (wyfiwyg_cli/scene.py): signed distances, nearest points and supporting planes of
boxes (turned) and cylinders, the closest approach of straight legs, and footprint outlines, checked
against brute force over points of the objects themselves."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wyfiwyg_cli.shotfile import scene
from wyfiwyg_cli.shotfile.types import SceneObject


def box(center, size, heading_deg=0.0, clearance=2.0):
    return SceneObject("box", "box", np.array(center, float), np.array(size, float),
                       heading_rad=math.radians(heading_deg), clearance=clearance, keep_out=True)


def cylinder(center, radius, height, clearance=2.0):
    return SceneObject("cylinder", "cylinder", np.array(center, float), np.array([2 * radius, 2 * radius, height]),
                       radius=radius, clearance=clearance, keep_out=True)


def solid_points(obj: SceneObject, n: int = 24) -> np.ndarray:
    """Points filling the object, its surface included (for brute-force distances)."""
    g = np.linspace(-0.5, 0.5, n)
    cube = np.stack(np.meshgrid(g, g, g), -1).reshape(-1, 3)
    if obj.kind == "box":
        local = cube * obj.size
        return np.column_stack([local[:, :2] @ scene._axes(obj) + obj.center[:2], local[:, 2] + obj.center[2]])
    theta = np.linspace(0, 2 * np.pi, 4 * n, endpoint=False)
    rings = np.concatenate([np.column_stack([r * np.cos(theta), r * np.sin(theta)])
                            for r in np.linspace(0, obj.radius, n)])
    z = np.linspace(-obj.size[2] / 2, obj.size[2] / 2, n)
    return np.column_stack([np.tile(rings, (n, 1)), np.repeat(z, len(rings))]) + obj.center


objects = st.one_of(
    st.builds(box, st.tuples(*[st.floats(-5, 5)] * 3), st.tuples(*[st.floats(0.5, 8)] * 3), st.floats(-180, 180)),
    st.builds(cylinder, st.tuples(*[st.floats(-5, 5)] * 3), st.floats(0.3, 5), st.floats(0.5, 10)),
)


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(objects, st.integers(0, 2**31))
def test_nearest_point_normal_and_distance_agree_with_brute_force(obj, seed):
    p = np.random.default_rng(seed).uniform(-15, 15, (60, 3))
    near = scene.nearest(p, [obj])
    d, q, n = near.distance[:, 0], near.point[:, 0], near.normal[:, 0]
    assert np.allclose(np.linalg.norm(n, axis=1), 1)
    # The nearest point is on the surface, at |d| along the normal from p (inwards when inside).
    assert np.allclose(q + d[:, None] * n, p)
    assert np.allclose(scene.signed_distance(q, [obj], grown=False)[:, 0], 0, atol=1e-9)
    # The plane through it is a supporting plane: the whole object on its inner side.
    solid = solid_points(obj)
    assert np.all(np.einsum("mi,ki->mk", n, solid) - np.einsum("mi,mi->m", n, q)[:, None] <= 1e-9)
    outside = d > 0
    brute = np.linalg.norm(p[outside, None] - solid[None], axis=2).min(axis=1)
    assert np.all(brute >= d[outside] - 1e-9)
    assert np.all(brute <= d[outside] + 0.6 * max(obj.size) / 23 * math.sqrt(3))  # the brute grid's spacing


def test_grown_distance_is_the_clearance_less():
    objs = [box([0, 0, 5], [4, 2, 10], 30, clearance=2), cylinder([10, 0, 5], 1, 10, clearance=0.5)]
    p = np.array([[0, 10, 5], [10, 5, 5], [10, 0, 20]])
    assert np.allclose(scene.signed_distance(p, objs) + [2, 0.5], scene.signed_distance(p, objs, grown=False))
    assert np.allclose(scene.signed_distance(p, objs, grown=False)[1:, 1], [4, 10])
    # Inside: minus the depth to the nearest face (the cylinder's axis is 1 m from its side).
    assert scene.signed_distance([[10, 0, 5]], objs, grown=False)[0, 1] == -1


@settings(max_examples=30, deadline=None)
@given(st.lists(objects, min_size=1, max_size=3), st.integers(0, 2**31))
def test_leg_closest_approach_is_the_minimum_along_the_leg(objs, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-15, 15, (20, 3)), rng.uniform(-15, 15, (20, 3))
    d, s = scene.segment_distance(a, b, objs)
    t = np.linspace(0, 1, 2001)
    dense = scene.signed_distance(a[:, None] + t[None, :, None] * (b - a)[:, None], objs)
    assert np.all(dense.min(axis=1) >= d - 1e-9)  # nothing along the leg comes closer
    step = np.linalg.norm(b - a, axis=1)[:, None] / 2000
    assert np.all(dense.min(axis=1) <= d + step)  # and the leg comes that close
    at = a[:, None] + s[..., None] * (b - a)[:, None]
    for j in range(len(objs)):
        assert np.allclose(scene.signed_distance(at[:, j], objs)[:, j], d[:, j])


def test_closest_approach_names_the_object_and_where():
    objs = [box([0, 0, 5], [4, 4, 10]), cylinder([20, 0, 5], 2, 10, clearance=5)]
    path = np.array([[-10, 5, 5], [10, 5, 5], [30, 5, 5]])  # 3 m from both
    near = scene.closest_approach(path, objs)
    assert near.object is objs[1] and near.index == 1  # its clearance is the larger
    assert math.isclose(near.distance, 3) and math.isclose(near.margin, -2)
    # (a smooth minimum is found to about the square root of the precision of the distances)
    assert np.allclose(near.point, [20, 5, 5], atol=1e-6) and math.isclose(near.fraction, 0.5, abs_tol=1e-7)
    at_points = scene.closest_approach(path, objs, legs=False)  # the points alone: (10, 5, 5) is nearest
    assert at_points.object is objs[1] and at_points.index == 1
    assert math.isclose(at_points.distance, math.hypot(10, 5) - 2)
    assert scene.closest_approach(path, []) is None


def test_keep_out_objects_of_a_version_2_shot(tmp_path):
    from wyfiwyg_cli.shotfile.load import load_shot

    text = ("version: 2\nlimits: {clearance: 3}\nkeyframes:\n  - {position: [0, -30, 10], heading: 0}\n"
            "  - {position: [0, 30, 10], heading: 0}\nscene:\n"
            "  - {name: mast, cylinder: {center: [10, 0, 10], radius: 1, height: 20}, clearance: 1}\n"
            "  - {name: shed, box: {center: [-10, 0, 2], size: [4, 4, 4], heading: 45}}\n"
            "  - {name: sign, box: {center: [-10, 10, 2], size: [4, 4, 4]}, keep_out: false}\n"
            "  - {point: [0, 0, 0]}\n  - {ground: {size: 100}}\n")
    shot = load_shot("s.yaml", text)
    kept = scene.keep_out(shot.scene)
    assert [o.name for o in kept] == ["mast", "shed"]
    assert scene.clearances(kept).tolist() == [1, 3]
    version_1 = "version: 1\n" + text.split("\n", 2)[2].split("scene:")[0] + \
        "scene:\n  - {box: {center: [-10, 0, 2], size: [4, 4, 4]}}\n"
    assert not scene.keep_out(load_shot("s.yaml", version_1).scene)  # version 1: previews only


@given(objects, st.floats(0, 5))
def test_outline_holds_the_grown_footprint(obj, grow):
    poly = scene.outline(obj, grow)
    # Counter-clockwise and convex: every edge turns left.
    e = np.roll(poly, -1, axis=0) - poly
    assert np.all(e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0] > -1e-9)
    # Every point of the grown footprint (the surface at mid-height, pushed out by grow) is inside it.
    rim = scene.nearest(obj.center + 50 * np.column_stack([np.cos(t := np.linspace(0, 6.28, 90)), np.sin(t),
                                                           np.zeros(90)]), [obj])
    grown = rim.point[:, 0, :2] + grow * rim.normal[:, 0, :2]
    normal = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1)[:, None]
    assert np.all(np.einsum("ki,mi->mk", normal, grown) <= np.einsum("ki,ki->k", normal, poly) + 1e-9)
    lo, hi = scene.vertical_range(obj, grow)
    assert math.isclose(hi - lo, obj.size[2] + 2 * grow)


def test_box_corners_turn_with_the_heading():
    corners = scene.box_corners(box([0, 0, 5], [4, 2, 10], 90))  # x axis now points south
    assert np.allclose(corners[0], [-1, 2, 0]) and np.allclose(corners[7], [1, -2, 10])
    assert np.allclose(scene.box_corners(box([0, 0, 5], [4, 2, 10]), grow=1)[7], [3, 2, 11])
