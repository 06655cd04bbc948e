"""The README's commands run as written on a fresh clone: each ```sh and ```python block, in a scratch
folder holding the bundled shots, unless an HTML comment before it says why not (`<!-- skip: … -->`,
or `<!-- needs: PROGRAM -->`, run when PROGRAM is installed). What they leave behind is git-ignored."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BLOCK = re.compile(r"(?:<!-- (skip|needs): ([^>]*?) -->\n)?```(sh|python)\n(.*?)```", re.S)
BIN = Path(sys.executable).parent


def _blocks():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for m in BLOCK.finditer(text):
        kind, reason, lang, code = m.groups()
        line = text.count("\n", 0, m.start(3)) + 1
        yield pytest.param(kind, reason, lang, code, id=f"README.md:{line}")


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    folder = tmp_path_factory.mktemp("clone")
    shutil.copytree(ROOT / "shots", folder / "shots")
    return folder


@pytest.mark.parametrize(("kind", "reason", "lang", "code"), list(_blocks()))
def test_readme_block_runs_as_written(scratch, kind, reason, lang, code):
    if kind == "skip":
        pytest.skip(reason)
    if kind == "needs" and shutil.which(reason) is None:
        pytest.skip(f"needs {reason}")
    if not (BIN / "wyfiwyg").exists():
        pytest.skip("the wyfiwyg console script is not installed beside this Python")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "MPLBACKEND": "Agg"}
    command = ["bash", "-e", "-o", "pipefail", "-c", code] if lang == "sh" else [sys.executable, "-c", code]
    done = subprocess.run(command, cwd=scratch, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Traceback" not in done.stderr


def test_what_the_readme_commands_leave_is_ignored_by_git(scratch):
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and a clone")
    left = sorted(str(p.relative_to(scratch)) for p in scratch.rglob("*")
                  if p.is_file() and p.parts[len(scratch.parts)] != "shots")
    assert left, "the README blocks ran first (same module) and wrote files"
    done = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "--no-index", "--verbose", "--non-matching",
                           *left], capture_output=True, text=True)
    not_ignored = [ln.split("\t")[1] for ln in done.stdout.splitlines() if ln.startswith("::")]
    assert not not_ignored
