"""Progress of long work: the library reports (base/progress.py), the CLI shows it on a terminal's stderr
with rich, never when stderr is not a terminal or with --json, without colour under NO_COLOR."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT, SHOTS_DIR

WYFIWYG = Path(sys.executable).parent / "wyfiwyg"


def _reports(work):
    from wyfiwyg_cli.base.progress import listening

    seen = []
    with listening(lambda task, done, total: seen.append((task, done, total))):
        work()
    return seen


def test_keep_out_rounds_are_reported_and_ended():
    from wyfiwyg_cli.optimiser.keepout import MAX_ROUNDS, ROUNDS_TASK
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.shotfile.load import load_shot

    seen = _reports(lambda: plan_shot(load_shot(SHOTS_DIR / "reveal.yaml")))
    rounds = [r for r in seen if r[0] == ROUNDS_TASK]
    assert rounds[0] == (ROUNDS_TASK, 1, MAX_ROUNDS) and rounds[-1] == (ROUNDS_TASK, None, None)


def test_a_search_reports_each_plan_and_the_waypoint_fit_each_flight():
    from tests.conftest import planned
    from wyfiwyg_cli.export.ardupilot_mission import FIT_TASK, tune
    from wyfiwyg_cli.optimiser import budget

    search = budget.Search("re-timing x.yaml")
    seen = _reports(lambda: [search.charge(budget.Estimate("a plan", 0.0, 0.0, "")) for _ in range(3)])
    assert seen == [("re-timing x.yaml: plans", n, None) for n in (1, 2, 3)]
    fit = [r for r in _reports(lambda: tune(planned("orbit").trajectory)) if r[0] == FIT_TASK]
    assert fit and fit[0][1] == 1 and all(r[2] >= 1 for r in fit if r[1] is not None)
    assert fit[-1] == (FIT_TASK, None, None)


def _on_a_terminal(*args, env=None) -> str:
    """Run the CLI with stderr on a pseudo-terminal (stdout a pipe), and return what the terminal got."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([WYFIWYG, *args], stdout=subprocess.PIPE, stderr=slave, cwd=ROOT, env=env)
    os.close(slave)
    got = b""
    while True:
        ready, _, _ = select.select([master], [], [], 120)
        if not ready:
            break
        try:
            chunk = os.read(master, 65536)
        except OSError:  # the child closed it
            break
        if not chunk:
            break
        got += chunk
    proc.communicate(timeout=120)
    os.close(master)
    return got.decode(errors="replace")


@pytest.mark.parametrize("no_color", [False, True])
def test_a_terminal_sees_what_is_done_and_how_far(tmp_path, no_color):
    env = {k: v for k, v in os.environ.items() if k != "NO_COLOR"}
    env.update({"NO_COLOR": "1"} if no_color else {"TERM": "xterm-256color"})
    shown = _on_a_terminal("plan", "shots/reveal.yaml", "-o", tmp_path / "r.plan.json", env=env)
    assert "keep-out rounds" in shown and "/8" in shown
    assert f"wrote {tmp_path / 'r.plan.json'}" in shown
    colours = "\x1b[3" in shown or "\x1b[9" in shown
    assert colours != no_color


def test_nothing_with_json_or_off_a_terminal(tmp_path):
    assert "keep-out rounds" not in _on_a_terminal("plan", "shots/reveal.yaml", "-o", tmp_path / "r.plan.json",
                                                   "--json")
    done = subprocess.run([WYFIWYG, "plan", "shots/reveal.yaml", "-o", tmp_path / "r.plan.json"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, check=True)
    assert "keep-out rounds" not in done.stderr and "\x1b" not in done.stderr
