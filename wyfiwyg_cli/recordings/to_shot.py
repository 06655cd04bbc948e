"""A recording becomes a shot: keyframes sampled every S seconds (or where the motion bends most),
times kept, `turn` where the camera turned more than half a circle, limits that contain the flight,
and YAML text that says where it came from. Planning the shot keeps the positions and smooths only
the dynamics, the paper's virtual-flight mode."""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base import __version__
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.recordings.track import Recording
from wyfiwyg_cli.shotfile.load import unwrap_headings
from wyfiwyg_cli.shotfile.polygons import POLYGON_SIDES
from wyfiwyg_cli.shotfile.types import DEFAULT_LIMITS, DEFAULT_TIMING, DEFAULT_WEIGHTS, Timing
from wyfiwyg_cli.shotfile.vehicle import PROFILES

# Regulatory ceiling in most countries (EU open category, US Part 107), the shot format's default.
CEILING = DEFAULT_LIMITS["max_altitude"]
ALTITUDE_MARGIN = 5.0  # m of room above the highest sample when the recording went above the ceiling
DISTANCE_MARGIN = 5.0  # m
# --tight: keyframe positions weigh this many times the default against smoothness.
TIGHT_FACTOR = 10.0
# --adaptive picks samples until linear interpolation is this close everywhere (in units of these scales).
ADAPTIVE_POSITION_SCALE = 0.5  # m, the default keyframe tolerance
ADAPTIVE_ANGLE_SCALE = math.radians(3.0)
ADAPTIVE_STOP = 0.1  # 5 cm, 0.3 deg
# A camera turn of a full circle or more between two keyframes needs keyframes in between.
MAX_TURN_PER_SEGMENT = math.radians(300.0)
REST_SPEED = 0.5  # m/s: slower than this over the first/last second, the shot starts/ends at rest
# More keyframes than this (10 h at 1 s) is no shot: most likely the times are not seconds.
MAX_KEYFRAMES = 36000
# Keyframe times are written to the millisecond; keep them this much farther apart than the minimum gap.
TIME_ROUNDING = 1e-3
MAX_DT = 1.0  # the shot format's largest timing.dt
# Stages of an imported shot at most: the bench's largest plan (seconds, under a GiB), well inside
# what `plan` takes without --force-large.
IMPORT_STAGES = 30_000


@dataclass
class ImportOptions:
    interval: float = 1.0  # s
    adaptive: bool = False
    tight: bool = False
    vehicle: str | None = None  # a profile name; None: a plan's own vehicle, or "default"
    name: str | None = None


@dataclass
class ImportedShot:
    text: str  # the shot file
    summary: dict
    warnings: list[str] = field(default_factory=list)


def check_options(opts: ImportOptions) -> None:
    gap = Timing().min_gap
    if not (math.isfinite(opts.interval) and opts.interval >= gap):
        raise InputError(
            f"--interval: expected at least {gap:g} s (the shot format's minimum gap between "
            f"keyframe times), found {opts.interval:g}"
        )
    if opts.vehicle is not None and opts.vehicle not in PROFILES:
        raise InputError(
            f"--vehicle: expected a profile name ({', '.join(PROFILES)}), found {opts.vehicle!r}"
        )


def plan_dt(rec: Recording) -> float:
    """The shot's timing.dt: the default, or coarser for a recording longer than IMPORT_STAGES stages
    at the default (1500 s), so that the shot written is one `plan` takes within its budget."""
    dt = DEFAULT_TIMING["dt"]
    duration = float(rec.t[-1]) if rec.timed else 0.0
    if duration / dt <= IMPORT_STAGES:
        return dt
    dt = math.ceil(duration / IMPORT_STAGES * 1000) / 1000
    if dt > MAX_DT:
        raise InputError(
            f"{rec.file}: the recording lasts {duration:.6g} s: more than {IMPORT_STAGES} stages even at "
            f"timing.dt {MAX_DT:g} s; import a part of it with --start/--end"
        )
    return dt


def keyframe_times(rec: Recording, interval: float, adaptive: bool, dt: float = DEFAULT_TIMING["dt"]) -> np.ndarray:
    """Recording times of the keyframes: a fixed grid, or the samples where the motion bends most
    with as many keyframes as the grid would have; gap edges and both ends always."""
    gap = Timing(dt=dt).min_gap + TIME_ROUNDING
    interval = max(interval, gap)
    end = float(rec.t[-1])
    if end / interval > MAX_KEYFRAMES:
        raise InputError(
            f"{rec.file}: the recording lasts {end:.6g} s, {end / interval:.3g} keyframes every "
            f"{interval:g} s (at most {MAX_KEYFRAMES}): are its times in seconds? Else choose a longer "
            "--interval or --start/--end"
        )
    edges = sorted({0.0, end, *[x for g in rec.gaps for x in g]})
    grid = np.arange(0.0, end, interval)
    inside = np.zeros(len(grid), bool)
    for a, b in rec.gaps:
        inside |= (grid > a) & (grid < b)
    grid = grid[~inside]
    if adaptive:
        chosen = _bends(rec, np.searchsorted(rec.t, edges), len(grid) + 1, gap)
        return rec.t[chosen]
    return _spaced(np.array(edges), grid, gap)


def _spaced(must: np.ndarray, optional: np.ndarray, gap: float) -> np.ndarray:
    """`must` times and those of `optional` at least `gap` from every kept time."""
    times = np.union1d(must, optional)
    is_must = np.isin(times, must)
    kept: list[float] = []
    for t, m in zip(times, is_must, strict=True):  # one pass over keyframes, not samples
        if kept and t - kept[-1] < gap:
            if not m:
                continue
            kept.pop()
        kept.append(float(t))
    return np.array(kept)


def _bends(rec: Recording, must: np.ndarray, budget: int, gap: float) -> np.ndarray:
    """Greedy refinement: split the segment whose linear interpolation misses the recording most
    (position and angles, each in units of its tolerance) at its worst sample."""
    feats = np.column_stack(
        [
            rec.position / ADAPTIVE_POSITION_SCALE,
            rec.heading_rad / ADAPTIVE_ANGLE_SCALE,
            rec.pitch_rad / ADAPTIVE_ANGLE_SCALE,
        ]
    )
    t = rec.t
    heap: list[tuple[float, int, int, int]] = []

    def push(a: int, b: int) -> None:
        if b - a < 2:
            return
        ts = t[a + 1 : b]
        w = ((ts - t[a]) / (t[b] - t[a]))[:, None]
        d = feats[a + 1 : b] - (feats[a] + w * (feats[b] - feats[a]))
        err = np.maximum(np.linalg.norm(d[:, :3], axis=1), np.abs(d[:, 3:]).max(axis=1))
        err[(ts - t[a] < gap) | (t[b] - ts < gap)] = 0.0
        k = int(np.argmax(err))
        if err[k] > ADAPTIVE_STOP:
            heapq.heappush(heap, (-float(err[k]), a, b, a + 1 + k))

    chosen = sorted(set(int(i) for i in must))
    for a, b in zip(chosen, chosen[1:], strict=False):
        push(a, b)
    while heap and len(chosen) < budget:
        _, a, b, k = heapq.heappop(heap)
        chosen.append(k)
        push(a, k)
        push(k, b)
    return np.array(sorted(chosen))


def _split_full_turns(times: np.ndarray, heading: np.ndarray, gap: float) -> np.ndarray:
    """Keyframe times with more in between wherever the camera turns too far for one `turn`."""
    parts = np.maximum(1, np.ceil(np.abs(np.diff(heading)) / MAX_TURN_PER_SEGMENT)).astype(int)
    parts = np.minimum(parts, np.maximum(1, np.floor(np.diff(times) / gap)).astype(int))
    if np.all(parts == 1):
        return times
    pieces = [
        np.linspace(a, b, n, endpoint=False) for a, b, n in zip(times[:-1], times[1:], parts, strict=True)
    ]
    return np.concatenate(pieces + [times[-1:]])


def turns(heading_deg_written: np.ndarray, delta_true_deg: np.ndarray) -> list[str | None]:
    """Per keyframe, the `turn` that makes the shot format's rule (short way, an exact half turn
    clockwise) reproduce the recorded change from the previous keyframe; None where the rule does."""
    # Without a turn, what the shot's loader makes of the written headings (its own rule, to the last
    # bit: an exact half turn in the file is clockwise however the degrees round).
    short = np.diff(np.degrees(unwrap_headings(np.radians(heading_deg_written), [None] * len(heading_deg_written))))
    out: list[str | None] = [None]
    for prev, cur, want, s in zip(heading_deg_written[:-1], heading_deg_written[1:], delta_true_deg, short,
                                  strict=True):
        d = (cur - prev) % 360.0
        options = {None: float(s), "cw": d, "ccw": d - 360.0 if d > 0 else 0.0}
        if abs(options[None] - want) < 0.05:
            out.append(None)
        else:
            out.append(min(("cw", "ccw"), key=lambda k: abs(options[k] - want)))
    return out


def _num(x: float, digits: int) -> str:
    text = f"{round(float(x), digits):.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def recording_to_shot(rec: Recording, opts: ImportOptions, output: str | None = None) -> ImportedShot:
    check_options(opts)
    like = rec.shot  # a plan's shot: its version, vehicle and scene are kept
    vehicle = like.vehicle if like is not None and opts.vehicle is None else PROFILES[opts.vehicle or "default"]
    warnings: list[str] = []
    dt = plan_dt(rec)
    gap = Timing(dt=dt).min_gap + TIME_ROUNDING
    if dt != DEFAULT_TIMING["dt"]:
        warnings.append(
            f"timing.dt is {dt:g} s, not {DEFAULT_TIMING['dt']:g} s: the recording's {rec.t[-1]:.0f} s would "
            f"take more than {IMPORT_STAGES} stages"
            + (f"; keyframes at least {gap:.3g} s apart" if gap > opts.interval else "")
        )
    if rec.timed:
        times = keyframe_times(rec, opts.interval, opts.adaptive, dt)
        times = _split_full_turns(times, rec.interpolate(times)[1], gap)
        pos, heading, pitch = rec.interpolate(times)
        holds = np.zeros(len(times))
    else:
        times, pos, heading, pitch = None, rec.position, rec.heading_rad, rec.pitch_rad
        holds = rec.holds if rec.holds is not None else np.zeros(len(pos))
    if len(pos) < 2:
        raise InputError(
            f"{rec.file}: fewer than two usable samples for keyframes: the recording lasts "
            f"{rec.duration:.2f} s, "
            f"and keyframes must be at least {Timing().min_gap:g} s apart"
        )

    h_written = np.round(np.degrees(heading) % 360.0, 2) % 360.0
    pitch_deg = np.clip(np.degrees(pitch), -90.0, 90.0)
    recorded = np.degrees(np.asarray(rec.pitch_rad, float))
    if np.any(np.abs(recorded) > 90.0 + 1e-6):
        k = int(np.argmax(np.abs(recorded)))
        when = f"at {rec.t[k]:.1f} s" if rec.timed else f"in sample {k + 1}"
        warnings.append(
            f"the recording's camera pitch reaches {recorded[k]:g} deg ({when}), beyond -90..90 (degrees to the "
            f"horizon, + up): the keyframes there have pitch {np.sign(recorded[k]) * 90:g}; check the log's pitch"
        )
    # Waypoints keep the mission's own headings, turning the short way as the mission does.
    turn = turns(h_written, np.degrees(np.diff(heading))) if rec.timed else [None] * len(pos)

    up = rec.position[:, 2]
    horiz = np.hypot(rec.position[:, 0], rec.position[:, 1])
    top = float(up.max())
    max_alt = CEILING if top <= CEILING else float(math.ceil(top + ALTITUDE_MARGIN))
    if top > CEILING:
        when = f" at {rec.t[int(np.argmax(up))]:.1f} s" if rec.timed else ""
        warnings.append(
            f"the recording went above {CEILING:g} m (highest {top:.1f} m{when}): limits.max_altitude "
            f"is {max_alt:g} m to contain it; check that the local rules allow it"
        )
    limits = {
        # Not below the ground the flight stood on: a plan may use all of the band.
        "min_altitude": min(0.0, float(math.floor(up.min()))),
        "max_altitude": max_alt,
        "max_distance": float(math.ceil((horiz.max() + DISTANCE_MARGIN) / math.cos(math.pi / POLYGON_SIDES))),
    }
    timing = {} if dt == DEFAULT_TIMING["dt"] else {"dt": dt}
    if rec.timed:
        speed = np.linalg.norm(np.diff(pos[:, :2], axis=0), axis=1) / np.diff(times)
        if speed.max() > vehicle.max_horizontal_speed:
            k = int(np.argmax(speed))
            warnings.append(
                f"the recording flies at up to {speed[k]:.1f} m/s (near {times[k]:.1f} s), faster than "
                f"the '{vehicle.name}' vehicle's {vehicle.max_horizontal_speed:g} m/s: the plan will lag "
                "there; choose a faster --vehicle"
            )
        span = min(1.0, float(times[-1]))
        ends = rec.interpolate(np.array([0.0, span, times[-1] - span, times[-1]]))[0]
        # A vehicle standing on the ground has no velocity, however briskly it then takes off.
        slow = [np.linalg.norm(ends[k + 1] - ends[k]) / span < REST_SPEED for k in (0, 2)]
        for key, still, grounded in zip(("start", "end"), slow, rec.on_ground, strict=True):
            timing[key] = "rest" if still or grounded else "free"

    if rec.gaps:
        warnings.append(f"{len(rec.gaps)} gap(s) in the log: keyframes at their edges, the plan bridges them")
    name = opts.name or (like.name if like is not None else Path(rec.file).stem)
    lines = _provenance(rec, opts, len(pos), warnings)
    lines += [f"version: {like.version if like is not None else 1}", f"name: {_yaml_string(name)}"]
    if rec.origin is not None:
        o = rec.origin
        lines.append(f"origin: {{lat: {_num(o.lat, 9)}, lon: {_num(o.lon, 9)}, alt: {_num(o.alt, 3)}}}")
    lines.append(f"vehicle: {_vehicle_text(vehicle)}")
    lines.append("limits: {" + ", ".join(f"{k}: {_num(v, 3)}" for k, v in limits.items()) + "}")
    if timing:
        lines.append("timing: {" + ", ".join(f"{k}: {v}" for k, v in timing.items()) + "}")
    if opts.tight:
        lines.append(f"weights: {{position: {_num(DEFAULT_WEIGHTS['position'] * TIGHT_FACTOR, 3)}}}")
    lines.append("keyframes:")
    for i in range(len(pos)):
        items = [f"name: k{i + 1}"]
        if times is not None:
            items.append(f"time: {_num(times[i], 3)}")
        items.append("position: [" + ", ".join(_num(x, 3) for x in pos[i]) + "]")
        items.append(f"heading: {_num(h_written[i], 2)}")
        items.append(f"pitch: {_num(pitch_deg[i], 2)}")
        if turn[i]:
            items.append(f"turn: {turn[i]}")
        if holds[i] > 0:
            items.append(f"hold: {_num(holds[i], 3)}")
        lines.append("  - {" + ", ".join(items) + "}")
    if like is not None and like.scene:
        scene = like.to_dict()["scene"]
        lines.append("scene:")
        lines += [f"  - {_flow(o)}" for o in scene]
    summary = {
        "file": rec.file,
        "output": output,
        "format": rec.format,
        "samples_read": rec.samples_read,
        "samples_used": len(rec.t),
        "log_start_s": rec.log_start if rec.timed else None,
        "duration_s": float(times[-1]) if times is not None else None,
        "keyframes": len(pos),
        "sampling": "adaptive"
        if opts.adaptive and rec.timed
        else (f"every {opts.interval:g} s" if rec.timed else "waypoints"),
        "angle_source": rec.angle_source,
        "origin": vars(rec.origin) if rec.origin is not None else None,
        "limits": limits,
        "turns": sum(1 for x in turn if x),
        "notes": rec.notes,
        "warnings": warnings,
    }
    return ImportedShot(text="\n".join(lines) + "\n", summary=summary, warnings=warnings)


def _provenance(rec: Recording, opts: ImportOptions, count: int, warnings: list[str]) -> list[str]:
    from wyfiwyg_cli.recordings import FORMATS

    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    lines = [
        f"Imported by wyfiwyg {__version__} import-flight from {rec.file} ({FORMATS[rec.format]}), {stamp}."
    ]
    if rec.timed:
        how = "where the motion bends most" if opts.adaptive else f"every {opts.interval:g} s"
        lines.append(
            f"{len(rec.t)} of {rec.samples_read} samples used, {rec.duration:.2f} s from "
            f"{rec.log_start:.2f} s into the log; {count} keyframes {how}."
        )
    else:
        lines.append(f"{count} waypoints; times filled in as the shot format says.")
    lines.append(f"Camera angles from {rec.angle_source}.")
    lines += [
        f"Cleaned: {n}." if n.startswith(("dropped", "sorted", "kept")) else f"Note: {n}." for n in rec.notes
    ]
    lines += [f"Warning: {w}." for w in warnings]
    if opts.tight:
        lines.append(f"--tight: keyframe positions weigh {TIGHT_FACTOR:g} times the default.")
    # A line break in a file name or note would end the comment.
    return [f"# {' '.join(ln.splitlines())}" for ln in lines]


def _vehicle_text(vehicle) -> str:
    """A profile by its name, a vehicle of its own (a plan's) as its mapping."""
    if vehicle.name in PROFILES and PROFILES[vehicle.name].to_file_dict() == vehicle.to_file_dict():
        return vehicle.name
    return _flow(vehicle.to_file_dict())


def _flow(value) -> str:
    """`value` as one line of flow-style YAML."""
    import yaml

    return yaml.safe_dump(value, default_flow_style=True, sort_keys=False, allow_unicode=True,
                          width=math.inf).rstrip("\n")


def _yaml_string(text: str) -> str:
    """`text` as one double-quoted YAML scalar (escapes for what YAML cannot hold literally)."""
    import yaml

    return yaml.safe_dump(text, allow_unicode=True, default_style='"', width=math.inf).rstrip("\n")
