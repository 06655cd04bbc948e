"""The ground model's queries: bilinear heights between the nodes (within the four around, exact on
planes), the gradient the exact derivative of that patch (against finite differences on the real
tile), coverage, and the area asked for."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.terrain.conftest import CMAC, TILE
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.terrain.load import load_terrain
from wyfiwyg_cli.terrain.model import Extent, Terrain

GRID = Terrain.from_grid(np.random.default_rng(7).uniform(0, 900, (9, 12)), spacing=30.0, east0=-150.0,
                         north0=60.0)
EAST = st.floats(-150.0, -150.0 + 11 * 30.0)
NORTH = st.floats(60.0, 60.0 + 8 * 30.0)


@pytest.fixture(scope="module")
def cmac():
    return load_terrain(TILE, CMAC, Extent(-4000, 4000, -4000, 4000))


@settings(max_examples=300, deadline=None)
@given(EAST, NORTH)
def test_a_height_lies_between_the_four_nodes_around_it(e, n):
    i = min(int((e + 150.0) // 30.0), 10)
    j = min(int((n - 60.0) // 30.0), 7)
    four = GRID.heights[j:j + 2, i:i + 2]
    assert four.min() - 1e-3 <= GRID.height(e, n) <= four.max() + 1e-3


@settings(max_examples=100, deadline=None)
@given(st.floats(-500, 500), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), EAST, NORTH)
def test_a_plane_is_its_own_bilinear_ground(h0, de, dn, e, n):
    plane = h0 + de * GRID.east[None, :] + dn * GRID.north[:, None]
    ground = Terrain.from_grid(plane, 30.0, GRID.east0, GRID.north0)
    assert ground.height(e, n) == pytest.approx(h0 + de * e + dn * n, abs=2e-3)
    assert ground.gradient(e, n) == pytest.approx((de, dn), abs=1e-4)


def test_at_the_nodes_the_heights_are_the_grids():
    e, n = np.meshgrid(GRID.east, GRID.north)
    assert np.abs(GRID.height(e, n) - GRID.heights).max() < 1e-3


def test_the_gradient_is_the_derivative_of_the_ground(cmac):
    rng = np.random.default_rng(3)
    s = cmac.spacing
    cells = rng.integers(-150, 150, (500, 2)) * s
    e, n = cells[:, 0] + rng.uniform(0.05, 0.95, 500) * s, cells[:, 1] + rng.uniform(0.05, 0.95, 500) * s
    h = 1e-3  # metres: well inside each cell
    de, dn = cmac.gradient(e, n)
    assert np.abs(de - (cmac.height(e + h, n) - cmac.height(e - h, n)) / (2 * h)).max() < 1e-6
    assert np.abs(dn - (cmac.height(e, n + h) - cmac.height(e, n - h)) / (2 * h)).max() < 1e-6
    assert np.mean(de[(e < -2000) & (e > -3500)]) < 0  # the hill due west rises westward


def test_queries_broadcast_and_give_floats_for_floats(cmac):
    assert isinstance(cmac.height(0.0, 0.0), float)
    assert cmac.height(np.zeros((3, 1)), np.zeros(4)).shape == (3, 4)
    de, dn = cmac.gradient([0.0, 10.0], 5.0)
    assert de.shape == dn.shape == (2,)


def test_the_grid_covers_the_area_asked_and_nothing_far_beyond(cmac):
    g = cmac.grid_extent
    assert g.east_min <= -4000 and g.east_max >= 4000 and g.east_max - 4000 < cmac.spacing
    assert cmac.covers([-4000.0, 4000.0, 0.0], [-4000.0, 4000.0, 0.0]).all()
    assert not cmac.covers(g.east_max + 0.01, 0.0)
    assert cmac.covers(g.east_max, g.north_max)  # its own last node


def test_a_query_off_the_grid_is_exit_2_naming_the_point(cmac):
    with pytest.raises(InputError, match=r"\(4500.0 m east, 0.0 m north\) is outside the ground model"):
        cmac.height([0.0, 4500.0], 0.0)
    with pytest.raises(InputError, match="outside the ground model"):
        cmac.gradient(np.nan, 0.0)


def test_an_extent_is_a_box_of_finite_numbers():
    box = Extent.around([3.0, -2.0, 1.0], [5.0, 4.0, -1.0], margin=10.0)
    assert box == Extent(-12.0, 13.0, -11.0, 15.0)
    assert box.corners()["north-west"] == (-12.0, 15.0)
    assert box.padded(-1.0) == Extent(-11.0, 12.0, -10.0, 14.0)
    for bad in [(1.0, 0.0, 0.0, 1.0), (0.0, float("nan"), 0.0, 1.0), (0.0, 1.0, 0.0, float("inf"))]:
        with pytest.raises(ValueError):
            Extent(*bad)


def test_the_same_spacing_gives_the_same_nodes_whatever_the_extent():
    big = load_terrain(TILE, CMAC, Extent(-3000, 3000, -3000, 3000))
    small = load_terrain(TILE, CMAC, Extent(-1010, 990, -220, 1780))
    assert small.spacing == big.spacing
    e, n = np.meshgrid(small.east, small.north)
    assert np.abs(small.heights - big.height(e, n)).max() < 1e-3  # the lattices differ: below a millimetre
