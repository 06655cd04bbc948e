"""docs/ is the contract: what the code knows is documented there, and the examples there work."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import planned

ROOT = Path(__file__).resolve().parent.parent
SHOT_FORMAT = (ROOT / "docs" / "shot-format.md").read_text(encoding="utf-8")
CLI = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")


def _code_words(text: str) -> set[str]:
    """The names inside `code spans`: `{lat, lon, alt}` documents lat, lon and alt."""
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    return {w for span in re.findall(r"`([^`]+)`", text) for w in re.findall(r"[A-Za-z_][\w-]*", span)}


def _schema_keys(node, out: set[str]) -> set[str]:
    if isinstance(node, dict):
        for key, value in node.get("properties", {}).items():
            out.add(key)
            _schema_keys(value, out)
        for value in node.values():
            if isinstance(value, (dict, list)):
                _schema_keys(value, out)
    elif isinstance(node, list):
        for value in node:
            _schema_keys(value, out)
    return out


def test_every_key_of_a_shot_file_is_documented():
    from wyfiwyg_cli import shot, vehicle
    from wyfiwyg_cli.schema import shot_schema

    keys = _schema_keys(shot_schema(), set()) | set(shot.TOP_KEYS) | set(shot.KEYFRAME_KEYS) | set(vehicle.FILE_KEYS)
    missing = sorted(keys - _code_words(SHOT_FORMAT))
    assert not missing


def _yaml_blocks():
    for doc in sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]:
        text = doc.read_text(encoding="utf-8")
        for i, block in enumerate(re.findall(r"```yaml\n(.*?)```", text, re.S)):
            if "keyframes" in block:
                yield pytest.param(doc.name, block, id=f"{doc.name}-{i}")


@pytest.mark.parametrize(("doc", "block"), list(_yaml_blocks()))
def test_every_yaml_example_is_a_valid_shot(doc, block):
    from wyfiwyg_cli.shot import load_shot

    load_shot(f"{doc}.yaml", text=block)


def _sections() -> dict[str, str]:
    parts = re.split(r"^### (\S+)\n", CLI, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def test_every_command_and_option_is_documented():
    import typer.main

    from wyfiwyg_cli.cli import app

    root = typer.main.get_command(app)
    sections = _sections()
    assert set(root.commands) <= set(sections), set(root.commands) - set(sections)
    for opt in (o for p in root.params for o in p.opts if o not in ("-h", "--help")):
        assert f"`{opt}" in CLI, opt
    for name, command in root.commands.items():
        text = sections[name]
        assert f"`wyfiwyg {name}" in text
        for param in command.params:
            for opt in param.opts + param.secondary_opts:
                if opt.startswith("-") and opt not in ("-h", "--help"):
                    assert re.search(rf"`{re.escape(opt)}[` ]", text), f"{name} {opt}"


def test_every_summary_key_and_plan_file_column_is_documented():
    from wyfiwyg_cli.planfile import plan_to_dict

    plan = plan_to_dict(planned("reveal"))
    keys = set(plan) | set(plan["summary"]) | set(plan["samples"]) | set(plan["generator"]) | {"output"}
    keys |= set(plan["keyframes"][0])
    missing = sorted(keys - _code_words(CLI))
    assert not missing


def test_the_exit_codes_are_the_documented_ones():
    from wyfiwyg_cli import errors

    table = dict(re.findall(r"^\| (\d) \| (.*) \|$", CLI, re.M))
    assert {errors.InputError.exit_code, errors.ResultError.exit_code, errors.SolverError.exit_code} <= {
        int(c) for c in table}
    assert "bad input" in table[str(errors.InputError.exit_code)]
    assert "misses" in table[str(errors.ResultError.exit_code)]


def test_docs_are_linked_from_the_readme_and_the_code():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "docs/shot-format.md" in readme and "docs/cli.md" in readme
    assert "shared/spec" not in (ROOT / "wyfiwyg_cli" / "shot.py").read_text(encoding="utf-8")
