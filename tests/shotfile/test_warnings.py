"""Warnings read the same in every command, `FILE: warning: …`, and each is printed once."""

from __future__ import annotations

import re

import pytest

from tests.conftest import run_cli

# Misses its second keyframe (held back by the horizontal speed limit) and has no origin.
SLOW = """version: 1
vehicle: {max_horizontal_force: 60, max_horizontal_speed: 5}
keyframes:
  - {position: [0, 0, 10], heading: 0, time: 0}
  - {name: far, position: [0, 60, 10], heading: 0, time: 6}
"""
WARNING = re.compile(r"^(\S+): warning: (.+)$")


@pytest.fixture
def slow(cwd):
    (cwd / "slow.yaml").write_text(SLOW, encoding="utf-8")
    return "slow.yaml"


def _warnings(stderr: str) -> list[tuple[str, str]]:
    lines = [ln for ln in stderr.splitlines() if "warning" in ln]
    assert all(WARNING.match(ln) for ln in lines), lines
    return [WARNING.match(ln).groups() for ln in lines]


def test_plan_export_and_preview_word_warnings_alike(slow):
    planned = _warnings(run_cli("plan", slow).stderr)
    assert planned and {f for f, _ in planned} == {slow}
    assert any(w.startswith("keyframes[1] (far) missed by") for _, w in planned)
    exported = run_cli("export", slow, "--format", "csv")
    assert exported.exit_code == 0
    assert _warnings(exported.stderr) == planned
    previewed = run_cli("preview", slow)
    assert previewed.exit_code == 0
    assert _warnings(previewed.stderr) == planned
    assert f"{slow}: note: no origin" in previewed.stderr


def test_a_plan_file_repeats_only_the_keyframes_it_misses(slow):
    planned = _warnings(run_cli("plan", slow).stderr)
    exported = run_cli("export", "slow.plan.json", "--format", "csv")
    assert exported.exit_code == 0
    again = _warnings(exported.stderr)
    missed = [w.split(" (tolerance")[0] for _, w in planned if " missed by " in w]
    assert missed and [w.split(" (the plan's tolerance")[0] for _, w in again] == missed


def test_a_missing_origin_fails_before_the_shot_is_planned(slow):
    result = run_cli("export", slow, "--format", "kml")
    assert result.exit_code == 2
    assert _warnings(result.stderr) == []
    assert result.stderr.splitlines() == [
        f"error: {slow}: --format kml needs a geographic origin: add `origin: {{lat: …, lon: …, alt: …}}` to "
        "the shot or pass --origin LAT,LON,ALT"]
    flown = run_cli("fly", slow, "--dry-run")
    assert flown.exit_code == 2 and _warnings(flown.stderr) == []
