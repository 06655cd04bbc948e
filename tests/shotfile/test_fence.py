"""Fences of many vertices: simplified once, when the shot is read, to a polygon of at most
MAX_FENCE_SIDES of their vertices inside them (keyframes kept in), reported once, and used by every
consumer; the plan's estimate counts the envelope's sides."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import run_cli
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.optimiser import budget
from wyfiwyg_cli.shotfile.fence import MAX_FENCE_SIDES, depth, simplify
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.shotfile.polygons import polygon_halfplanes


def _ellipse(n: int, a: float, b: float, turn: float, angles: np.ndarray | None = None) -> np.ndarray:
    t = np.sort(angles) if angles is not None else np.linspace(0, 2 * np.pi, n, endpoint=False)
    p = np.column_stack([a * np.cos(t), b * np.sin(t)])
    c, s = np.cos(turn), np.sin(turn)
    return p @ np.array([[c, s], [-s, c]])


def _outside(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    g, h = polygon_halfplanes(poly)
    return np.max(points @ g.T - h, axis=1)


def _shot_text(fence: np.ndarray, keyframes=((0, -30, 10), (30, 0, 20), (0, 30, 10)), extra: str = "") -> str:
    kfs = [{"name": f"k{i}", "position": list(p), "heading": 90 * i, "time": 10.0 * i} for i, p in enumerate(keyframes)]
    doc = {"version": 1, "name": "fenced", "limits": {"max_altitude": 80, "fence": fence.tolist()}, "keyframes": kfs}
    return yaml.safe_dump(doc) + extra


@settings(max_examples=40, deadline=None)
@given(n=st.integers(MAX_FENCE_SIDES + 1, 600), a=st.floats(1.0, 1e4), ratio=st.floats(0.01, 1.0),
       turn=st.floats(0, 6.3), seed=st.integers(0, 2**32 - 1), keep=st.integers(0, 20))
def test_the_simplified_fence_lies_inside_holds_the_keyframes_and_reports_its_depth(n, a, ratio, turn, seed, keep):
    rng = np.random.default_rng(seed)
    angles = rng.uniform(0, 2 * np.pi, n)
    poly = _ellipse(n, a, a * ratio, turn, angles)
    if len(np.unique(angles)) < n:
        return
    # Points on the fence's sides and just inside them.
    i, t = rng.integers(0, n, keep), rng.uniform(0, 1, (keep, 1))
    edge = poly[i] + t * (poly[(i + 1) % n] - poly[i])
    inside = edge + rng.uniform(0, 1, (keep, 1)) * 0.01 * (np.mean(poly, axis=0) - edge)
    inner = simplify(poly, inside)
    # Its vertices are the fence's own, in order: its edges (and so all of it) are inside the fence.
    index = np.flatnonzero(np.isin(poly, inner).all(axis=1))
    assert len(index) == len(inner) and np.array_equal(poly[index], inner)
    mids = (inner + np.roll(inner, -1, axis=0)) / 2
    assert np.max(_outside(np.vstack([inner, mids]), poly)) <= 1e-9 * a
    if keep:
        assert np.max(_outside(inside, inner)) <= 1e-6
    else:
        assert len(inner) <= MAX_FENCE_SIDES
    # The depth reported: at least how far outside it the fence's vertices are, at most their way to
    # its nearest vertex.
    d = depth(poly, inner)
    nearest = np.min(np.linalg.norm(poly[:, None] - inner[None], axis=2), axis=1)
    assert np.max(_outside(poly, inner)) - 1e-9 * a <= d <= np.max(nearest) + 1e-9 * a


def test_a_fence_of_few_sides_is_left_as_it_is():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert simplify(square) is square


def test_a_dense_circle_becomes_a_polygon_close_to_it():
    circle = _ellipse(2000, 100.0, 100.0, 0.0)
    inner = simplify(circle)
    assert len(inner) == MAX_FENCE_SIDES
    regular = 100 * (1 - np.cos(np.pi / MAX_FENCE_SIDES))  # the regular 32-gon's: 0.48 m
    assert regular <= depth(circle, inner) < 1.5 * regular


def test_keyframes_on_the_fence_keep_their_sides(tmp_path):
    circle = _ellipse(200, 100.0, 100.0, 0.0)
    # Keyframes on the middle of 60 sides: their 60 to 120 vertices cannot go.
    mids = (circle + np.roll(circle, -1, axis=0))[::3] / 2
    kfs = [(float(e), float(n), 10.0) for e, n in mids[:60]]
    shot = load_shot("f.yaml", _shot_text(circle, kfs))
    assert MAX_FENCE_SIDES < len(shot.limits.fence) < 200
    assert np.max(_outside(np.array(kfs)[:, :2], shot.limits.fence)) <= 1e-6
    assert shot.warnings == [shot.warnings[0]] and f"from 200 to {len(shot.limits.fence)} sides" in shot.warnings[0]


def test_validate_warns_once_and_plan_uses_the_simplified_fence_everywhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    circle = _ellipse(200, 100.0, 100.0, 0.3)
    (tmp_path / "f.yaml").write_text(_shot_text(circle, extra="origin: {lat: 47.3977, lon: 8.5456, alt: 488}\n"))
    r = run_cli("validate", "f.yaml")
    assert r.exit_code == 0, r.stderr
    assert r.stderr.count("warning:") == 1
    assert "f.yaml: warning: fence simplified from 200 to 32 sides, up to " in r.stderr
    assert "m inside the fence given" in r.stderr
    r = run_cli("plan", "f.yaml")
    assert r.exit_code == 0, r.stderr
    assert r.stderr.count("fence simplified") == 1
    plan = json.loads((tmp_path / "f.plan.json").read_text())
    fence = np.array(plan["shot"]["limits"]["fence"])
    assert len(fence) == MAX_FENCE_SIDES and plan["summary"]["warnings"][0].startswith("fence simplified")
    # The plan file's shot is read back without a second simplification, and flies the same polygon.
    r = run_cli("fly", "f.plan.json", "--dry-run", "--json", "--fence", "--accept-timing")
    assert r.exit_code == 0, r.stderr
    assert "fence simplified" not in r.stderr
    items = [line for line in json.loads(r.stdout)["would_send"]["fence"] if line.startswith("5001")]
    assert len(items) == MAX_FENCE_SIDES


@pytest.mark.slow
@pytest.mark.timeout(150)
def test_a_fence_of_10000_vertices_plans_inside_it(tmp_path):
    circle = _ellipse(10_000, 100.0, 100.0, 0.0)
    (tmp_path / "big.yaml").write_text(_shot_text(circle))
    r = subprocess.run([sys.executable, "-m", "wyfiwyg_cli", "plan", "big.yaml"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("warning: fence simplified from 10000 to 32 sides") == 1
    plan = json.loads((tmp_path / "big.plan.json").read_text())
    xy = np.column_stack([plan["samples"]["east"], plan["samples"]["north"]])
    assert np.max(_outside(xy, circle)) <= 1e-3


def test_the_estimate_counts_the_fence_sides():
    plain = budget.plan_estimate("s.yaml", 1200, 3)
    fenced = budget.plan_estimate("s.yaml", 1200, 3, sides=48)
    assert fenced.seconds > plain.seconds and fenced.bytes > plain.bytes
    assert "48 fence and max_distance sides" in fenced.what
    # An imported flight's shot (max_distance, at most IMPORT_STAGES) still plans without a word.
    from wyfiwyg_cli.recordings.to_shot import IMPORT_STAGES

    imported = budget.plan_estimate("import.yaml", IMPORT_STAGES, 300, sides=16)
    assert imported.seconds < budget.WARN_S and imported.bytes < budget.WARN_BYTES
    budget.configure(force=False)
    with pytest.raises(InputError, match=r"1200 stages, 3 keyframes, 10000 fence and max_distance sides.*fewer sides"):
        budget.check(budget.plan_estimate("s.yaml", 1200, 3, sides=10_000))
    shot = load_shot("f.yaml", _shot_text(_ellipse(200, 100.0, 100.0, 0.0)))
    assert "32 fence and max_distance sides" in budget.shot_estimate(shot).what
