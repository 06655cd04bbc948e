"""Unix conventions for what a command reads and writes: `-` is stdout (or stdin), a symlink is written
through, a device, FIFO or folder is no output file, outputs never collide with each other or an input,
inputs are regular files within a size cap, and a reader that stops early (`| head`) is a normal end."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT, SHOTS_DIR, run_cli

REVEAL = SHOTS_DIR / "reveal.yaml"
COAST = SHOTS_DIR / "uneven_coast.yaml"


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("args", [["profiles"], ["fly", "shots/reveal.yaml", "--dry-run"], ["plan", "--help"]])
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


def test_plan_to_stdout_with_its_table_on_stderr(cwd):
    r = run_cli("plan", REVEAL, "-o", "-")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["format"] == "wyfiwyg-plan"
    assert "pos err m" in r.stderr and "wrote" not in r.stderr
    assert list(cwd.iterdir()) == []
    r = run_cli("plan", REVEAL, "-o", "-", "--json")
    assert r.exit_code == 2 and "both would be written to stdout" in r.stderr


@pytest.mark.slow
def test_export_to_stdout_reads_a_plan_from_stdin(cwd):
    plan = run_cli("plan", REVEAL, "-o", "-").stdout
    from typer.testing import CliRunner

    from wyfiwyg_cli.cli import app

    r = CliRunner().invoke(app, ["export", "-", "--format", "wpl", "-o", "-", "--accept-timing"], input=plan)
    assert r.exit_code == 0, r.stderr
    assert r.stdout.startswith("QGC WPL 110") and list(cwd.iterdir()) == []


def test_a_symlink_is_written_through(cwd):
    (cwd / "plans").mkdir()
    (cwd / "plans" / "real.plan.json").write_text("old\n")
    (cwd / "link.plan.json").symlink_to("plans/real.plan.json")
    r = run_cli("plan", REVEAL, "-o", "link.plan.json")
    assert r.exit_code == 0, r.stderr
    assert (cwd / "link.plan.json").is_symlink()
    assert json.loads((cwd / "plans" / "real.plan.json").read_text())["format"] == "wyfiwyg-plan"
    assert sorted(p.name for p in (cwd / "plans").iterdir()) == ["real.plan.json"]  # no temporary left


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_an_output_that_is_not_a_file_is_exit_2(cwd, kind):
    target = {"fifo": cwd / "pipe", "device": Path("/dev/null"), "folder": cwd}[kind]
    if kind == "fifo":
        os.mkfifo(target)
    for args in (["plan", REVEAL, "-o", target], ["export", REVEAL, "--format", "wpl", "-o", target]):
        r = run_cli(*args)
        assert r.exit_code == 2, r.stderr
        assert "not a regular file" in r.stderr or "is a directory" in r.stderr


def test_optimize_time_outputs_may_not_collide(cwd):
    (cwd / "shot.yaml").write_text(COAST.read_text())
    r = run_cli("optimize-time", "shot.yaml", "-o", "out.plan.json")  # the shot and its plan: one file
    assert r.exit_code == 2 and "would both be written to out.plan.json" in r.stderr
    r = run_cli("optimize-time", "shot.yaml", "-o", "shot.yaml")
    assert r.exit_code == 2 and "would overwrite the input" in r.stderr
    assert sorted(p.name for p in cwd.iterdir()) == ["shot.yaml"]


def test_optimize_time_reports_relative_paths(cwd):
    r = run_cli("optimize-time", COAST, "--keep-duration", "--max-iter", "2")
    assert r.exit_code == 0, r.stderr
    assert "wrote uneven_coast.retimed.yaml" in r.stderr and "wrote uneven_coast.retimed.plan.json" in r.stderr


def test_preview_takes_a_folder_only_as_out_dir(cwd):
    plan = run_cli("plan", REVEAL, "-o", "r.plan.json")
    assert plan.exit_code == 0
    assert run_cli("preview", "r.plan.json", "-o", "foo.png").exit_code == 2
    r = run_cli("preview", "r.plan.json", "--out-dir", "foo.png")
    assert r.exit_code == 2 and "looks like a file name" in r.stderr
    assert sorted(p.name for p in cwd.iterdir()) == ["r.plan.json"]


@pytest.mark.parametrize("command", ["validate", "plan", "export"])
@pytest.mark.parametrize("source", ["/dev/zero", "/dev/urandom", "fifo"])
def test_an_input_that_is_not_a_regular_file_is_exit_2_without_a_read(cwd, command, source):
    if source == "fifo":  # no writer: opening it to read would wait for ever
        os.mkfifo(cwd / "fifo")
    extra = ["--format", "wpl"] if command == "export" else []
    r = run_cli(command, source, *extra)
    assert r.exit_code == 2 and "not a regular file" in r.stderr, r.stderr


def test_inputs_larger_than_the_cap_are_exit_2(cwd):
    from wyfiwyg_cli.base.fileio import MAX_INPUT_BYTES

    big = cwd / "big.yaml"
    big.write_text(REVEAL.read_text() + "#" * MAX_INPUT_BYTES)
    r = run_cli("validate", big)
    assert r.exit_code == 2 and "larger than 4 MiB" in r.stderr


def test_a_shot_from_stdin():
    from typer.testing import CliRunner

    from wyfiwyg_cli.cli import app

    r = CliRunner().invoke(app, ["validate", "-"], input=REVEAL.read_text())
    assert r.exit_code == 0 and "ok" in r.stdout
