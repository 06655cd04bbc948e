"""The docs' tables and option lists against the code they describe, both ways: a drift fails here."""

from __future__ import annotations

import re

from tests.conftest import ROOT

CLI = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
README = (ROOT / "README.md").read_text(encoding="utf-8")
SHOT_FORMAT = (ROOT / "docs" / "shot-format.md").read_text(encoding="utf-8")


def _commands():
    import typer.main

    from wyfiwyg_cli.cli import app

    return typer.main.get_command(app).commands


def _sections() -> dict[str, str]:
    parts = re.split(r"^### (\S+)\n", CLI, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def _documented_options(section: str) -> list[list[str]]:
    """Per bullet that documents options (`- \\`-o\\`, \\`--out FILE\\`: ...`), the option names it gives."""
    rows = []
    for head in re.findall(r"^- ((?:`-[^`]+`(?:, | or |/| \(or )?)+)", section, re.M):
        rows.append([span.split()[0] for span in re.findall(r"`(-[^`]+)`", head)])
    return rows


def test_every_documented_option_exists_with_the_short_form_the_docs_give():
    sections = _sections()
    for name, command in _commands().items():
        params = {opt: p for p in command.params for opt in p.opts + p.secondary_opts}
        for row in _documented_options(sections[name]):
            for opt in row:
                assert opt in params, f"docs/cli.md documents {name} {opt}, which {name} does not take"
            # One bullet, one option: `-o`, `--out-dir DIR` says -o is --out-dir's.
            owners = {params[o].name for o in row if not o.startswith("--no-") and o in params}
            assert len(owners) <= 1 or all(o.startswith("--") for o in row), f"{name}: {row} are different options"


def _code_table(text: str) -> set[int]:
    """The codes of an exit-code table (`| 130, 143 | ...` gives two)."""
    block = text.split("| code | meaning |", 1)[1].split("\n\n", 1)[0]
    return {int(c) for row in re.findall(r"^\| ([\d, ]+) \|", block, re.M) for c in row.split(",")}


def test_the_exit_code_tables_list_every_code_the_cli_exits_with():
    import signal

    from wyfiwyg_cli.base import errors
    from wyfiwyg_cli.base.interrupt import Terminated, exit_code
    from wyfiwyg_cli.commands._common import STDOUT_CLOSED

    codes = {0} | {cls.exit_code for cls in (errors.WyfiwygError, errors.InputError, errors.ResultError)}
    codes |= {exit_code(KeyboardInterrupt()), exit_code(Terminated(signal.SIGTERM)), STDOUT_CLOSED}
    assert _code_table(CLI) == codes
    assert _code_table(README) == codes


def test_the_profile_tables_list_the_built_in_profiles():
    from wyfiwyg_cli.shotfile.vehicle import PROFILES

    table = SHOT_FORMAT.split("| profile | what |", 1)[1].split("\n\n", 1)[0]
    assert re.findall(r"^\| `([\w-]+)` \|", table, re.M) == list(PROFILES)
    readme_line = next(line for line in README.splitlines() if line.startswith("vehicle:"))
    assert set(PROFILES) <= set(re.findall(r"[\w-]+", readme_line)), "README's vehicle: line names every profile"


_UNITS = {"_m": ("m",), "_deg": ("deg",), "_mps3": ("m/s3",), "_dps3": ("deg/s3",), "_s": ("s", "ms")}


def test_every_column_of_plans_table_with_a_unit_names_it():
    from wyfiwyg_cli.commands.plan import TABLE_COLUMNS

    for header, key, _ in TABLE_COLUMNS:
        suffix = next((s for s in _UNITS if key.endswith(s)), None)
        if key in ("horizontal", "ascent", "descent"):
            assert header.endswith(" m/s"), header
        elif suffix:
            assert header.rsplit(" ", 1)[-1] in _UNITS[suffix], f"{header} ({key}) has no unit"
        else:
            assert key in ("name", "stages", "max_force_use"), f"{key}: which unit?"
