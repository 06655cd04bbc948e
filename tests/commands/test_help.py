"""Help reads like a man page: value names (FILE, N, SECONDS), bare flags, whole one-line summaries."""

from __future__ import annotations

import re

import pytest

from tests.conftest import run_cli
from wyfiwyg_cli.cli import COMMANDS

PYTHON_TYPES = re.compile(r"<(bool|str|int|float|path|list|text|integer)\b|list\[|\{[^}\s]*\}")


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_command_help_names_values_not_python_types(command):
    result = run_cli(command, "--help")
    assert result.exit_code == 0
    text = result.stdout
    assert not PYTHON_TYPES.search(text), PYTHON_TYPES.search(text).group(0)
    usage = text.splitlines()[0]
    assert usage.startswith(f"Usage: wyfiwyg {command} [OPTIONS]")
    assert "..." not in usage.replace("...", "", 1), usage  # SHOT..., never SHOT......
    arguments = usage.split("[OPTIONS]")[1]
    assert arguments == arguments.upper(), usage  # SHOT|PLAN, not {source}
    assert "x>=" not in text and "<=x" not in text
    assert "docs/cli.md" in text


def test_plan_help_shows_flags_bare_and_values_named():
    text = run_cli("plan", "--help").stdout
    assert re.search(r"^\s+--strict\s+Exit 3", text, re.M)
    assert re.search(r"-o, --out FILE\b", text)
    assert re.search(r"--jobs N\b", text)
    assert "Usage: wyfiwyg plan [OPTIONS] SHOT...\n" in text


def test_top_level_lists_each_command_on_one_whole_line():
    text = run_cli("--help").stdout
    section = text.split("Commands:\n")[1].split("\n\n")[0].splitlines()
    assert [line.split()[0] for line in section] == list(COMMANDS)
    for line in section:
        summary = line.split(None, 1)[1]
        assert summary.endswith(".") and not summary.endswith("..."), line
