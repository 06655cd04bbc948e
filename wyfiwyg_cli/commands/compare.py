from __future__ import annotations

import math

import typer

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.commands._common import (
    complete_shot_or_plan,
    err,
    force_large_option,
    handles_errors,
    note,
    origin_option,
    out,
    out_json,
    shown,
    shows_progress,
    terrain_option,
    warn,
)

# Comparisons per second: more than a log's finest rate only costs memory (a 1 h plan: 3.6 M samples).
MAX_RATE = 1000.0

ROWS = (
    ("position m", "position_error_m"),
    ("path m", "path_distance_m"),
    ("heading deg", "heading_error_deg"),
    ("pitch deg", "pitch_error_deg"),
)


def format_table(s: dict) -> str:
    how = "fitted" if s["offset_fitted"] else "given"
    lines = [
        f"{s['plan']} vs {s['log']} ({s['format']}): plan starts {s['offset_s']:.2f} s into the log ({how}), "
        f"{s['compared_s']:.1f} s compared ({100 * s['coverage']:.0f}% of the plan)"
    ]
    d = s["duration_s"]
    if d["flown"] is None:
        lines.append(
            f"duration: planned {d['plan']:.2f} s; the flight never settled within "
            f"{d['arrival_radius_m']:g} m of the plan's end"
        )
    else:
        lines.append(f"duration: flown {d['flown']:.2f} s, planned {d['plan']:.2f} s ({d['ratio']:.2f}x)")
    rows = [["error", "rms", "max", "at s", "near", "where (e, n, u) m"]]
    for label, key in ROWS:
        e = s[key]
        if e["rms"] is None:
            continue
        rows.append(
            [
                label,
                f"{e['rms']:.3f}",
                f"{e['max']:.3f}",
                f"{e['max_at_s']:.2f}",
                shown(e["max_near_keyframe"] or "-"),
                "(" + ", ".join(f"{x:.1f}" for x in e["max_where"]) + ")",
            ]
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        lines.append(
            "  ".join(
                c.ljust(w) if i in (0, 4, 5) else c.rjust(w)
                for i, (c, w) in enumerate(zip(r, widths, strict=True))
            ).rstrip()
        )
    return "\n".join(lines)


def _log_format(path: str) -> str | None:
    """The flight-log format of `path`, or None when it is not one (a plan, even a damaged one, is a plan)."""
    from wyfiwyg_cli.recordings import detect_format

    try:
        found = detect_format(path)
    except InputError:
        return None
    return None if found == "plan" else found


@handles_errors
@shows_progress
def command(
    plan: str = typer.Argument(
        ..., autocompletion=complete_shot_or_plan, help="The plan (or a shot, planned first).", metavar="PLAN"),
    log: str = typer.Argument(..., help="The flown log, in any format import-flight reads.", metavar="LOG"),
    fmt: str = typer.Option(None, "--format", help="The log's format (default: detected from the content)."),
    offset: float = typer.Option(
        None,
        "--offset",
        help="Seconds after the log's first sample at which the plan started (default: fitted).",
    ),
    origin: str | None = origin_option("LAT,LON,ALT for a plan without an origin."),
    pitch: float = typer.Option(0.0, "--pitch", help="Camera pitch in degrees where the log has no gimbal."),
    rate: float = typer.Option(10.0, "--rate", help="Comparisons per second of plan time.", min=0.1),
    plot_path: str = typer.Option(None, "--plot", help="Write the error over time to this PNG or SVG file."),
    terrain: str | None = terrain_option("Terrain model to measure the flight's heights above the ground over "
                                         "(default: the plan's own; a shot is planned over it)."),
    as_json: bool = typer.Option(False, "--json", help="Print the comparison as JSON."),
    force_large: bool = force_large_option(),
):
    """How far a flown log strayed from its plan (a table, --json, a --plot): position and camera
    angles at equal shot time (rms, max, when, where); the distance to the planned path in space,
    whatever the time, of each flown sample of the shot; and the flown duration, from the plan's
    start in the log to the time the vehicle comes within 1 m of the plan's final position and stays
    there until 2 s past where the paths' in-order match puts the plan's end (or until the log ends),
    plus the time the plan itself spends inside that metre. The start is fitted by that match, which
    keeps the order but not the pace, so a slow mission still starts where it started, then refined
    by least squares; --offset gives it instead."""
    from wyfiwyg_cli.base import geo
    from wyfiwyg_cli.optimiser.planfile import load_shot_or_plan
    from wyfiwyg_cli.recordings import FORMATS, load_recording, read_track
    from wyfiwyg_cli.recordings.clean import prepare
    from wyfiwyg_cli.recordings.deviation import MIN_COVERAGE, deviation, plot, summary

    if not (math.isfinite(rate) and rate <= MAX_RATE):
        raise InputError(f"--rate: expected comparisons per second in [0.1, {MAX_RATE:g}], found {rate:g}")
    if plot_path:
        from wyfiwyg_cli.base.fileio import check_outputs

        check_outputs([("--plot", plot_path)], [plan, log])
    frame = geo.parse_origin_option(origin) if origin is not None else None
    try:
        result = load_shot_or_plan(plan, origin=frame, terrain=terrain)
    except InputError:
        log_format = _log_format(plan)
        if log_format is None:
            raise
        raise InputError(
            f"{plan}: expected a plan or shot as PLAN, found a flight log ({FORMATS[log_format]}): "
            "the arguments are PLAN LOG"
        ) from None
    for text in result.notes:
        note(plan, text)
    shot_origin = result.shot.origin
    if shot_origin is None:
        track = read_track(log, fmt, pitch)
        if track.geodetic is not None or (track.origin is not None and track.enu is not None):
            note(plan, "no origin: the log's own origin (take-off point) is taken as the plan's")
        rec = prepare(track)
    else:
        rec = load_recording(log, fmt, origin=shot_origin, pitch_deg=pitch)
    start = None if offset is None else offset - rec.log_start
    dev = deviation(result.trajectory, rec, start, rate)
    s = {"plan": plan, **summary(dev, result.trajectory, rec)}
    shot = result.shot
    if shot.terrain is not None:
        from wyfiwyg_cli.recordings.ground import over_ground

        # Read again around the flight (the plan's model holds the shot, a flight may stray beyond it).
        ground = over_ground(rec, shot.terrain.source, shot.origin, shot.ground_alt, shot.limits.ground_clearance)
        s["ground"] = ground.summary()
        note(log, f"heights: {ground.words()}")
        if ground.warning():
            warn(log, ground.warning())
    for text in rec.notes:
        note(log, text)
    if dev.coverage < MIN_COVERAGE:
        span = result.trajectory.duration
        warn(log, f"the log covers only {100 * dev.coverage:.0f}% of the plan's {span:.1f} s")
    if plot_path:
        plot(dev, result.trajectory, f"{result.shot.name}: flown ({log}) minus planned", plot_path)
        err(f"wrote {plot_path}")
    if as_json:
        out_json(s)
    else:
        out(format_table(s))
    return 0
