"""The span of a shot's keyframes (for the flat-ground note) without an n^2 table for long imports."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wyfiwyg_cli.shotfile.load import PAIRWISE_MAX, _diameter


def _brute(points):
    return float(np.max(np.linalg.norm(points[:, None] - points[None], axis=-1)))


@settings(max_examples=30, deadline=None)
@given(st.integers(PAIRWISE_MAX + 1, 900), st.integers(0, 2**31 - 1), st.sampled_from(["cloud", "line", "point"]))
def test_the_hull_gives_the_same_span_as_every_pair(n, seed, kind):
    rng = np.random.default_rng(seed)
    if kind == "cloud":
        points = rng.normal(0, 500, (n, 2))
    elif kind == "line":  # an out-and-back along one line
        t = rng.uniform(-1000, 1000, n)
        points = np.c_[t, 0.5 * t] + 7.0
    else:
        points = np.full((n, 2), 3.0)
    assert np.isclose(_diameter(points), _brute(points), rtol=5e-5, atol=1e-9)


def test_a_long_import_is_measured_without_a_table_of_every_pair():
    # 40 000 keyframes: the pair table alone would be 40 000^2 x 2 doubles (25 GB)
    t = np.linspace(0, 40 * np.pi, 40_000)
    points = np.c_[800 * np.cos(t), 300 * np.sin(t)]
    assert np.isclose(_diameter(points), 1600.0, rtol=5e-5)
