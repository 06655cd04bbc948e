"""`wyfiwyg watch` as a user runs it: a real process watching a real file, edited on disk; Ctrl-C ends it
with 130 and no traceback, whatever it was doing."""

from __future__ import annotations

import json
import os
import queue
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import urllib.request
from pathlib import Path

import pytest

from tests.conftest import ROOT, SHOTS_DIR, run_cli
from tests.watch.test_watch import BROKEN

WAIT_S = 60  # for a hang only: the watcher answers a save in well under a second


class Watcher:
    """`wyfiwyg watch ARGS` in a session of its own; its stdout and stderr lines in queues."""

    def __init__(self, cwd: Path, *args):
        self.proc = subprocess.Popen([sys.executable, "-m", "wyfiwyg_cli", "watch", *map(str, args)], cwd=cwd,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
        self.lines = {"out": queue.Queue(), "err": queue.Queue()}
        self.seen = {"out": [], "err": []}
        self.readers = [threading.Thread(target=lambda s=stream, q=self.lines[name]: [q.put(x) for x in s], daemon=True)
                        for name, stream in (("out", self.proc.stdout), ("err", self.proc.stderr))]
        for reader in self.readers:
            reader.start()

    def wait_for(self, stream: str, pattern: str) -> str:
        while True:
            try:
                line = self.lines[stream].get(timeout=WAIT_S)
            except queue.Empty:
                pytest.fail(f"no line matching {pattern!r} on std{stream}; saw {self.seen[stream]}")
            self.seen[stream].append(line)
            if re.search(pattern, line):
                return line

    def interrupt(self, sig=signal.SIGINT) -> tuple[int, str]:
        os.killpg(self.proc.pid, sig)
        code = self.proc.wait(timeout=WAIT_S)
        for reader in self.readers:
            reader.join(timeout=WAIT_S)
        rest = [self.lines["err"].get() for _ in range(self.lines["err"].qsize())]
        return code, "".join(self.seen["err"] + rest)

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()


@pytest.fixture
def shot(tmp_path) -> Path:
    path = tmp_path / "r.yaml"
    shutil.copy(SHOTS_DIR / "reveal.yaml", path)
    return path


def test_no_serve_prints_the_table_on_every_save_and_the_errors_of_a_broken_one(shot):
    w = Watcher(shot.parent, shot.name, "--no-serve")
    try:
        w.wait_for("out", r"^church reveal  20\.0 ")
        shot.write_text(shot.read_text().replace("church reveal", "edited reveal").replace("time: 20", "time: 24"))
        w.wait_for("out", r"^edited reveal  24\.0 ")
        shot.write_text(BROKEN)
        w.wait_for("err", r"^error: r\.yaml:5:1: invalid YAML")
        shutil.copy(SHOTS_DIR / "reveal.yaml", shot)  # still watching after the broken save
        w.wait_for("out", r"^church reveal  20\.0 ")
        code, err = w.interrupt()
    finally:
        w.kill()
    assert code == 130 and "interrupted (Ctrl-C)" in err and "Traceback" not in err


def test_ctrl_c_ends_the_server_with_a_page_connected(shot):
    w = Watcher(shot.parent, shot.name, "--port", 0)
    try:
        url = re.search(r"http://127\.0\.0\.1:\d+/", w.wait_for("err", "^serving ")).group(0)
        w.wait_for("err", r"^r\.yaml: planned at ")
        with urllib.request.urlopen(url + "events", timeout=WAIT_S) as events:  # a page's stream, left open
            assert json.loads(events.readline().decode()[len("data: "):])["status"] == "ok"
            code, err = w.interrupt()
    finally:
        w.kill()
    assert code == 130 and "interrupted (Ctrl-C)" in err and "Traceback" not in err


def test_a_port_in_use_is_said_and_nothing_is_watched(shot):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = run_cli("watch", shot, "--port", port)
    assert result.exit_code == 1
    assert f"error: --port {port}: cannot serve on 127.0.0.1:{port}" in result.stderr


@pytest.mark.parametrize("path", ["-", "no/such/folder/x.yaml"])
def test_what_cannot_be_watched_is_exit_2(path):
    result = run_cli("watch", path, "--no-serve")
    assert result.exit_code == 2 and "watch watches files" in result.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupt_while_a_long_shot_plans_ends_it_at_once(tmp_path, sig):
    from tests.base.test_interrupts import long_shot

    long_shot(tmp_path / "long.yaml")
    w = Watcher(tmp_path, "long.yaml", "--port", 0, "--optimize-time")
    try:
        w.wait_for("err", "^serving ")  # the first plan (a second or two) is under way
        code, err = w.interrupt(sig)
    finally:
        w.kill()
    assert (code, "interrupted (Ctrl-C)" in err, "terminated (SIGTERM)" in err) == (
        (130, True, False) if sig == signal.SIGINT else (143, False, True))
    assert "Traceback" not in err
