from __future__ import annotations

import typer

from wyfiwyg_cli.commands._common import (
    handles_errors,
    note,
    out,
    out_json,
    take_stdout,
    terrain_option,
    warn,
    wrote,
)


@handles_errors
def command(
    log: str = typer.Argument(
        ...,
        help="Recorded flight: tlog, DataFlash .bin/.log, ULog, Earth Studio JSON, "
        "Litchi CSV, plain CSV (t,east,north,up,heading,pitch) or a plan file (its shot's version, vehicle "
        "and scene kept).",
        metavar="LOG",
    ),
    output: str = typer.Option(None, "-o", "--out", help="Shot file to write (- for stdout). Default "
                                "<stem>.yaml."),
    fmt: str = typer.Option(
        None,
        "--format",
        help="The log's format (default: detected from the content): "
        "ulog, dataflash, dataflash-text, tlog, earth-studio, litchi, csv, plan.",
    ),
    interval: float = typer.Option(
        1.0,
        "--interval",
        help="Seconds between keyframes (with --adaptive: on average, setting their number).",
    ),
    adaptive: bool = typer.Option(False, "--adaptive", help="Put keyframes where the motion bends most."),
    start: float = typer.Option(None, "--start", help="Keep the log from T0 s after its first sample."),
    end: float = typer.Option(None, "--end", help="Keep the log up to T1 s after its first sample."),
    origin: str = typer.Option(
        None,
        "--origin",
        help="LAT,LON,ALT (deg, m AMSL) of the shot's frame (default: the take-off point in the log).",
    ),
    pitch: float = typer.Option(0.0, "--pitch", help="Camera pitch in degrees where the log has no gimbal."),
    tight: bool = typer.Option(
        False, "--tight", help="Weigh keyframe positions 10x, to follow the recording closely."
    ),
    vehicle: str = typer.Option(None, "--vehicle", help="Vehicle profile of the shot (default: a plan's own "
                                "vehicle, or `default`)."),
    name: str = typer.Option(None, "--name", help="The shot's name (default: the log's file stem)."),
    terrain: str = terrain_option("Terrain model (an SRTM .hgt or .hgt.zip tile, a GeoTIFF, or a folder of them) "
                                  "to measure the flight's heights above the ground over."),
    as_json: bool = typer.Option(False, "--json", help="Print the import summary as JSON."),
):
    """Turn a recorded camera flight ("virtual flight") into a shot: keyframes sampled from the log,
    times kept, limits that contain it; the cleaning of the log is reported."""
    import math
    from pathlib import Path

    from wyfiwyg_cli.base import geo
    from wyfiwyg_cli.base.errors import InputError
    from wyfiwyg_cli.base.fileio import check_outputs, write_atomic
    from wyfiwyg_cli.optimiser.plannable import precheck
    from wyfiwyg_cli.recordings import load_recording
    from wyfiwyg_cli.recordings.to_shot import ImportOptions, check_options, recording_to_shot
    from wyfiwyg_cli.shotfile.load import load_shot

    opts = ImportOptions(interval=interval, adaptive=adaptive, tight=tight, vehicle=vehicle, name=name)
    check_options(opts)
    for option, value in (("--start", start), ("--end", end)):
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise InputError(f"{option}: expected seconds >= 0 from the log's first sample, found {value:g}")
    if start is not None and end is not None and end <= start:
        raise InputError(f"--end: expected a time after --start ({start:g} s), found {end:g}")
    if not -90.0 <= pitch <= 90.0:
        raise InputError(f"--pitch: expected degrees in [-90, 90], found {pitch:g}")
    frame = geo.parse_origin_option(origin) if origin is not None else None
    take_stdout(output, as_json)
    target = Path(output) if output else Path(Path(log).stem + ".yaml")
    if not output and target.exists():
        # A shot is hand work: only an -o the user gave may replace one.
        raise InputError(f"{target}: exists; give -o {target} to replace it, or -o another name")
    check_outputs([("the shot", str(target))], [log])

    rec = load_recording(log, fmt, origin=frame, start=start, end=end, pitch_deg=pitch)
    ground = None
    if terrain is not None:
        from wyfiwyg_cli.recordings.ground import over_ground
        from wyfiwyg_cli.shotfile.types import DEFAULT_GROUND_CLEARANCE

        if rec.origin is None:
            raise InputError(f"--terrain: {log} has no geographic origin to place it on the model: pass --origin")
        try:
            ground = over_ground(rec, terrain, rec.origin, rec.origin.alt, DEFAULT_GROUND_CLEARANCE)
        except InputError as exc:
            raise InputError(f"--terrain: {exc.message}") from None
    shot = recording_to_shot(rec, opts, output=str(target))
    precheck(load_shot(target, text=shot.text))  # the contract: what is written is a shot plan takes
    for text in rec.notes:
        note(log, text)
    note(log, f"camera angles from {rec.angle_source}")
    for w in shot.warnings:
        warn(log, w)
    if ground is not None:
        note(log, f"heights: {ground.words()}")
        if ground.warning():
            warn(log, ground.warning())
    wrote(write_atomic(target, shot.text))
    s = shot.summary | ({"ground": ground.summary()} if ground is not None else {})
    if as_json:
        out_json(s)
    else:
        span = f"{s['duration_s']:.2f} s" if s["duration_s"] is not None else "untimed waypoints"
        out(
            f"{log}: {s['format']}, {s['samples_used']} of {s['samples_read']} samples, {span} -> "
            f"{target}: {s['keyframes']} keyframes ({s['sampling']}), {s['turns']} forced turns"
        )
    return 0
