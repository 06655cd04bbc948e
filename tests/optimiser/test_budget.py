"""Estimates of a plan's and a render's time and memory, before they start: a warning above one
threshold, exit 2 above a higher one unless --force-large, parallel plans within the memory there is,
and no temporary video left behind by SIGTERM."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from tests.conftest import ROOT, SHOTS_DIR, run_cli
from wyfiwyg_cli.optimiser import budget

REVEAL = SHOTS_DIR / "reveal.yaml"


def _shot(path: Path, duration: float, every: float, dt: float | None = None) -> Path:
    n = int(duration / every) + 1
    kfs = [{"position": [(i * 37.0) % 200, (i * 23.0) % 150, 20], "heading": 0, "time": i * every} for i in range(n)]
    doc = {"version": 1, "name": path.stem, "keyframes": kfs, **({"timing": {"dt": dt}} if dt else {})}
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_bench_sizes_stay_allowed_without_a_word():
    for stages, keyframes in [(30_000, 121), (12_000, 121), (400, 5)]:  # bench.py's largest, and a 20 s shot
        e = budget.plan_estimate("bench", stages, keyframes)
        assert e.seconds < budget.WARN_S and e.bytes < budget.WARN_BYTES


def test_a_huge_shot_is_refused_before_solving(cwd, monkeypatch):
    import wyfiwyg_cli.optimiser.planner as planner
    import wyfiwyg_cli.optimiser.timing  # noqa: F401 - imported before the patch, which it would keep

    calls = []
    monkeypatch.setattr(planner, "solve_checked", lambda *a, **k: calls.append(a))
    huge = _shot(cwd / "huge.yaml", 4500.0, 2.0).name  # 90 000 stages, a keyframe every 40 of them
    for args in (["plan", huge], ["export", huge, "--format", "csv"], ["optimize-time", huge, "--keep-duration"]):
        r = run_cli(*args)
        assert r.exit_code == 2, r.stderr
        assert "planning huge.yaml (90000 stages, 2251 keyframes): an expected" in r.stderr
        assert "GB" in r.stderr and "--force-large" in r.stderr
    assert calls == [] and sorted(p.name for p in cwd.iterdir()) == ["huge.yaml"]


def test_force_large_insists_and_the_warning_names_the_cost(cwd, monkeypatch):
    monkeypatch.setattr(budget, "REFUSE_BYTES", 1e6)  # any plan is "too large" now
    r = run_cli("plan", REVEAL)
    assert r.exit_code == 2 and "more than 0.0 GB of memory" in r.stderr
    r = run_cli("plan", REVEAL, "--force-large")
    assert r.exit_code == 0, r.stderr
    assert "warning: planning" in r.stderr and "an expected" in r.stderr
    assert (cwd / "reveal.plan.json").is_file()


def test_a_huge_video_is_refused_before_anything_is_written(cwd):
    long = _shot(cwd / "long.yaml", 600.0, 50.0, dt=1.0)
    assert run_cli("plan", long, "-o", "long.plan.json").exit_code == 0
    r = run_cli("preview", "long.plan.json", "--video", "--fps", "120", "--width", "3840", "--out-dir", "out")
    assert r.exit_code == 2, r.stderr
    assert "rendering long (72001 frames of 3840x2160)" in r.stderr and "--fps or --width" in r.stderr
    assert not (cwd / "out").exists()


def test_parallel_plans_fit_in_half_the_available_memory(cwd, monkeypatch):
    for name in ("a", "b"):
        (cwd / f"{name}.yaml").write_text(REVEAL.read_text())
    monkeypatch.setattr(budget, "available_bytes", lambda: 3 * budget._BASE_BYTES)  # one plan's worth, twice
    r = run_cli("plan", "a.yaml", "b.yaml", "--jobs", "2")
    assert r.exit_code == 0, r.stderr
    assert "note: 1 parallel job instead of 2" in r.stderr and "half the available memory" in r.stderr
    assert (cwd / "a.plan.json").is_file() and (cwd / "b.plan.json").is_file()


def test_sigterm_while_rendering_leaves_no_temporary_video(tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "wyfiwyg_cli", "preview", str(REVEAL), "--video", "--fps", "60",
                             "--out-dir", str(tmp_path / "out")], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "TMPDIR": str(tmp)})
    deadline = time.monotonic() + 120
    while not list(tmp.glob("wyfiwyg-video-*/video.mp4")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)  # frames on their way to ffmpeg
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 143, stderr
    assert list(tmp.iterdir()) == [] and not list((tmp_path / "out").glob("*.mp4"))
