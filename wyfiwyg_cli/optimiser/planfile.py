"""Plan files (`*.plan.json`, format "wyfiwyg-plan" version 1) and the SHOT|PLAN input rule."""

from __future__ import annotations

import codecs
import dataclasses
import math
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base import __version__
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.optimiser.planner import PlanResult, keyframe_tolerance, missed_keyframes
from wyfiwyg_cli.shotfile.checks import found_text
from wyfiwyg_cli.shotfile.load import PLAN_FORMAT, parse_shot
from wyfiwyg_cli.shotfile.yamlmarks import Marks

FORMAT = PLAN_FORMAT


def plan_to_dict(result: PlanResult) -> dict:
    from wyfiwyg_cli.optimiser.solver import SETTINGS

    traj = result.trajectory
    shot = result.shot
    pose = traj.at_time(shot.times)
    keyframes = [
        {
            "name": k.name,
            "time_s": float(k.time),
            "hold_s": float(k.hold),
            "target": {"position": [float(x) for x in k.position], "heading": math.degrees(k.heading_rad),
                       "pitch": math.degrees(k.pitch_rad)},
            "pose": {"position": [float(x) for x in pose.position[i]],
                     "heading": float(np.degrees(pose.heading_rad[i])), "pitch": float(np.degrees(pose.pitch_rad[i]))},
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
        **({"terrain": {"path": str(shot.terrain.source), "sha256": shot.terrain.sha256}} if shot.terrain else {}),
        "keyframes": keyframes,
        "samples": traj.to_samples(),
    }


def is_plan_file(path: str | Path) -> bool:
    """A file whose JSON has "format": "wyfiwyg-plan" is a plan (a byte order mark before it or not);
    anything else is read as a shot."""
    from wyfiwyg_cli.base.fileio import read_input

    try:
        head = read_input(path, "a plan file", limit=4096).removeprefix(codecs.BOM_UTF8).lstrip()
    except InputError:  # the shot reader says why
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
    from wyfiwyg_cli.base.fileio import MAX_PLAN_BYTES, read_input
    from wyfiwyg_cli.base.textread import decode_utf8, load_json

    data = read_input(path, "a plan file", cap=MAX_PLAN_BYTES)
    return load_json(decode_utf8(data, str(path)), str(path), hint="; not a readable plan file")


def load_plan(path: str | Path) -> PlanResult:
    """A plan file, verified (plan_check) before anything may fly or be exported from it."""
    file = str(path)
    data = _read_json(path)
    if not isinstance(data, dict):
        raise InputError(f"{file}: expected a plan file's mapping, found {found_text(data)}")
    if data.get("format") != FORMAT:
        raise InputError(f"{file}: format: expected \"{FORMAT}\", found {found_text(data.get('format'))}")
    if data.get("version") != 1:
        raise InputError(f"{file}: version: expected 1, found {found_text(data.get('version'))}")
    result = _read_plan(data, file)
    # What the plan misses is said again wherever it is used (its other warnings were said when it was planned).
    tol_m, tol_deg = keyframe_tolerance(result.summary)
    result.warnings = [f"{m.words()} (the plan's tolerance {tol_m:g} m, {tol_deg:g} deg)"
                       for m in missed_keyframes(result)]
    return result


def _read_plan(data: dict, file: str, replan: bool = True, qp=None) -> PlanResult:
    from wyfiwyg_cli.optimiser.plan_check import PlanDamage, verify

    for key in ("shot", "vehicle", "summary", "samples"):
        if key not in data:
            raise InputError(f"{file}: plan file lacks the key '{key}'")
    summary = data["summary"]
    if not isinstance(summary, dict):
        raise InputError(f"{file}: summary: expected a mapping, found {type(summary).__name__}")
    try:
        shot = parse_shot(data["shot"], Marks(file=file))
        _same_ground(data, shot, file)
        shot.file = summary.get("file", file)
        traj, notes = verify(data, shot, file, replan=replan, qp=qp)
        shot.vehicle = dataclasses.replace(shot.vehicle, name=data["vehicle"].get("name", shot.vehicle.name))
    except PlanDamage as exc:
        raise PlanDamage(f"{file}: {exc.message}", exc.out_of_range) from None
    except InputError as exc:
        raise InputError(f"{file}: the plan's shot is invalid: {exc.message}") from None
    except (ValueError, TypeError, AttributeError, IndexError, KeyError, OverflowError) as exc:
        # What no check above foresaw is still the file's damage, not a crash.
        raise InputError(f"{file}: a damaged plan file: {type(exc).__name__}: {exc}") from None
    # Its warnings were reported when it was planned; the summary keeps them.
    return PlanResult(shot=shot, trajectory=traj, summary=summary, notes=notes)


def _same_ground(data: dict, shot, file: str) -> None:
    """A plan made over a terrain model is read over the same model, or not at all."""
    record = data.get("terrain")
    if shot.terrain is None:
        if record is not None:
            raise InputError(f"{file}: terrain: the plan records a terrain model its shot does not name")
        return
    if not isinstance(record, dict) or record.get("sha256") != shot.terrain.sha256:
        raise InputError(f"{file}: terrain: the terrain model {shot.terrain.source} is not the one the plan was made "
                         "on (its files changed since): plan the shot again")


def _same_model(shot, terrain: str, path) -> None:
    """--terrain given with a plan made over a model: the same model (by content), or exit 2."""
    import copy

    from wyfiwyg_cli.shotfile.load import attach_terrain

    given = copy.copy(shot)
    attach_terrain(given, terrain)
    if given.terrain.sha256 != shot.terrain.sha256:
        raise InputError(f"--terrain: {terrain} is not the terrain model the plan {path} was made on "
                         f"({shot.terrain.source}): plan its shot again with --terrain, or leave the option out")


def checked_plan_dict(result: PlanResult) -> dict:
    """The plan file of a fresh plan, verified as it will be read back (without re-planning; a value
    that is not finite here is a null there): values out of range come from the shot (exit 2), any
    other failure is the planner's (exit 1)."""
    from wyfiwyg_cli.base.errors import SolverError
    from wyfiwyg_cli.optimiser.plan_check import PlanDamage

    data = plan_to_dict(result)
    file = result.shot.file
    try:
        _read_plan(data, file, replan=False, qp=result.qp)
    except InputError as exc:
        detail = exc.message.removeprefix(f"{file}: ")
        if isinstance(exc, PlanDamage) and exc.out_of_range:
            raise InputError(f"{file}: its plan holds values out of range (from the shot's keyframes, limits "
                             f"or vehicle): {detail}") from None
        raise SolverError(f"{file}: its plan fails its own verification (a planner fault, not the "
                          f"input's): {detail}") from None
    return data


def load_shot_or_plan(path: str | Path, origin: Origin | None = None, tolerance_m: float = 0.5,
                      tolerance_deg: float = 3.0, vehicle: str | None = None,
                      origin_for: str | None = None, terrain: str | None = None) -> PlanResult:
    """A plan file is read; a shot is loaded and planned (for the profile `vehicle` when given). `origin`
    fills in a missing shot origin; `origin_for` (what needs it) makes a missing one an error before
    anything is planned. `terrain` plans a shot over that model; a plan made without one is checked over
    it; a plan made over a model is read over its own (refused when that is missing or changed), and
    `terrain` must then be that same model."""
    from wyfiwyg_cli.base.geo import require_origin
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.shotfile.load import attach_terrain, load_shot

    plan_file = is_plan_file(path)
    if plan_file:
        if vehicle is not None:
            raise InputError(f"{path}: --vehicle: a plan file is planned already (for {vehicle!r}, plan its "
                             f"shot with `wyfiwyg plan SHOT --vehicle {vehicle}`)")
        result = load_plan(path)
        shot = result.shot
    else:
        shot = load_shot(path, vehicle=vehicle, terrain=terrain)
    if origin is not None and shot.origin is not None:
        o = shot.origin
        raise InputError(f"{path}: --origin: the {'plan' if plan_file else 'shot'} has its own origin ({o.lat:.7f}, "
                         f"{o.lon:.7f}, {o.alt:g} m), which would win: drop --origin, or change the shot's origin")
    if origin is not None:
        shot.origin = origin
    if terrain is not None and shot.terrain is None:
        attach_terrain(shot, terrain)
    elif terrain is not None and plan_file:
        _same_model(shot, terrain, path)
    if origin_for is not None:
        require_origin(shot.origin, origin_for)
    if not plan_file:
        result = plan_shot(shot, tolerance_m=tolerance_m, tolerance_deg=tolerance_deg)
        checked_plan_dict(result)
    return result
