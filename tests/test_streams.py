"""Unix conventions for the streams a command reads and writes: a reader that stops early (`| head`) is
a normal end (exit 141, nothing printed)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("args", [["profiles"], ["fly", "shots/reveal.yaml", "--dry-run"]])
def test_a_closed_stdout_pipe_ends_quietly_with_141(args):
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before the first line: every write to stdout fails
    try:
        proc = subprocess.run([sys.executable, "-m", "wyfiwyg_cli", *args], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=120)
    finally:
        os.close(write_end)
    assert proc.returncode == 141, proc.stderr
    assert "error" not in proc.stderr and "BrokenPipe" not in proc.stderr and "Exception" not in proc.stderr
