"""validate and plan give every problem and warning as a record (--json's `diagnostics`) and as GitHub
Actions annotations (--format github), coded where each is found (docs/cli.md lists the codes)."""

from __future__ import annotations

import json
import re

from tests.conftest import ROOT, run_cli

BAD = """version: 2
vehicle: mavic4
keyframes:
  - {name: a, position: [0, 0, 10], heading: 0, speed: 3}
  - {name: b, position: [20, 0, 10], heading: 0, pitch: 95}
  - {name: b, position: [20, 0, 10], heading: 0, time: 1, time: 2}
"""

# A quick shot whose plan touches the horizontal speed limit and misses its last keyframe.
FAST = """version: 2
name: fast
keyframes:
  - {name: start, position: [0, 0, 10], heading: 90, time: 0}
  - {name: far, position: [60, 0, 10], heading: 90, time: 3}
"""


def test_validate_json_gives_each_problem_with_its_code_and_place(tmp_path):
    shot = tmp_path / "bad.yaml"
    shot.write_text(BAD)
    result = run_cli("validate", shot, "--json")
    assert result.exit_code == 2
    data = json.loads(result.stdout)
    assert len(data["problems"]) == len(data["diagnostics"])  # the documented key stays beside
    found = {(d["code"], d["line"], d["key"]) for d in data["diagnostics"]}
    assert ("unknown-profile", 2, "vehicle") in found
    assert ("unknown-key", 4, "keyframes[0] (a).speed") in found
    assert ("invalid-value", 5, "keyframes[1] (b).pitch") in found
    assert ("duplicate-key", 6, "keyframes[2] (b).time") in found
    for d, line in zip(data["diagnostics"], data["problems"], strict=True):
        assert d["severity"] == "error" and d["file"] == str(shot)
        assert line == f"{d['file']}:{d['line']}:{d['column']}: {d['key']}: {d['message']}"


def test_a_yaml_error_and_a_note_are_coded_too(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("version: 2\nkeyframes: [\n")
    d = json.loads(run_cli("validate", broken, "--json").stdout)["diagnostics"]
    assert [x["code"] for x in d] == ["yaml-syntax"] and d[0]["line"] >= 2
    typo = tmp_path / "typo.yaml"
    typo.write_text(FAST.replace("heading: 90, time: 0", "heading: 720, time: 0"))
    d = json.loads(run_cli("validate", typo, "--json").stdout)["diagnostics"]
    assert [(x["code"], x["severity"], x["line"]) for x in d] == [("keyframe-unreachable", "warning", 5),
                                                                    ("heading-turns", "note", 4)]


def test_validate_format_github_annotates_the_lines(tmp_path):
    shot = tmp_path / "bad.yaml"
    shot.write_text(BAD)
    result = run_cli("validate", shot, "--format", "github")
    assert result.exit_code == 2
    lines = result.stdout.splitlines()
    assert f"::error file={shot},line=2,col=10,title=unknown-profile::vehicle: expected a profile name" in lines[0]
    assert all(re.match(r"::error file=[^,]+,line=\d+,col=\d+,title=[a-z0-9-]+::", line) for line in lines)
    assert run_cli("validate", shot, "--format", "github", "--json").exit_code == 2
    assert run_cli("validate", shot, "--format", "sarif").exit_code == 2


def test_plan_json_and_github_give_the_warnings_at_their_keyframes(cwd):
    (cwd / "fast.yaml").write_text(FAST)
    data = json.loads(run_cli("plan", "fast.yaml", "--json").stdout)
    assert data["warnings"]  # the documented strings stay
    codes = [(d["code"], d["severity"], d["line"], d["key"]) for d in data["diagnostics"]]
    assert ("keyframe-missed", "warning", 5, "keyframes[1] (far)") in codes
    assert any(c[0] == "limit-touched" and c[2] is None for c in codes)
    assert [d["message"] for d in data["diagnostics"]] == data["warnings"]
    github = run_cli("plan", "fast.yaml", "--format", "github").stdout.splitlines()
    assert "::warning file=fast.yaml,line=5,col=5,title=keyframe-missed::keyframes[1] (far) missed by" in "\n".join(
        github)
    assert run_cli("plan", "fast.yaml", "-o", "-", "--format", "github").exit_code == 2
    strict = json.loads(run_cli("plan", "fast.yaml", "--json", "--strict").stdout)
    assert strict["diagnostics"][-1]["code"] == "keyframe-missed-strict"


def test_annotations_escape_what_would_end_their_fields():
    from wyfiwyg_cli.base.diagnostics import Diagnostic

    d = Diagnostic("invalid-value", "warning", "100% of\nit: here", file="a,b:c.yaml", line=3, column=1, key="k")
    assert d.github() == "::warning file=a%2Cb%3Ac.yaml,line=3,col=1,title=invalid-value::k: 100%25 of%0Ait: here"
    assert Diagnostic("flat-ground", "note", "x").github() == "::notice title=flat-ground::x"


def test_every_code_is_registered_and_documented():
    from wyfiwyg_cli.base.diagnostics import CODES

    used = set()
    for path in (ROOT / "wyfiwyg_cli").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        used |= set(re.findall(r'code(?:: str)? ?= ?"([a-z0-9-]+)"', text))
        used |= set(re.findall(r'(?:Coded|Diagnostic)\(\s*"([a-z0-9-]+)"', text))
        used |= set(re.findall(r'^    code = "([a-z0-9-]+)"', text, re.M))
        used |= set(re.findall(r'file_error\([^)]*?"([a-z0-9-]+)"', text))
    assert used == set(CODES)
    cli = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    table = dict(re.findall(r"^\| `([a-z0-9-]+)` \| (error|warning|note) \|", cli, re.M))
    assert table == {code: severity for code, (severity, _) in CODES.items()}


def test_coded_warnings_survive_a_batchs_worker_processes():
    import pickle

    from wyfiwyg_cli.base.diagnostics import Coded

    text = pickle.loads(pickle.dumps(Coded("limit-touched", "limit touched: x", ("limits",))))
    assert (text, text.code, text.path) == ("limit touched: x", "limit-touched", ("limits",))


def test_a_shot_over_the_budget_is_coded_too_large(tmp_path):
    shot = tmp_path / "long.yaml"
    shot.write_text(FAST.replace("time: 3}", "time: 90000}").replace("[60, 0, 10]", "[600, 0, 10]"))
    d = json.loads(run_cli("validate", shot, "--json").stdout)["diagnostics"]
    assert [x["code"] for x in d] == ["too-large"] and d[0]["file"] == str(shot)


def test_every_warning_of_the_bundled_shots_carries_its_code():
    from tests.conftest import BUNDLED, planned
    from wyfiwyg_cli.base.diagnostics import CODES, Coded

    for shot in BUNDLED:
        for text in planned(shot.stem).warnings:
            assert isinstance(text, Coded) and text.code in CODES, (shot.stem, text)
