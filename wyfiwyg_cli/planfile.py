"""Plan files (`*.plan.json`, format "wyfiwyg-plan" version 1) and the SHOT|PLAN input rule."""

from __future__ import annotations

import codecs
import dataclasses
import math
from pathlib import Path

import numpy as np

from wyfiwyg_cli import __version__
from wyfiwyg_cli.errors import InputError
from wyfiwyg_cli.planner import PlanResult
from wyfiwyg_cli.shot import Origin, found_text, parse_shot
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
    """A file whose JSON has "format": "wyfiwyg-plan" is a plan (a byte order mark before it or not);
    anything else is read as a shot."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096).removeprefix(codecs.BOM_UTF8).lstrip()
    except OSError:
        return False
    if not head.startswith(b"{"):
        return False
    if f'"format": "{FORMAT}"'.encode() in head:
        return True
    try:
        data = _read_json(path)
    except InputError:
        return False
    return isinstance(data, dict) and data.get("format") == FORMAT


def _read_json(path: str | Path) -> object:
    from wyfiwyg_cli.textread import decode_utf8, load_json

    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return load_json(decode_utf8(data, str(path)), str(path), hint="; not a readable plan file")


def load_plan(path: str | Path) -> PlanResult:
    file = str(path)
    data = _read_json(path)
    if not isinstance(data, dict):
        raise InputError(f"{file}: expected a plan file's mapping, found {found_text(data)}")
    if data.get("format") != FORMAT:
        raise InputError(f"{file}: format: expected \"{FORMAT}\", found {found_text(data.get('format'))}")
    if data.get("version") != 1:
        raise InputError(f"{file}: version: expected 1, found {found_text(data.get('version'))}")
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
    # Its warnings were reported when it was planned; the summary keeps them. This run has none.
    return PlanResult(shot=shot, trajectory=traj, summary=data["summary"])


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
                      tolerance_deg: float = 3.0, vehicle: str | None = None,
                      origin_for: str | None = None) -> PlanResult:
    """A plan file is read; a shot is loaded and planned (for the profile `vehicle` when given). `origin`
    fills in a missing shot origin; `origin_for` (what needs it) makes a missing one an error before
    anything is planned."""
    from wyfiwyg_cli.geo import require_origin
    from wyfiwyg_cli.planner import plan_shot
    from wyfiwyg_cli.shot import load_shot

    plan_file = is_plan_file(path)
    if plan_file:
        if vehicle is not None:
            raise InputError(f"{path}: --vehicle: a plan file is planned already (for {vehicle!r}, plan its "
                             f"shot with `wyfiwyg plan SHOT --vehicle {vehicle}`)")
        result = load_plan(path)
        shot = result.shot
    else:
        shot = load_shot(path, vehicle=vehicle)
    if origin is not None and shot.origin is None:
        shot.origin = origin
    if origin_for is not None:
        require_origin(shot.origin, origin_for)
    if not plan_file:
        result = plan_shot(shot, tolerance_m=tolerance_m, tolerance_deg=tolerance_deg)
    return result
