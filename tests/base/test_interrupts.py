"""Ctrl-C and SIGTERM always win: sent to real processes at many moments of each command, they end it
with exit 130 / 143, leave what was there, write nothing half-done, print nothing of a solver's on
stdout, and a `fly` that was interrupted never arms, takes off or streams."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.conftest import ROOT
from tests.mav_peer import Peer

OLD = '{"old": true}'


def long_shot(path: Path, duration: float = 400.0, origin=None) -> Path:
    """A wandering shot that takes a second or two to plan here (a keyframe every 5 s)."""
    rng = np.random.default_rng(7)
    m = int(duration / 5) + 1
    pos, heading = [np.array([0.0, 0.0, 20.0])], 0.0
    for _ in range(m - 1):
        heading += rng.uniform(-40, 40)
        step = rng.uniform(8, 22)
        p = pos[-1] + [step * np.sin(np.radians(heading)), step * np.cos(np.radians(heading)), rng.uniform(-3, 3)]
        p[2] = np.clip(p[2], 10, 60)
        pos.append(p)
    kfs = [{"position": [round(float(x), 2) for x in p], "heading": round(float(rng.uniform(-90, 90)), 1),
            "pitch": round(float(rng.uniform(-30, 0)), 1), "time": round(float(t), 3)}
           for p, t in zip(pos, np.linspace(0, duration, m), strict=True)]
    doc = {"version": 1, "name": "long", "limits": {"max_altitude": 120}, "keyframes": kfs}
    if origin is not None:
        doc["origin"] = dict(zip(("lat", "lon", "alt"), origin, strict=True))
    path.write_text(yaml.safe_dump(doc))
    return path


def start(args, cwd: Path) -> subprocess.Popen:
    # A new session: the signal goes to the whole process group, as a terminal's Ctrl-C does.
    return subprocess.Popen([sys.executable, "-m", "wyfiwyg_cli", *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})


# A process that ends by re-raising SIGINT (as Python may while it shuts down) is exit 130 to a shell.
SIGINT_CODES = (130, -signal.SIGINT)


def interrupt(proc: subprocess.Popen, after: float, sig=signal.SIGINT):
    time.sleep(after)
    sent = time.monotonic()
    if proc.poll() is None:
        os.killpg(proc.pid, sig)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, time.monotonic() - sent, out, err


@pytest.fixture(scope="module")
def shot(tmp_path_factory):
    return long_shot(tmp_path_factory.mktemp("interrupts") / "long.yaml")


@pytest.mark.parametrize("after", [0.05, 0.15, 0.5, 0.9, 1.4])
def test_ctrl_c_during_plan_leaves_the_old_plan_and_exits_130(shot, tmp_path, after):
    out = tmp_path / "long.plan.json"
    out.write_text(OLD)
    code, took, stdout, stderr = interrupt(start(["plan", shot, "-o", out, "--json"], tmp_path), after)
    if code == 0:
        pytest.skip(f"the plan finished within {after} s on this machine")
    if "init_import_site" in stderr:  # a loaded machine: Python itself was still starting, none of ours ran
        pytest.skip(f"the interpreter was not up within {after} s on this machine")
    assert code in SIGINT_CODES, stderr
    assert took < 3.0  # at once, not after the solve
    # what is there is the old plan, or (a signal just after the rename) the whole new one: never half
    assert out.read_text() == OLD or json.loads(out.read_text())["format"] == "wyfiwyg-plan"
    assert stdout == "" or out.read_text() != OLD
    # a process ended by the signal itself (before Python has started, or as it exits after its last
    # write) may not say so; it never says anything else
    assert "internal error" not in stderr and (code == -signal.SIGINT or "interrupted (Ctrl-C)" in stderr
                                               or not stderr.strip())
    assert "Traceback" not in stderr and "Solver interrupted" not in stdout
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("after", [0.3, 1.0])
def test_sigterm_during_plan_is_143(shot, tmp_path, after):
    out = tmp_path / "long.plan.json"
    out.write_text(OLD)
    code, took, _, stderr = interrupt(start(["plan", shot, "-o", out], tmp_path), after, signal.SIGTERM)
    assert code in (143, -signal.SIGTERM), stderr
    assert out.read_text() == OLD or json.loads(out.read_text())["format"] == "wyfiwyg-plan"
    assert not list(tmp_path.glob(".*.tmp")) and took < 3.0


def test_ctrl_c_stops_a_parallel_batch_at_once(shot, tmp_path):
    shots = []
    for k in range(4):
        shots.append(tmp_path / f"s{k}.yaml")
        shots[-1].write_text(shot.read_text())
    proc = start(["plan", *shots, "--out-dir", tmp_path / "plans", "--jobs", "2", "--json"], tmp_path)
    code, took, stdout, stderr = interrupt(proc, 0.8)
    assert code in SIGINT_CODES, stderr
    # communicate() returned, so no worker holds the pipes any more: the pool is gone too
    # the batch stopped: nothing printed, the queued shots never written; the time is only a hang guard
    assert took < 10.0 and stdout == ""
    written = list((tmp_path / "plans").glob("*.plan.json")) if (tmp_path / "plans").exists() else []
    assert len(written) < 4  # queued shots never started
    assert not list((tmp_path / "plans").glob(".*.tmp")) if (tmp_path / "plans").exists() else True


def test_ctrl_c_during_optimize_time_json_prints_no_json(tmp_path):
    shot = long_shot(tmp_path / "long.yaml", duration=150.0)
    code, took, stdout, stderr = interrupt(start(["optimize-time", shot, "--keep-duration", "--json"], tmp_path), 0.8)
    if code == 0:
        pytest.skip("optimize-time finished before the signal on this machine")
    assert code in SIGINT_CODES and stdout == "" and took < 3.0, stderr
    assert not (tmp_path / "long.retimed.yaml").exists()


@pytest.mark.parametrize("after", [0.3, 1.0, 2.0])
def test_after_ctrl_c_fly_never_arms_takes_off_or_streams(tmp_path, after):
    """Sent while fly plans, waits or flies: whatever the vehicle hears after the signal is at most the
    hold; no arming, take-off or setpoint (UDP in flight when the signal came gets GRACE_S to land)."""
    grace_s = 0.1
    with Peer(position=(0.0, 0.0, 0.0)) as peer:
        shot = long_shot(tmp_path / "long.yaml", duration=300.0, origin=peer.ekf_origin)
        proc = start(["fly", shot, "--connect", peer.url, "--mode", "stream", "--arm", "--yes"], tmp_path)
        time.sleep(after)
        sent = time.monotonic()
        code, _, _, stderr = interrupt(proc, 0.0)
        time.sleep(0.3)  # anything sent after the interrupt would have arrived by now
        late = [r.msg.command for r in peer.commands if r.t > sent + grace_s]
        late_setpoints = [r for r in peer.setpoints if r.t > sent + grace_s]
    assert code in SIGINT_CODES, (code, stderr)
    assert not {400, 22} & set(late) and not late_setpoints, (late, len(late_setpoints))


def test_an_interrupt_wrapped_by_python_is_still_an_interrupt():
    from wyfiwyg_cli.commands._common import report_error

    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as inner:
            raise RuntimeError("Error calling __set_name__ on 'Field' instance") from inner
    except RuntimeError as wrapped:
        assert report_error(wrapped) == 130
