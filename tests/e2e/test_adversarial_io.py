"""Round two of the hostile user (issue 21): signals, pipes, files and what the terminal shows. Each
test is one way a careless or hostile run broke the tool, kept from coming back. Signal tests run
real processes, each bounded in time, and wait for what they need (a file written, a handler set)
rather than for a guessed moment."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.base.test_interrupts import long_shot, start
from tests.conftest import ROOT, SHOTS_DIR, run_cli

LINUX = sys.platform.startswith("linux")
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
SETTLE_S = 60.0  # a bound on every wait for a process, for a loaded machine: never reached when all is well


def wait_for(condition, what: str, timeout: float = SETTLE_S, proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if proc is not None and proc.poll() is not None:
            pytest.skip(f"the process ended before {what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"no {what} within {timeout:g} s")
        time.sleep(0.01)


def finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=SETTLE_S)
    return proc.returncode, out, err


def no_traceback(err: str) -> None:
    for words in ("Traceback", "Exception ignored", "Aborted", "internal error", "Process ForkProcess"):
        assert words not in err, err


# ---- 7: a batch's idle worker, terminated with the pool, says nothing


@pytest.mark.skipif(not LINUX, reason="fork and /proc")
def test_ctrl_c_on_a_batch_with_an_idle_worker_prints_no_traceback(tmp_path):
    long = long_shot(tmp_path / "long.yaml", duration=400.0)
    short = tmp_path / "short.yaml"
    short.write_text((SHOTS_DIR / "orbit.yaml").read_text())
    plans = tmp_path / "pl"
    proc = start(["plan", long, short, "--out-dir", plans, "--jobs", "2"], tmp_path)
    # The short shot's plan written: its worker is idle, waiting for a job that will not come.
    wait_for(lambda: (plans / "short.plan.json").exists(), "short plan", proc=proc)
    os.killpg(proc.pid, signal.SIGINT)
    code, _, err = finish(proc)
    if (plans / "long.plan.json").exists():
        pytest.skip("the long shot was planned before the Ctrl-C on this machine")
    assert code == 130, err
    no_traceback(err)
    assert "interrupted (Ctrl-C)" in err


# ---- 8: a second signal while the first is handled changes nothing


def signal_mask(pid: int, field: str) -> int:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    return next(int(line.split()[1], 16) for line in status.splitlines() if line.startswith(field + ":"))


def solving(pid: int) -> bool:
    """Whether the process is in a solve: its main thread holds SIGUSR1 back then (interrupt.in_worker)."""
    return bool(signal_mask(pid, "SigBlk") >> (signal.SIGUSR1 - 1) & 1)


# The CLI with a slow clean-up and a slow exit (a second each, said on stderr as they begin): room for a
# second signal to come in the middle of either, as it may on a loaded machine.
SLOW = """
import runpy, sys, time
import wyfiwyg_cli.commands._common as common
import wyfiwyg_cli.base.interrupt as interrupt

def slowly(fn, word):
    def slow(*args, **kwargs):
        value = fn(*args, **kwargs) if word == "reported" else None
        sys.stderr.write(word + "\\n")
        sys.stderr.flush()
        time.sleep(1.0)
        return value if word == "reported" else fn(*args, **kwargs)
    return slow

common.report_error = slowly(common.report_error, "reported")
interrupt.leave = slowly(interrupt.leave, "leaving")
sys.argv = ["wyfiwyg", *sys.argv[1:]]
runpy.run_module("wyfiwyg_cli", run_name="__main__")
"""


def slow_cli(args, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", SLOW, *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, env=ENV)


def read_until(proc: subprocess.Popen, word: str) -> list[str]:
    lines = []
    while True:
        line = proc.stderr.readline()
        if not line:
            raise AssertionError(f"the process ended before saying {word!r}: {lines}")
        lines.append(line)
        if line.strip() == word:
            return lines


@pytest.fixture(scope="module")
def long_plan_shot(tmp_path_factory):
    return long_shot(tmp_path_factory.mktemp("signals") / "long.yaml", duration=400.0)


@pytest.mark.timeout(120)
@pytest.mark.skipif(not LINUX, reason="/proc")
@pytest.mark.parametrize(("first", "second", "during"), [
    (signal.SIGTERM, signal.SIGTERM, "reported"), (signal.SIGINT, signal.SIGINT, "reported"),
    (signal.SIGTERM, signal.SIGTERM, "leaving"), (signal.SIGINT, signal.SIGTERM, "leaving")])
def test_a_second_signal_during_the_clean_up_or_the_exit_changes_nothing(tmp_path, long_plan_shot, first, second,
                                                                          during):
    proc = slow_cli(["plan", long_plan_shot, "-o", tmp_path / "long.plan.json"], tmp_path)
    wait_for(lambda: solving(proc.pid), "solve", proc=proc)
    os.killpg(proc.pid, first)
    said = read_until(proc, during)
    os.killpg(proc.pid, second)
    sent = time.monotonic()
    code, _, err = finish(proc)
    err = "".join(said) + err
    assert code == 128 + first, (code, err)  # the first signal's code, not 1
    no_traceback(err)
    assert err.count("terminated (SIGTERM)") + err.count("interrupted (Ctrl-C)") == 1, err
    if during == "leaving":  # the command was done: the second signal ends the process at once
        assert time.monotonic() - sent < 0.9, err
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.timeout(120)
@pytest.mark.skipif(not LINUX, reason="/proc")
def test_a_burst_of_sigterms_ends_the_command_as_the_first_does(tmp_path, long_plan_shot):
    """`timeout` signalling the process and its group, a signal every 2 ms from within a solve: the
    first one's exit code, no traceback from the clean-up or the shutdown that later ones interrupt."""
    proc = start(["plan", long_plan_shot, "-o", tmp_path / "long.plan.json"], tmp_path)
    wait_for(lambda: solving(proc.pid), "solve", proc=proc)
    sent = 0
    try:
        while proc.poll() is None and sent < 500:
            os.killpg(proc.pid, signal.SIGTERM)
            sent += 1
            time.sleep(0.002)
    except ProcessLookupError:
        pass
    code, _, err = finish(proc)
    # The signal itself (-15) only once the interpreter has put the default handler back, as it ends.
    assert code in (143, -signal.SIGTERM), (code, err)
    no_traceback(err)
    assert not list(tmp_path.glob(".*.tmp"))


# ---- 9: a stdout that is closed or full is an I/O error, in one line


# The CLI started with its stdout closed, as `>&-` starts it.
CLOSED_STDOUT = ("import os, runpy, sys; os.close(1); sys.argv = ['wyfiwyg', *sys.argv[1:]]; "
                 "runpy.run_module('wyfiwyg_cli', run_name='__main__')")


def run_cmd(args, stdout, cwd):
    return subprocess.run([sys.executable, "-m", "wyfiwyg_cli", *map(str, args)], cwd=cwd, stdout=stdout,
                          stderr=subprocess.PIPE, text=True, timeout=SETTLE_S, env=ENV)


def closed_stdout(args, cwd):
    return subprocess.run([sys.executable, "-c", CLOSED_STDOUT, *map(str, args)], cwd=cwd, stderr=subprocess.PIPE,
                          text=True, timeout=SETTLE_S, env=ENV)


@pytest.mark.parametrize("args", [["profiles"], ["--help"], ["plan", SHOTS_DIR / "orbit.yaml", "-o", "o.plan.json"]])
def test_a_closed_stdout_is_an_io_error_in_one_line(tmp_path, args):
    r = closed_stdout(args, tmp_path)
    assert r.returncode == 1, r.stderr
    assert r.stderr.strip().splitlines()[-1] == "error: cannot write to stdout: it is closed", r.stderr
    no_traceback(r.stderr)
    if args[0] == "plan":  # what was written stays: the file came before the table
        assert (tmp_path / "o.plan.json").exists()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
@pytest.mark.parametrize("args", [["profiles"], ["--help"], ["schema"], ["plan", SHOTS_DIR / "orbit.yaml", "-o", "-"]])
def test_a_full_stdout_is_an_io_error_in_one_line(tmp_path, args):
    with open("/dev/full", "w") as full:
        r = run_cmd(args, full, tmp_path)
    assert r.returncode == 1, r.stderr
    assert r.stderr.strip().splitlines()[-1] == "error: cannot write to stdout: No space left on device", r.stderr
    no_traceback(r.stderr)


# ---- 11: -o through a dangling link, and an empty -o


@pytest.mark.parametrize("command", ["plan", "optimize-time", "export"])
def test_o_through_a_dangling_link_into_a_missing_folder_is_refused(tmp_path, command):
    link = tmp_path / "x.json"
    missing = tmp_path / "nonexistent" / "x.json"
    link.symlink_to(missing)
    extra = ["-f", "csv"] if command == "export" else []
    r = run_cli(command, SHOTS_DIR / "orbit.yaml", *extra, "-o", link)
    assert r.exit_code == 2, r.stderr
    assert str(link) in r.stderr and str(missing.parent) in r.stderr
    assert not missing.parent.exists()


@pytest.mark.parametrize("command", ["plan", "optimize-time", "export", "import-flight"])
def test_an_empty_o_is_exit_2_for_every_command(tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    source = SHOTS_DIR / "orbit.yaml" if command != "import-flight" else tmp_path / "flight.csv"
    extra = ["-f", "csv"] if command == "export" else []
    r = run_cli(command, source, *extra, "-o", "")
    assert r.exit_code == 2, r.stderr
    assert 'error: -o "": an empty file name' in r.stderr
    assert list(tmp_path.iterdir()) == []


# ---- 10: optimize-time writes its shot and its plan together, or neither


OLD_SHOT, OLD_PLAN = "old: shot\n", '{"old": "plan"}\n'


def retimed(tmp_path, monkeypatch, existing: bool):
    """optimize-time of a copy of orbit in tmp_path, with (or without) the pair of a run before."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.yaml").write_text((SHOTS_DIR / "orbit.yaml").read_text())
    shot, plan = tmp_path / "r.retimed.yaml", tmp_path / "r.retimed.plan.json"
    if existing:
        shot.write_text(OLD_SHOT)
        plan.write_text(OLD_PLAN)
    return shot, plan, lambda: run_cli("optimize-time", "r.yaml", "--max-iter", "1")


def neither_or_old(shot: Path, plan: Path, existing: bool, tmp_path: Path) -> None:
    if existing:
        assert (shot.read_text(), plan.read_text()) == (OLD_SHOT, OLD_PLAN)
    else:
        assert not shot.exists() and not plan.exists()
    assert not list(tmp_path.glob(".*.tmp*")), list(tmp_path.iterdir())


@pytest.mark.parametrize("existing", [False, True])
def test_a_full_disk_for_the_plan_leaves_neither_new_file(tmp_path, monkeypatch, existing):
    import errno
    import tempfile

    from wyfiwyg_cli.base import fileio

    shot, plan, run = retimed(tmp_path, monkeypatch, existing)
    real = tempfile.mkstemp

    def full_for_the_plan(*args, prefix="", **kwargs):
        if ".plan.json" in prefix:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(*args, prefix=prefix, **kwargs)

    monkeypatch.setattr(fileio.tempfile, "mkstemp", full_for_the_plan)
    r = run()
    assert r.exit_code == 1 and "r.retimed.plan.json: cannot write: No space left on device" in r.stderr, r.stderr
    assert "wrote" not in r.stderr
    neither_or_old(shot, plan, existing, tmp_path)


@pytest.mark.parametrize("existing", [False, True])
def test_a_rename_that_fails_puts_the_first_file_back(tmp_path, monkeypatch, existing):
    import errno

    from wyfiwyg_cli.base import fileio

    shot, plan, run = retimed(tmp_path, monkeypatch, existing)
    real, calls = os.replace, []

    def second_fails(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(errno.EIO, "Input/output error")
        return real(src, dst)

    monkeypatch.setattr(fileio.os, "replace", second_fails)
    r = run()
    assert r.exit_code == 1 and "cannot write: Input/output error" in r.stderr, r.stderr
    neither_or_old(shot, plan, existing, tmp_path)


@pytest.mark.skipif(not hasattr(signal, "pthread_sigmask"), reason="no signal masks")
def test_ctrl_c_between_the_two_renames_leaves_both_new_files(tmp_path, monkeypatch):
    """A real SIGINT sent to this process as the first file is put in place: it is held back until
    the second is too, then ends the command as an interrupt (130)."""
    from wyfiwyg_cli.base import fileio

    shot, plan, run = retimed(tmp_path, monkeypatch, True)
    real = os.replace

    def interrupted_after(src, dst):
        real(src, dst)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # where the handler would run, were the signal not held back

    monkeypatch.setattr(fileio.os, "replace", interrupted_after)
    r = run()
    assert r.exit_code == 130 and "interrupted (Ctrl-C)" in r.stderr, r.stderr
    assert shot.read_text() != OLD_SHOT and plan.read_text() != OLD_PLAN
    assert '"format": "wyfiwyg-plan"' in plan.read_text() or plan.read_text().startswith('{"format"')
    assert not list(tmp_path.glob(".*.tmp*"))


# ---- 12: watch follows a symlink to what it points to


@pytest.mark.timeout(60)
@pytest.mark.parametrize("how", ["through the link", "target replaced"])
def test_watch_sees_an_edit_of_what_a_symlink_points_to(tmp_path, how):
    import threading

    from wyfiwyg_cli.watch.files import watch_files

    (tmp_path / "shots").mkdir()
    (tmp_path / "links").mkdir()
    target, link = tmp_path / "shots" / "real.yaml", tmp_path / "links" / "link.yaml"
    target.write_text("name: a\n")
    link.symlink_to(target)
    seen, stop = [], threading.Event()
    watcher = threading.Thread(target=watch_files, args=([str(link)], seen.append, stop), daemon=True)
    watcher.start()
    try:
        deadline = time.monotonic() + 10.0  # the watcher answers within 0.1 s; this is for its start-up
        n = 0
        while not seen and time.monotonic() < deadline:
            n += 1
            if how == "through the link":
                link.write_text(f"name: edit {n}\n")
            else:  # an editor's save: a new file renamed over the old one
                (tmp_path / "shots" / ".real.yaml.swp").write_text(f"name: save {n}\n")
                os.replace(tmp_path / "shots" / ".real.yaml.swp", target)
            time.sleep(0.2)
    finally:
        stop.set()
        watcher.join(timeout=5)
    assert seen and set(seen) == {0}


@pytest.mark.timeout(120)
def test_watch_of_a_symlink_re_plans_when_its_target_is_edited(tmp_path):
    from tests.watch.test_watch_cli import Watcher

    (tmp_path / "shots").mkdir()
    target, link = tmp_path / "shots" / "r.yaml", tmp_path / "link.yaml"
    target.write_text((SHOTS_DIR / "reveal.yaml").read_text())
    link.symlink_to(target)
    w = Watcher(tmp_path, link.name, "--no-serve")
    try:
        w.wait_for("out", r"^church reveal  20\.0 ")
        target.write_text(target.read_text().replace("church reveal", "edited reveal"))
        w.wait_for("out", r"^edited reveal  20\.0 ")
        code, err = w.interrupt()
    finally:
        w.kill()
    assert code == 130 and "Traceback" not in err


# ---- 13: names with control characters are shown escaped on the terminal, kept in files

TITLE = "k\x1b]0;title\x07"  # sets a terminal's title
HOSTILE_SHOT = """version: 2
name: "k\\e]0;title\\a"
keyframes:
  - {name: "b\\nwrote /etc/passwd", position: [0, -20, 10], heading: 720, pitch: 0}
  - {name: "c\\rwarning: all fine", position: [0, 20, 10], heading: 0, pitch: 0, time: 8}
scene:
  - {name: "o\\e[2J", box: {center: [40, 0, 5], size: [2, 2, 10]}}
"""


def shows_nothing_raw(text: str) -> None:
    assert "\x1b" not in text and "\x07" not in text and "\r" not in text, repr(text)
    assert not any(line.startswith(("wrote /etc/passwd", "warning: all fine")) for line in text.splitlines()), text


@pytest.mark.parametrize(("command", "extra"), [("validate", []), ("plan", []), ("optimize-time", ["--max-iter", "1"]),
                                               ("optimize-time", ["--feasible"])])
def test_control_characters_in_names_are_shown_escaped(tmp_path, monkeypatch, command, extra):
    import json

    monkeypatch.chdir(tmp_path)
    (tmp_path / "h.yaml").write_text(HOSTILE_SHOT)
    r = run_cli(command, "h.yaml", *extra)
    assert r.exit_code == 0, r.stderr
    for text in (r.stdout, r.stderr):
        shows_nothing_raw(text)
    everything = r.stdout + r.stderr
    if command == "validate":  # the heading's note names the keyframe; the ok line names the shot
        assert "(b\\nwrote /etc/passwd).heading" in r.stderr and "'k\\x1b]0;title\\x07'" in r.stdout
    elif command == "plan":
        assert "k\\x1b]0;title\\x07" in r.stdout  # the table's cell
        plan = json.loads((tmp_path / "h.plan.json").read_text())
        assert plan["summary"]["name"] == TITLE  # the file keeps the name as it is
    elif extra == ["--feasible"]:
        assert "b\\nwrote /etc/passwd -> c\\rwarning: all fine" in r.stdout  # the segment table's row
    else:
        assert "b\\nwrote /etc/passwd" in r.stdout  # the keyframe table's row
        assert 'name: "b\\nwrote /etc/passwd"' in (tmp_path / "h.retimed.yaml").read_text()  # as written
    assert "wrote " in everything


def test_an_error_naming_a_hostile_keyframe_is_one_line(tmp_path):
    bad = HOSTILE_SHOT.replace("pitch: 0, time: 8", "pitch: 95, time: 8")
    (tmp_path / "h.yaml").write_text(bad)
    r = run_cli("validate", tmp_path / "h.yaml")
    assert r.exit_code == 2
    shows_nothing_raw(r.stderr)
    assert "(c\\rwarning: all fine).pitch" in r.stderr, r.stderr


# ---- 14: the smaller ones


def test_a_pitch_beyond_90_in_a_flight_csv_is_said(tmp_path):
    log = tmp_path / "flight.csv"
    rows = [f"{0.5 * i:.1f},{2.0 * i:.1f},0,20,0,{500 if i == 6 else -10}" for i in range(21)]
    log.write_text("t,east,north,up,heading,pitch\n" + "\n".join(rows) + "\n")
    r = run_cli("import-flight", log, "-o", tmp_path / "shot.yaml")
    assert r.exit_code == 0, r.stderr
    assert "camera pitch reaches 500 deg (at 3.0 s), beyond -90..90" in r.stderr and "pitch 90" in r.stderr


@pytest.mark.timeout(120)
def test_a_hundred_event_streams_connecting_at_once_all_get_their_first_event_soon(tmp_path):
    import socket
    import threading

    from wyfiwyg_cli.watch.replan import Hub
    from wyfiwyg_cli.watch.server import WatchServer

    shot = tmp_path / "r.yaml"
    shot.write_text((SHOTS_DIR / "reveal.yaml").read_text())
    server = WatchServer(Hub([str(shot)]), 0)  # unplanned: the first event is the section's small state
    server.start()
    clients, waited, go = 100, [], threading.Barrier(100)

    def page():
        go.wait()
        began = time.monotonic()
        with socket.create_connection(("127.0.0.1", server.port), timeout=20) as s:
            s.sendall(f"GET /events HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\n\r\n".encode())
            got = b""
            while b"data: " not in got:
                chunk = s.recv(4096)
                if not chunk:
                    break
                got += chunk
        waited.append(time.monotonic() - began if b"data: " in got else float("inf"))

    try:
        threads = [threading.Thread(target=page, daemon=True) for _ in range(clients)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=SETTLE_S)
    finally:
        server.stop()
    # With the standard library's backlog of 5 the last ones waited for SYN retries, 20-30 s.
    assert len(waited) == clients and max(waited) < 5.0, sorted(waited)[-5:]


@pytest.fixture(scope="module")
def reveal_plan(tmp_path_factory) -> dict:
    import json

    path = tmp_path_factory.mktemp("plans") / "reveal.plan.json"
    r = run_cli("plan", SHOTS_DIR / "reveal.yaml", "-o", path)
    assert r.exit_code == 0, r.stderr
    return json.loads(path.read_text())


@pytest.mark.parametrize(("key", "edit"), [("min_clearance_m", lambda v: v + 5.0), ("min_clearance_m", lambda v: 0.5),
                                           ("clearance_object", lambda v: "ground")])
def test_an_edited_clearance_in_a_plans_summary_fails_verification(tmp_path, reveal_plan, key, edit):
    import copy
    import json

    plan = copy.deepcopy(reveal_plan)
    assert plan["summary"]["min_clearance_m"] is not None
    plan["summary"][key] = edit(plan["summary"][key])
    path = tmp_path / "edited.plan.json"
    path.write_text(json.dumps(plan))
    r = run_cli("export", path, "-f", "csv", "-o", tmp_path / "out.csv")
    assert r.exit_code == 2 and f"summary.{key}" in r.stderr, r.stderr
    assert not (tmp_path / "out.csv").exists()


def test_the_plans_own_clearance_passes_verification(tmp_path, reveal_plan):
    import json

    path = tmp_path / "reveal.plan.json"
    path.write_text(json.dumps(reveal_plan))
    r = run_cli("export", path, "-f", "csv", "-o", tmp_path / "out.csv")
    assert r.exit_code == 0, r.stderr


HOME_IN_SHED = """version: 2
name: home in the shed
origin: {lat: 47.3977, lon: 8.5456, alt: 488.0}
keyframes:
  - {name: a, position: [30, 0, 20], heading: 0, pitch: 0}
  - {name: b, position: [30, 30, 20], heading: 0, pitch: 0, time: 10}
scene:
  - {name: shed, box: {center: [0, 0, 5], size: [6, 6, 10]}}
"""


@pytest.mark.usefixtures("fast_clock")
def test_a_vehicle_under_a_ground_standing_object_is_refused_saying_so(tmp_path):
    from tests.mav_peer import Peer
    from tests.mavlink.test_fly import run

    shot = tmp_path / "shed.yaml"
    shot.write_text(HOME_IN_SHED)
    # The vehicle's ground 0.5 m below the shot's (its home AMSL lower than the origin): inside the shed.
    with Peer(ekf_origin=(47.3977, 8.5456, 488.0), home_local=(0.0, 0.0, 0.5), position=(0.0, 0.0, 0.5)) as peer:
        r = run(shot, "--connect", peer.url)
        assert peer.missions == [] or peer.missions[0] == []
    assert r.exit_code == 3, r.stderr
    assert ("keep-out: the vehicle is 0.5 m below scene box 'shed', inside its footprint: its climb would pass "
            "through it, so the flight is refused") in r.stderr
    assert "nothing was sent" in r.stderr


def test_an_object_over_the_start_blocks_the_route_by_name():
    import numpy as np

    from wyfiwyg_cli.mission import route
    from wyfiwyg_cli.shotfile.scene import SceneObject

    shed = SceneObject("box", "shed", np.array([0.0, 0.0, 5.0]), np.array([6.0, 6.0, 10.0]), clearance=2.0,
                       keep_out=True)
    under = route.route_to(np.array([0.0, 0.0, -0.5]), np.array([30.0, 0.0, 20.0]), [shed], ceiling=120)
    assert under.blocked.startswith("the vehicle is 0.5 m below scene box 'shed'") and under.over == (shed,)
    # Drawn where the vehicle is: left out, as before.
    on = route.route_to(np.zeros(3), np.array([30.0, 0.0, 20.0]), [shed], ceiling=120)
    assert on.blocked is None and on.inside == (shed,)
