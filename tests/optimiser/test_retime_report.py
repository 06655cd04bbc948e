"""Re-timing says plainly whether it changed anything, and what; written times are in milliseconds."""

from __future__ import annotations

import json
import re

import pytest

from tests.conftest import SHOTS_DIR, run_cli

TWO = """version: 1
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [40, 30, 20], heading: 90}
"""
THREE = """version: 1
# untimed: filled in at cruise pace
keyframes:
  - {position: [0, 0, 10], heading: 0}
  - {position: [5, 0, 10], heading: 0}
  - {position: [60, 20, 20], heading: 90}
"""


def test_nothing_to_change_says_so_and_writes_the_file_as_it_was(cwd):
    (cwd / "two.yaml").write_text(TWO, encoding="utf-8")
    r = run_cli("optimize-time", "two.yaml", "--keep-duration")
    assert r.exit_code == 0, r.stderr
    assert "no change (nothing to optimise" in r.stdout
    assert (cwd / "two.retimed.yaml").read_text(encoding="utf-8") == TWO
    r = run_cli("optimize-time", "two.yaml", "--keep-duration", "--json")
    assert json.loads(r.stdout)["changed"] is False


def test_written_times_are_milliseconds_and_the_change_is_told(cwd):
    (cwd / "three.yaml").write_text(THREE, encoding="utf-8")
    r = run_cli("optimize-time", "three.yaml", "--keep-duration", "--json")
    assert r.exit_code == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["changed"] is True
    written = (cwd / "three.retimed.yaml").read_text(encoding="utf-8")
    assert "# untimed: filled in at cruise pace" in written
    times = re.findall(r"time: ([\d.]+)", written)
    assert len(times) == 3 and all(re.fullmatch(r"\d+(\.\d{1,3})?", t) for t in times), times
    replanned = json.loads(run_cli("plan", "three.retimed.yaml", "--json").stdout)
    assert replanned["keyframe_times_s"] == pytest.approx(result["after"]["keyframe_times_s"], abs=1e-9)
    text = run_cli("optimize-time", "three.yaml", "--keep-duration").stdout
    assert re.search(r"moved [12] of 3 keyframe times, by up to \d+\.\d{3} s; duration", text)


def test_plan_optimize_time_tells_whether_it_moved_anything(cwd):
    (cwd / "two.yaml").write_text(TWO, encoding="utf-8")
    r = run_cli("plan", "two.yaml", SHOTS_DIR / "uneven_coast.yaml", "--optimize-time", "--out-dir", "plans")
    assert r.exit_code == 0, r.stderr
    assert re.search(r"^two.yaml: note: --optimize-time: moved 1 of 2 keyframe times", r.stderr, re.M)
    assert re.search(r"uneven_coast.yaml: note: --optimize-time: no change \(nothing to optimise", r.stderr)
