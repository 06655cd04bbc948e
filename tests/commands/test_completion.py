"""Shell completion (typer's --install-completion / --show-completion): shot and plan files, profile names."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from tests.conftest import run_cli

WYFIWYG = Path(sys.executable).parent / "wyfiwyg"


def _files(cwd):
    for name in ("a.yaml", "b.yml", "a.plan.json", "notes.txt", ".hidden.yaml"):
        (cwd / name).write_text("")
    (cwd / "shots").mkdir()
    (cwd / "shots" / "orbit.yaml").write_text("")


def test_shot_files_complete_with_their_folders(cwd):
    from wyfiwyg_cli.commands._common import complete_shot, complete_shot_or_plan

    _files(cwd)
    assert complete_shot("") == ["a.yaml", "b.yml", "shots/"]
    assert complete_shot("a") == ["a.yaml"]
    assert complete_shot(".") == [".hidden.yaml"]
    assert complete_shot("shots/o") == ["shots/orbit.yaml"]
    assert complete_shot_or_plan("a") == ["a.plan.json", "a.yaml"]
    assert complete_shot("nowhere/") == []


def test_profile_names_complete_the_users_too(cwd):
    from wyfiwyg_cli.commands._common import complete_profile

    folder = Path(os.environ["XDG_CONFIG_HOME"]) / "wyfiwyg" / "vehicles"
    folder.mkdir(parents=True)
    (folder / "slowpoke.yaml").write_text("max_horizontal_speed: 3\n")
    assert complete_profile("") == ["default", "bebop2", "mavic3", "inspire3", "sitl-copter", "px4-sih", "slowpoke"]
    assert complete_profile("s") == ["sitl-copter", "slowpoke"]
    (cwd / "my.yaml").write_text("")
    assert complete_profile("./m") == ["./my.yaml"]
    assert complete_profile("m") == ["mavic3"]
    assert complete_profile("my") == ["my.yaml"]  # no profile begins so: the files do


def _complete(words: str, cwd) -> list[str]:
    env = {**os.environ, "_WYFIWYG_COMPLETE": "complete_bash", "COMP_WORDS": words,
           "COMP_CWORD": str(len(words.split()) - (0 if words.endswith(" ") else 1))}
    done = subprocess.run([WYFIWYG], env=env, cwd=cwd, capture_output=True, text=True, timeout=60, check=False)
    return done.stdout.split()


def test_the_shell_asks_and_is_answered(cwd):
    _files(cwd)
    assert _complete("wyfiwyg validate ", cwd) == ["a.yaml", "b.yml", "shots/"]
    assert _complete("wyfiwyg preview a", cwd) == ["a.plan.json", "a.yaml"]
    assert _complete("wyfiwyg plan a.yaml --vehicle ma", cwd) == ["mavic3"]
    assert _complete("wyfiwyg profiles --show b", cwd) == ["bebop2"]


def test_completion_is_installable():
    assert {"--install-completion", "--show-completion"} <= set(run_cli("--help").stdout.split())
    shown = subprocess.run([WYFIWYG, "--show-completion", "bash"], capture_output=True, text=True, timeout=60,
                           check=False)
    assert shown.returncode == 0 and "_WYFIWYG_COMPLETE=complete_bash" in shown.stdout


def test_completing_loads_no_numpy():
    code = ("import sys; from wyfiwyg_cli.commands._common import complete_profile, complete_shot; "
            "complete_profile(''); complete_shot(''); assert 'numpy' not in sys.modules, 'numpy'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
