"""Hostile input through the real CLI. Whatever a file holds, a command ends with exit 0, 2 or 3 (never
1, which is for runtime failures), no traceback or internal error, nothing but our own output on
stdout (--json output parses), and outputs untouched when it fails.

The corpus is a table, CASES: one Case per hostile input, its files made by code (no big files in
the repository). Add a case by adding a row. The hypothesis tests below draw hostile values into
valid files; `make adversarial` runs them with many more examples (WYFIWYG_ADVERSARIAL_PROFILE=nightly).
"""

from __future__ import annotations

import copy
import functools
import json
import math
import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import run_cli

settings.register_profile("adversarial", max_examples=20, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
settings.register_profile("adversarial-nightly", parent=settings.get_profile("adversarial"), max_examples=1000,
                          derandomize=False)
PROFILE = settings.get_profile("adversarial-nightly" if os.environ.get("WYFIWYG_ADVERSARIAL_PROFILE") == "nightly"
                               else "adversarial")
HANG_S = 120  # generous: a bound for hangs, never a timing assertion
SENTINEL = b"an older output that a failed run must leave as it was\n"

SHOT = """version: 1
name: hostile
keyframes:
  - {position: [0, 0, 10], heading: 0, pitch: 0}
  - {position: [20, 0, 10], heading: 90, pitch: -10}
"""


def shot(top: str = "", k2: str = "heading: 90, pitch: -10", position: str = "[20, 0, 10]") -> str:
    """SHOT with `top` lines before the keyframes and the second keyframe's keys replaced."""
    return ("version: 1\nname: hostile\n" + top + "keyframes:\n  - {position: [0, 0, 10], heading: 0, pitch: 0}\n"
            f"  - {{position: {position}, {k2}}}\n")


def polygon(points: list[tuple[float, float]]) -> str:
    return "[" + ", ".join(f"[{x:.3f}, {y:.3f}]" for x, y in points) + "]"


def star(turns: int, sides: int) -> str:
    """A regular polygon that goes round `turns` times (2 of 5 sides: a pentagram)."""
    return polygon([(100 * math.sin(2 * math.pi * turns * i / sides), 100 * math.cos(2 * math.pi * turns * i / sides))
                    for i in range(sides)])


def octagon_twice() -> str:
    angles = [2 * math.pi * i / 8 + 0.1 * (i >= 8) for i in range(16)]  # the second round a little turned
    return polygon([(100 * math.cos(a), 100 * math.sin(a)) for a in angles])


def csv(rows: list[tuple], header: str = "t,east,north,up,heading,pitch") -> str:
    return header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n"


def earth_studio(frames: str) -> str:
    return '{"frameRate": 30, "numFrames": 2, "cameraFrames": ' + frames + "}"


def plan_file(tmp: Path) -> bytes:
    """A real plan file of SHOT (planned once per test directory)."""
    (tmp / "_good.yaml").write_text(SHOT)
    assert run_cli("plan", tmp / "_good.yaml", "-o", tmp / "_good.plan.json").exit_code == 0
    return (tmp / "_good.plan.json").read_bytes()


DEEP = 100_000
BIG_INT = "9" * 5000


@dataclass
class Case:
    name: str
    files: dict[str, str | bytes | Callable[[Path], str | bytes]]
    argv: list[str]
    exit: int
    stderr: tuple[str, ...] = ()  # each must appear in stderr
    stdout: tuple[str, ...] = ()  # each must appear in stdout
    outputs: tuple[str, ...] = ()  # made beforehand: a failed run must leave their bytes alone
    gone: tuple[str, ...] = field(default=())  # must not exist afterwards


CASES = [
    # Solver complaints and bounds that stop them: weights far beyond any use are exit 2 naming the key.
    Case("huge weight", {"w.yaml": shot("weights: {position: 1e20}\n")},
         ["plan", "w.yaml", "--json", "-o", "w.plan.json"], 2, ("w.yaml:3:", "weights.position", "at most 1e+06"),
         outputs=("w.plan.json",)),
    Case("no smoothness", {"w.yaml": shot("weights: {smoothness: 0}\n")}, ["validate", "w.yaml"], 2,
         ("weights.smoothness",)),
    Case("huge keyframe weight", {"w.yaml": shot(k2="heading: 90, weight: 1e9")}, ["validate", "w.yaml"], 2,
         ("keyframes[1] (k2).weight",)),
    # Numbers Python cannot read or the planner cannot use.
    Case("5000-digit time", {"i.yaml": shot(k2=f"heading: 90, time: {BIG_INT}")}, ["validate", "i.yaml"], 2,
         ("i.yaml:5:", "keyframes[1] (k2).time", "5000 digits")),
    Case("5000-digit Earth Studio number", {"es.json": earth_studio(
        '[{"position": {"x": ' + BIG_INT + ', "y": 0, "z": 0}, "rotation": {"x": 0, "y": 0, "z": 0}}]')},
         ["import-flight", "es.json", "-o", "es.yaml"], 2, ("es.json:1:", "5000 digits"), outputs=("es.yaml",)),
    Case("time 1e308", {"t.yaml": shot(k2="heading: 90, time: 1e308")}, ["plan", "t.yaml"], 2,
         ("keyframes[1] (k2).time", "at most 100000 s"), gone=("t.plan.json",)),
    Case("hold 1e308", {"t.yaml": shot(k2="heading: 90, hold: 1e308")}, ["validate", "t.yaml"], 2,
         ("keyframes[1] (k2).hold",)),
    Case("position 1e308", {"t.yaml": shot(position="[1e308, 0, 10]")}, ["plan", "t.yaml", "--json"], 2,
         ("keyframes[1] (k2).position[0]", "100000 m")),
    Case("position 1e300 in a fence",
         {"t.yaml": shot("limits: {fence: [[-1e300, -1e300], [1e300, -1e300], [0, 1e300]]}\n")},
         ["validate", "t.yaml"], 2, ("limits.fence[0][0]",)),
    Case("a key of 1000 characters is not printed", {"t.yaml": shot("x" * 1000 + ": 1\n")}, ["validate", "t.yaml"], 2,
         ("unknown key '" + "x" * 57 + "...' (known keys",)),
    Case("300-digit integer is not printed", {"t.yaml": shot(k2="heading: 90, hold: " + "9" * 90)},
         ["validate", "t.yaml"], 2, ("found 1e+90",)),
    # Values of the wrong kind where a name is expected.
    Case("vehicle base a mapping", {"v.yaml": shot("vehicle: {base: {base: default}}\n")}, ["validate", "v.yaml"], 2,
         ("vehicle.base", "found a mapping")),
    Case("vehicle base a list", {"v.yaml": shot("vehicle: {base: [default]}\n")}, ["plan", "v.yaml"], 2,
         ("vehicle.base",)),
    # Nesting deeper than a reader follows.
    Case("deep plan JSON", {"d.plan.json": '{"format": "wyfiwyg-plan", "x": ' + "[" * DEEP + "]" * DEEP + "}"},
         ["export", "d.plan.json", "--format", "csv", "-o", "d.csv"], 2, ("d.plan.json:1:1", "nested too deeply"),
         outputs=("d.csv",)),
    Case("deep Earth Studio JSON", {"d.json": '{"cameraFrames": ' + "[" * DEEP + "]" * DEEP + "}"},
         ["import-flight", "d.json", "-o", "d.yaml"], 2, ("nested too deeply",), outputs=("d.yaml",)),
    Case("deep YAML", {"d.yaml": "version: 1\nkeyframes: " + "[" * DEEP + "]" * DEEP + "\n"}, ["validate", "d.yaml"], 2,
         ("nested too deeply",)),
    # Options.
    Case("connect timeout nan", {"s.yaml": SHOT}, ["fly", "s.yaml", "--dry-run", "--connect-timeout", "nan"], 2,
         ("--ready-timeout",)),
    Case("connect timeout negative", {"s.yaml": SHOT}, ["fly", "s.yaml", "--dry-run", "--ready-timeout", "-1"], 2,
         ("--ready-timeout",)),
    Case("import --start nan", {"r.csv": csv([(0, 0, 0, 10, 0, 0), (1, 1, 0, 10, 0, 0)])},
         ["import-flight", "r.csv", "--start", "nan", "-o", "r.yaml"], 2, ("--start: expected seconds",),
         outputs=("r.yaml",)),
    # One bad file in a batch never stops the others.
    Case("validate batch", {"a.yaml": SHOT, "i.yaml": shot(k2=f"heading: 90, time: {BIG_INT}"), "b.yaml": SHOT},
         ["validate", "a.yaml", "i.yaml", "b.yaml"], 2, ("2 of 3 shots valid",), ("a.yaml: ok", "b.yaml: ok")),
    Case("validate batch --json", {"a.yaml": SHOT, "i.yaml": shot(k2=f"heading: 90, time: {BIG_INT}"), "b.yaml": SHOT},
         ["validate", "--json", "a.yaml", "i.yaml", "b.yaml"], 2, stdout=('"b.yaml"',)),
    Case("plan batch", {"a.yaml": SHOT, "w.yaml": shot("weights: {position: 1e20}\n")},
         ["plan", "a.yaml", "w.yaml", "--json", "--jobs", "1"], 2, ("weights.position",), ('"a.yaml"', '"w.yaml"')),
    # Fences that cross themselves.
    Case("pentagram fence", {"f.yaml": shot(f"limits: {{fence: {star(2, 5)}}}\n", position="[1, 0, 10]")},
         ["validate", "f.yaml"], 2, ("limits.fence", "crosses itself", "fence[")),
    Case("octagon wound twice", {"f.yaml": shot(f"limits: {{fence: {octagon_twice()}}}\n", position="[1, 0, 10]")},
         ["plan", "f.yaml"], 2, ("crosses itself",)),
    # validate takes only what plan takes.
    Case("720000 stages", {"l.yaml": shot(k2="heading: 90, time: 36000")}, ["validate", "l.yaml"], 2,
         ("stages",)),
    Case("max_thrust below hover", {"h.yaml": shot("vehicle: {max_thrust: 5}\n")}, ["validate", "h.yaml"], 2,
         ("hover thrust",)),
    Case("look_at the position", {"l.yaml": shot(k2="look_at: [20, 0, 10]")}, ["validate", "l.yaml"], 2,
         ("keyframes[1] (k2).look_at", "no direction")),
    # `key: ~` is the key left out, for every optional key.
    Case("null sections", {"n.yaml": shot("timing: ~\nlimits: ~\nweights: ~\ncamera: ~\norigin: ~\nscene: ~\n")},
         ["validate", "n.yaml"], 0, stdout=("n.yaml: ok",)),
    Case("null keyframe keys", {"n.yaml": shot(k2="heading: 90, hold: ~, time: ~, weight: ~")},
         ["validate", "n.yaml"], 0),
    Case("null required key", {"n.yaml": "version: 1\nkeyframes: ~\n"}, ["validate", "n.yaml"], 2, ("keyframes",)),
    # Encodings.
    Case("bad UTF-8 byte", {"u.yaml": SHOT.encode() + b"# caf\xe9\n"}, ["validate", "u.yaml"], 2,
         ("u.yaml:6:6: expected UTF-8 text, found the byte 0xe9",)),
    Case("bad UTF-8 byte in a CSV", {"u.csv": b"t,east,north,up,heading,pitch\n0,0,0,10,0,0\n1,\xff,0,10,0,0\n"},
         ["import-flight", "u.csv", "--format", "csv", "-o", "u.yaml"], 2, ("u.csv:3:3:",), outputs=("u.yaml",)),
    Case("plan file with a BOM", {"b.plan.json": lambda tmp: b"\xef\xbb\xbf" + plan_file(tmp)},
         ["export", "b.plan.json", "--format", "csv", "-o", "b.csv"], 0),
    # Recordings: what import-flight writes, plan takes.
    Case("recording beyond 100 km", {"r.csv": csv([(0, 0, 0, 10, 0, 0), (1, 1e300, 0, 10, 0, 0), (2, 2, 0, 10, 0, 0),
                                                   (3, 3, 0, 10, 0, 0)])},
         ["import-flight", "r.csv", "-o", "r.yaml"], 0, ("farther than 100 km",)),
    Case("recording with a 5000-digit number", {"r.csv": csv([(0, 0, 0, 10, 0, 0), (1, BIG_INT, 0, 10, 0, 0),
                                                              (2, 2, 0, 10, 0, 0), (3, 3, 0, 10, 0, 0)])},
         ["import-flight", "r.csv", "-o", "r.yaml"], 0),
    Case("recording times 1e300", {"r.csv": csv([(0, 0, 0, 10, 0, 0), (1e300, 1, 0, 10, 0, 0)])},
         ["import-flight", "r.csv", "-o", "r.yaml"], 2, outputs=("r.yaml",)),
]


def _make(tmp: Path, case: Case) -> dict[str, bytes]:
    for name, content in case.files.items():
        data = content(tmp) if callable(content) else content
        (tmp / name).write_bytes(data.encode() if isinstance(data, str) else data)
    for name in case.outputs:
        (tmp / name).write_bytes(SENTINEL)
    return {name: SENTINEL for name in case.outputs}


def check(result, argv: list[str], expected_exit: int | None = None) -> None:
    """What holds for every input: an exit code of the contract, no internal error, parseable JSON."""
    assert result.exit_code in (0, 2, 3), (result.exit_code, result.stderr)
    if expected_exit is not None:
        assert result.exit_code == expected_exit, result.stderr
    assert "internal error" not in result.stderr and "Traceback" not in result.stderr
    assert "Warning:" not in result.stderr, result.stderr  # a library's warning with its source line
    if "--json" in argv and result.stdout.strip():
        json.loads(result.stdout)


@pytest.mark.timeout(HANG_S)
@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_hostile_input(case: Case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = _make(tmp_path, case)
    result = run_cli(*case.argv)
    check(result, case.argv, case.exit)
    for text in case.stderr:
        assert text in result.stderr, result.stderr
    for text in case.stdout:
        assert text in result.stdout, result.stdout
    if result.exit_code != 0:
        for name, data in before.items():
            assert (tmp_path / name).read_bytes() == data, f"{name} changed by a failed run"
    for name in case.gone:
        assert not (tmp_path / name).exists()


def test_imported_shots_are_plannable(tmp_path, monkeypatch):
    """The shot import-flight writes from a recording longer than its stage count (IMPORT_STAGES) at the default
    timing.dt passes validate, which runs plan's pre-checks."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.csv").write_text(csv([(i, i % 40, 0, 10, 0, 0) for i in range(0, 7001, 10)]))
    result = run_cli("import-flight", "r.csv", "-o", "r.yaml", "--interval", "50")
    check(result, [], 0)
    assert "timing.dt is 0.234 s, not 0.05 s" in result.stderr
    check(run_cli("validate", "r.yaml"), [], 0)


# --------------------------------------------------------------------------------------------------
# Where stdout purity needs a real process: C code printing through file descriptor 1.


def _run(code: str, tmp: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=tmp, capture_output=True, text=True, timeout=HANG_S)


def test_what_native_code_prints_never_reaches_stdout(tmp_path):
    """printf from C (as OSQP prints its setup errors) is captured, through a pipe's C buffer too."""
    proc = _run("import ctypes\n"
                "from wyfiwyg_cli.base.interrupt import native_output\n"
                "with native_output() as printed:\n"
                "    ctypes.CDLL(None).printf(b'ERROR in LDL_factor: non-convex\\n')\n"
                "print('ours', repr(printed[0]))\n", tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "ours 'ERROR in LDL_factor: non-convex\\n'\n"
    assert proc.stderr == ""


def test_plan_json_stdout_is_json_alone(tmp_path):
    (tmp_path / "a.yaml").write_text(SHOT)
    (tmp_path / "w.yaml").write_text(shot("weights: {position: 1e20}\n"))
    proc = _run("from wyfiwyg_cli.__main__ import run; import sys; "
                "sys.argv = ['wyfiwyg', 'plan', 'a.yaml', 'w.yaml', '--json', '--jobs', '2']; run()", tmp_path)
    assert proc.returncode == 2, proc.stderr
    listing = json.loads(proc.stdout)
    assert [r["file"] for r in listing] == ["a.yaml", "w.yaml"]


# --------------------------------------------------------------------------------------------------
# Hostile values drawn into valid files.

huge_ints = st.integers(min_value=10 ** 15, max_value=10 ** 400).flatmap(lambda n: st.sampled_from([n, -n]))
hostile_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10, 10), huge_ints,
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e308, -1e308, 5e-324, 1e20, -0.0]),
    st.text(max_size=20), st.sampled_from(["default", "rest", "cw", "~", "1e3", "nan", ".inf", "0x10"]),
)
hostile_values = st.recursive(
    hostile_scalars,
    lambda children: st.one_of(st.lists(children, max_size=4),
                               st.dictionaries(st.sampled_from(["base", "lat", "size", "x", "center", "0"]),
                                               children, max_size=3)),
    max_leaves=8,
)
TOP_PATHS = ["version", "name", "origin", "vehicle", "limits", "timing", "weights", "camera", "scene",
             ("origin", "lat"), ("origin", "alt"), ("vehicle", "base"), ("vehicle", "mass"), ("vehicle", "max_thrust"),
             ("vehicle", "gimbal_pitch_range"), ("limits", "fence"), ("limits", "max_distance"),
             ("limits", "min_altitude"), ("timing", "dt"), ("timing", "start"), ("weights", "position"),
             ("weights", "smoothness"), ("camera", "hfov"), ("scene", 0)]
KEYFRAME_KEYS = ["position", "heading", "pitch", "look_at", "time", "turn", "hold", "weight", "name"]
shot_places = st.one_of(st.sampled_from(TOP_PATHS),
                        st.tuples(st.just("keyframes"), st.integers(0, 1), st.sampled_from(KEYFRAME_KEYS)))


def _base_shot() -> dict:
    return {"version": 1, "name": "h", "origin": {"lat": 47.0, "lon": 8.0, "alt": 400.0},
            "vehicle": {"base": "default", "mass": 1.5}, "limits": {"max_altitude": 100.0},
            "timing": {"dt": 0.1}, "weights": {"position": 1000.0}, "camera": {"hfov": 80.0},
            "scene": [{"point": [0.0, 0.0, 0.0]}],
            "keyframes": [{"position": [0.0, 0.0, 10.0], "heading": 0.0, "pitch": 0.0},
                          {"position": [10.0, 0.0, 10.0], "heading": 45.0, "pitch": -10.0, "time": 4.0}]}


def _put(doc: dict, path, value) -> dict:
    path = path if isinstance(path, tuple) else (path,)
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


def _dump(doc) -> str:
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


@pytest.mark.timeout(HANG_S * 4)
@PROFILE
@given(where=shot_places, value=hostile_values)
def test_hostile_shot_values(tmp_path_factory, where, value):
    tmp = tmp_path_factory.mktemp("hostile")
    (tmp / "s.yaml").write_text(_dump(_put(_base_shot(), where, value)))
    result = run_cli("validate", "--json", tmp / "s.yaml")
    check(result, ["--json"])
    report = json.loads(result.stdout)
    if report["valid"] and report["duration_s"] <= 30:  # cheap to plan: it must plan as validate promised
        out = tmp / "s.plan.json"
        out.write_bytes(SENTINEL)
        planned = run_cli("plan", tmp / "s.yaml", "-o", out, "--json")
        check(planned, ["--json"])
        assert planned.exit_code != 2, planned.stderr  # validate's ok means plan takes the input
        if planned.exit_code not in (0, 3):
            assert out.read_bytes() == SENTINEL


@pytest.mark.timeout(HANG_S * 4)
@PROFILE
@given(text=st.one_of(
    st.text(alphabet=st.characters(codec="utf-8"), max_size=60),
    st.lists(st.sampled_from(["[", "{", "]", "}", ": ", "- ", "&a ", "*a", "!!python/object ", "\n", "key",
                              "9" * 50, "1e999", "'", '"', "\t", "\ufeff"]), max_size=30).map("".join),
))
def test_hostile_yaml_text(tmp_path_factory, text):
    tmp = tmp_path_factory.mktemp("yaml")
    (tmp / "s.yaml").write_text(SHOT + text)
    check(run_cli("validate", "--json", tmp / "s.yaml"), ["--json"])


@pytest.mark.timeout(HANG_S * 4)
@PROFILE
@given(frame=st.integers(0, 1), part=st.sampled_from(["position", "rotation"]), axis=st.sampled_from("xyz"),
       value=hostile_values)
def test_hostile_earth_studio_values(tmp_path_factory, frame, part, axis, value):
    tmp = tmp_path_factory.mktemp("es")
    r = 6371010.0 + 100
    doc = {"frameRate": 1, "numFrames": 3, "cameraFrames": [
        {"position": {"x": r, "y": 0.0, "z": 0.0}, "rotation": {"x": 90.0, "y": 0.0, "z": 90.0}},
        {"position": {"x": r, "y": 20.0, "z": 0.0}, "rotation": {"x": 90.0, "y": 0.0, "z": 90.0}},
        {"position": {"x": r, "y": 40.0, "z": 0.0}, "rotation": {"x": 90.0, "y": 0.0, "z": 90.0}}]}
    doc["cameraFrames"][frame][part][axis] = value
    (tmp / "es.json").write_text(json.dumps(doc))
    out = tmp / "es.yaml"
    out.write_bytes(SENTINEL)
    result = run_cli("import-flight", tmp / "es.json", "-o", out, "--json")
    check(result, ["--json"])
    if result.exit_code != 0:
        assert out.read_bytes() == SENTINEL
    else:
        check(run_cli("validate", out), [], 0)


@functools.cache
def _plan_dict() -> dict:
    from wyfiwyg_cli.optimiser.planfile import plan_to_dict
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.shotfile.load import load_shot

    return json.loads(json.dumps(plan_to_dict(plan_shot(load_shot("hostile.yaml", text=_dump(_base_shot()))))))


@pytest.mark.timeout(HANG_S * 4)
@PROFILE
@given(where=shot_places, value=hostile_values)
def test_hostile_values_in_a_plan_files_shot(tmp_path_factory, where, value):
    tmp = tmp_path_factory.mktemp("plan")
    doc = copy.deepcopy(_plan_dict())
    _put(doc["shot"], where, value)
    (tmp / "p.plan.json").write_text(json.dumps(doc))
    out = tmp / "p.csv"
    out.write_bytes(SENTINEL)
    result = run_cli("export", tmp / "p.plan.json", "--format", "csv", "-o", out)
    check(result, [])
    if result.exit_code != 0:
        assert out.read_bytes() == SENTINEL


csv_cells = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), huge_ints.map(str),
                      st.sampled_from(["", "x", "1e999", "-1e308", "nan", "1_000", "0x10", " ", '"1"', "1,2"]),
                      st.text(max_size=8))


@pytest.mark.timeout(HANG_S * 4)
@PROFILE
@given(row=st.integers(0, 3), column=st.integers(0, 5), cell=csv_cells)
def test_hostile_csv_cells(tmp_path_factory, row, column, cell):
    tmp = tmp_path_factory.mktemp("csv")
    rows = [[i * 2, i * 3, 0, 10, 10 * i, -5] for i in range(4)]
    rows[row][column] = cell
    (tmp / "r.csv").write_text(csv([tuple(r) for r in rows]))
    out = tmp / "r.yaml"
    out.write_bytes(SENTINEL)
    result = run_cli("import-flight", tmp / "r.csv", "--format", "csv", "-o", out, "--json")
    check(result, ["--json"])
    if result.exit_code != 0:
        assert out.read_bytes() == SENTINEL
    else:
        check(run_cli("validate", out), [], 0)
