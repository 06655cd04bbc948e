"""The documented Python API (docs/python.md): one entry point per concern from the package itself,
imported only when first used, and 0.2.0's module paths kept for one release with a warning."""

from __future__ import annotations

import subprocess
import sys

import pytest

import wyfiwyg_cli


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-W", "always::DeprecationWarning", "-c", code], capture_output=True,
                          text=True, timeout=120)


def test_entry_points_are_the_modules_own():
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.optimiser.timing import optimize_times
    from wyfiwyg_cli.shotfile.load import load_shot

    assert (wyfiwyg_cli.load_shot, wyfiwyg_cli.plan_shot, wyfiwyg_cli.optimize_times) == (
        load_shot, plan_shot, optimize_times)
    for name in wyfiwyg_cli.__all__:
        assert getattr(wyfiwyg_cli, name) is not None
    with pytest.raises(AttributeError):
        wyfiwyg_cli.no_such_thing  # noqa: B018


def test_the_package_and_the_cli_load_no_solver_or_numpy_until_asked():
    done = _run("import sys, wyfiwyg_cli, wyfiwyg_cli.cli\n"
                "heavy = [m for m in ('numpy', 'scipy', 'osqp', 'wyfiwyg_cli.optimiser.planner') if m in sys.modules]\n"
                "assert not heavy, heavy\n"
                "wyfiwyg_cli.plan_shot\n"
                "assert 'wyfiwyg_cli.optimiser.planner' in sys.modules")
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize(("old", "name"), [("shot", "load_shot"), ("planner", "plan_shot"),
                                           ("timing", "optimize_times")])
def test_the_0_2_0_paths_still_work_with_a_deprecation_warning(old, name):
    done = _run(f"from wyfiwyg_cli.{old} import {name}\nimport wyfiwyg_cli\n"
                f"assert {name} is getattr(wyfiwyg_cli, {name!r})")
    assert done.returncode == 0, done.stderr
    assert "DeprecationWarning" in done.stderr and f"from wyfiwyg_cli import {name}" in done.stderr


def test_the_old_shot_module_keeps_its_public_names():
    done = _run("from wyfiwyg_cli.shot import (Origin, Shot, Keyframe, SceneObject, Problems, parse_shot,"
                " polygon_halfplanes, unwrap_headings, look_at_angles, DEFAULT_WEIGHTS, TOP_KEYS)")
    assert done.returncode == 0, done.stderr
