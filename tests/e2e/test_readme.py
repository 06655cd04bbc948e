"""The commands of the README and of docs/*.md run as written on a fresh clone: each ```sh and ```python
block, in a scratch folder holding the bundled shots (one folder per document, its blocks in order),
unless an HTML comment before it says why not (`<!-- skip: … -->`, or `<!-- needs: PROGRAM -->`, run
when PROGRAM is installed). Output shown for illustration is fenced as ```text or ```console, which
does not run. What the blocks leave behind is git-ignored."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tests.conftest import ROOT

DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# A fence opens a line (indented inside a list item, perhaps) and closes at the same indentation.
FENCE = re.compile(r"^([ \t]*)```([\w+-]*)[ \t]*\n(.*?)^\1```[ \t]*$", re.S | re.M)
MARK = re.compile(r"<!-- (skip|needs): ([^>]*?) -->[ \t]*\n[ \t]*\Z")
RUN = ("sh", "python")
# Shell and Python under another name would never run: a block of commands is ```sh or ```python.
UNRUN_ALIASES = ("bash", "shell", "zsh", "py", "python3")
BIN = Path(sys.executable).parent


def _name(doc: Path) -> str:
    return doc.relative_to(ROOT).as_posix()


def _fences(doc: Path):
    text = doc.read_text(encoding="utf-8")
    for m in FENCE.finditer(text):
        indent, lang, code = m.groups()
        mark = MARK.search(text, 0, m.start())
        kind, reason = mark.groups() if mark else (None, None)
        line = text.count("\n", 0, m.start()) + 1
        yield lang, kind, reason, textwrap.dedent(code), line


def _blocks():
    for doc in DOCUMENTS:
        for lang, kind, reason, code, line in _fences(doc):
            if lang in RUN:
                # Whole commands in subprocesses: among the longest tests.
                yield pytest.param(_name(doc), kind, reason, lang, code, id=f"{_name(doc)}:{line}",
                                   marks=pytest.mark.slow)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    """The scratch folder of a document, made with the bundled shots on its first block."""
    folders: dict[str, Path] = {}

    def folder(doc: str) -> Path:
        if doc not in folders:
            folders[doc] = tmp_path_factory.mktemp("clone")
            shutil.copytree(ROOT / "shots", folders[doc] / "shots")
        return folders[doc]

    folder.made = folders
    return folder


@pytest.mark.parametrize(("doc", "kind", "reason", "lang", "code"), list(_blocks()))
def test_documented_block_runs_as_written(scratch, doc, kind, reason, lang, code):
    if kind == "skip":
        pytest.skip(reason)
    if kind == "needs" and shutil.which(reason) is None:
        pytest.skip(f"needs {reason}")
    if not (BIN / "wyfiwyg").exists():
        pytest.skip("the wyfiwyg console script is not installed beside this Python")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "MPLBACKEND": "Agg"}
    command = ["bash", "-e", "-o", "pipefail", "-c", code] if lang == "sh" else [sys.executable, "-c", code]
    done = subprocess.run(command, cwd=scratch(doc), env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Traceback" not in done.stderr


def test_the_readme_and_the_pages_of_docs_are_read():
    with_blocks = {param.values[0] for param in _blocks()}
    assert {"README.md", "docs/cli.md", "docs/shot-format.md", "docs/autopilots.md"} <= with_blocks


@pytest.mark.parametrize("doc", [pytest.param(d, id=_name(d)) for d in DOCUMENTS])
def test_commands_are_fenced_as_blocks_that_run(doc):
    """Commands fenced as ```bash or ```shell would be skipped silently; illustrations are ```text or
    ```console, and every mark stands right before a block that runs."""
    for lang, kind, _reason, _code, line in _fences(doc):
        assert lang not in UNRUN_ALIASES, f"{_name(doc)}:{line}: ```{lang}: fence commands as ```sh or ```python"
        assert kind is None or lang in RUN, f"{_name(doc)}:{line}: a skip/needs mark before a ```{lang} block"


def test_what_the_documented_commands_leave_is_ignored_by_git(scratch):
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and a clone")
    left = sorted(str(p.relative_to(folder)) for folder in scratch.made.values() for p in folder.rglob("*")
                  if p.is_file() and p.parts[len(folder.parts)] != "shots")
    assert left, "the documented blocks ran first (same module) and wrote files"
    done = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "--no-index", "--verbose", "--non-matching",
                           *left], capture_output=True, text=True)
    not_ignored = [ln.split("\t")[1] for ln in done.stdout.splitlines() if ln.startswith("::")]
    assert not not_ignored
