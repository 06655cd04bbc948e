"""Plan files (`*.plan.json`, format "wyfiwyg-plan" version 1) and the SHOT|PLAN input rule."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from wyfiwyg_cli import __version__
from wyfiwyg_cli.errors import InputError
from wyfiwyg_cli.planner import PlanResult
from wyfiwyg_cli.shot import Origin, parse_shot
from wyfiwyg_cli.trajectory import Trajectory
from wyfiwyg_cli.yamlmarks import Marks

FORMAT = "wyfiwyg-plan"


def plan_to_dict(result: PlanResult) -> dict:
    from wyfiwyg_cli.solver import SETTINGS

    traj = result.trajectory
    shot = result.shot
    pose = traj.at_time(shot.times)
    keyframes = [
        {
            "name": k.name,
            "time_s": float(k.time),
            "hold_s": float(k.hold),
            "target": {"position": [float(x) for x in k.position], "heading": math.degrees(k.heading),
                       "pitch": math.degrees(k.pitch)},
            "pose": {"position": [float(x) for x in pose.position[i]],
                     "heading": float(np.degrees(pose.heading[i])), "pitch": float(np.degrees(pose.pitch[i]))},
        }
        for i, k in enumerate(shot.keyframes)
    ]
    return {
        "format": FORMAT,
        "version": 1,
        "generator": {"tool": "wyfiwyg", "version": __version__, "solver": "osqp", "solver_settings": SETTINGS},
        "shot": shot.to_dict(),
        "vehicle": {"name": shot.vehicle.name, **shot.vehicle.to_file_dict()},
        "summary": result.summary,
        "keyframes": keyframes,
        "samples": traj.to_samples(),
    }


def is_plan_file(path: str | Path) -> bool:
    """A file whose JSON has "format": "wyfiwyg-plan" is a plan; anything else is read as a shot."""
    from wyfiwyg_cli.fileio import MAX_PLAN_BYTES, read_input

    try:
        head = read_input(path, "a plan file", limit=4096).lstrip()
    except InputError:  # the shot reader says why
        return False
    if not head.startswith(b"{"):
        return False
    if f'"format": "{FORMAT}"'.encode() in head:
        return True
    try:
        data = json.loads(read_input(path, "a plan file", cap=MAX_PLAN_BYTES).decode("utf-8"))
    except (InputError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(data, dict) and data.get("format") == FORMAT


def load_plan(path: str | Path) -> PlanResult:
    from wyfiwyg_cli.fileio import MAX_PLAN_BYTES, read_input

    file = str(path)
    try:
        data = json.loads(read_input(path, "a plan file", cap=MAX_PLAN_BYTES).decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"{file}: not a readable plan file: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputError(f"{file}: format: expected \"{FORMAT}\", found {data.get('format')!r}")
    if data.get("version") != 1:
        raise InputError(f"{file}: version: expected 1, found {data.get('version')!r}")
    try:
        shot = parse_shot(data["shot"], Marks(file=file))
        shot.file = data["summary"].get("file", file)
        shot.vehicle = dataclasses.replace(shot.vehicle, name=data["vehicle"].get("name", shot.vehicle.name))
        _check_samples(data["samples"], file)
        traj = Trajectory.from_samples(data["samples"], shot.vehicle.mass, shot.vehicle.yaw_inertia,
                                       shot.times, [k.name for k in shot.keyframes])
    except KeyError as exc:
        raise InputError(f"{file}: plan file lacks the key {exc}") from None
    except (ValueError, TypeError, AttributeError, IndexError) as exc:
        raise InputError(f"{file}: a damaged plan file: {type(exc).__name__}: {exc}") from None
    except InputError as exc:
        raise InputError(f"{file}: the plan's shot is invalid: {exc.message}") from None
    return PlanResult(shot=shot, trajectory=traj, summary=data["summary"], warnings=data["summary"].get("warnings", []))


def _check_samples(samples, file: str) -> None:
    """Columns of equal length (two stages at least) of finite numbers, increasing times."""
    if not isinstance(samples, dict):
        raise InputError(f"{file}: samples: expected a mapping of columns, found {type(samples).__name__}")
    lengths = {k: len(v) if isinstance(v, list) else -1 for k, v in samples.items()}
    n = lengths.get("t", -1)
    bad = [k for k, m in lengths.items() if m != n]
    if n < 2 or bad:
        raise InputError(f"{file}: samples: expected columns of one length (at least 2 entries), found "
                         + ", ".join(f"{k}: {m if m >= 0 else 'not a list'}" for k, m in lengths.items()
                                     if k in bad or k == "t"))
    try:
        t = np.asarray(samples["t"], dtype=float)
        finite = all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in samples.values())
    except (TypeError, ValueError):
        finite = False
    if not finite or np.any(np.diff(t) <= 0):
        raise InputError(f"{file}: samples: expected finite numbers and increasing times")


def load_shot_or_plan(path: str | Path, origin: Origin | None = None, tolerance_m: float = 0.5,
                      tolerance_deg: float = 3.0, vehicle: str | None = None) -> PlanResult:
    """A plan file is read; a shot is loaded and planned (for the profile `vehicle` when given). `origin`
    fills in a missing shot origin."""
    from wyfiwyg_cli.planner import plan_shot
    from wyfiwyg_cli.shot import load_shot

    if is_plan_file(path):
        if vehicle is not None:
            raise InputError(f"{path}: --vehicle: a plan file is planned already (for {vehicle!r}, plan its "
                             f"shot with `wyfiwyg plan SHOT --vehicle {vehicle}`)")
        result = load_plan(path)
    else:
        result = plan_shot(load_shot(path, vehicle=vehicle), tolerance_m=tolerance_m, tolerance_deg=tolerance_deg)
    if origin is not None and result.shot.origin is None:
        result.shot.origin = origin
    return result
