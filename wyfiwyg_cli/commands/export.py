"""`wyfiwyg export SHOT|PLAN --format F [-o FILE]`: mission and trajectory files for other tools."""

from __future__ import annotations

from pathlib import Path

import typer

from wyfiwyg_cli.commands._common import (
    complete_shot_or_plan,
    force_large_option,
    handles_errors,
    note,
    origin_option,
    out,
    out_json,
    shown,
    shows_progress,
    take_stdout,
    terrain_option,
    vehicle_option,
    warn,
    wrote,
)

_FORMATS_HELP = "qgc-plan, wpl, litchi, dji-kmz, kml, csv, geojson"


def _default_output(source: Path, suffix: str, fmt: str) -> Path:
    from wyfiwyg_cli.base.fileio import file_stem

    stem = file_stem(source)
    # Litchi and the trajectory are both CSV; keep their default names apart.
    return Path(f"{stem}.litchi{suffix}" if fmt == "litchi" else f"{stem}{suffix}")


@handles_errors
@shows_progress
def command(
    source: Path = typer.Argument(
        ..., autocompletion=complete_shot_or_plan, help="A shot (YAML) or a plan file (*.plan.json)."),
    format_name: str = typer.Option(..., "--format", "-f", help=f"Output format: {_FORMATS_HELP}."),
    output: str | None = typer.Option(None, "-o", "--output", help="File to write (- for stdout; "
                                       "default: <stem> + the format's suffix)."),
    firmware: str = typer.Option("ardupilot", "--firmware", help="MAVLink formats: ardupilot or px4."),
    tolerance_m: float = typer.Option(1.0, "--tolerance-m", help="Largest distance, m, of the waypoint "
                                      "engine's flight from the plan."),
    tolerance_deg: float = typer.Option(3.0, "--tolerance-deg", help="Largest heading or pitch "
                                        "deviation, deg."),
    max_waypoints: int | None = typer.Option(None, "--max-waypoints", help="Cap on waypoints (the format's "
                                             "own cap applies too)."),
    origin: str | None = origin_option(),
    vehicle: str | None = vehicle_option(),
    gimbal: str = typer.Option("auto", "--gimbal", help="MAVLink gimbal command: auto (gimbal manager), "
                               "manager, mount (legacy DO_MOUNT_CONTROL) or none."),
    end: str = typer.Option("hold", "--end", help="After the last waypoint: hold, rtl or land."),
    video: bool = typer.Option(True, "--video/--no-video", help="Start and stop recording with the shot."),
    params: Path | None = typer.Option(None, "--params", help="Parameter file (NAME VALUE lines) of the vehicle "
                                       "that will fly the mission, ArduPilot's or PX4's, for the predicted "
                                       "flight (default: the firmware's default parameters)."),
    terrain: str | None = terrain_option(),
    widen_tolerance: bool = typer.Option(False, "--widen-tolerance", help="ArduPilot and PX4 missions (qgc-plan, wpl): "
                                         "also try the waypoints of coarser multiples of the tolerances (2, 3, 5, "
                                         "8 times), keeping the one predicted to fly closest to the plan's "
                                         "timing; the tolerance kept is reported."),
    accept_timing: bool = typer.Option(False, "--accept-timing", help="ArduPilot and PX4 missions: write the mission "
                                       "even when the firmware's mission engine is predicted to miss the plan's timing "
                                       "(duration off by more than 5%, or more than 1 m rms from the plan at "
                                       "equal time), as fly --accept-timing flies it."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
    force_large: bool = force_large_option(),
):
    """Export a plan as a mission (QGC .plan, WPL, Litchi CSV, DJI KMZ), a KML camera tour, a trajectory
    CSV or GeoJSON. Waypoint missions are chosen so that the flight a waypoint engine makes from them
    stays within --tolerance-m / --tolerance-deg of the plan; the largest deviation is reported, and a
    tolerance the format's limits cannot meet is exit 3 with nothing written. An ArduPilot waypoint
    mission predicted to miss the plan's timing is exit 3 with nothing written, unless --accept-timing."""
    from wyfiwyg_cli.base.errors import ResultError
    from wyfiwyg_cli.base.fileio import check_outputs, write_atomic
    from wyfiwyg_cli.base.geo import parse_origin_option
    from wyfiwyg_cli.export.formats import ExportOptions, export_trajectory, get_format
    from wyfiwyg_cli.export.mavlink_items import check_options
    from wyfiwyg_cli.optimiser.planfile import load_shot_or_plan
    from wyfiwyg_cli.shotfile.scene import keep_out

    fmt = get_format(format_name)
    check_options(firmware, gimbal, end)
    vehicle_params = None
    if params is not None:
        from wyfiwyg_cli.export.param_file import read_param_file

        vehicle_params = read_param_file(params)
    take_stdout(output, json_out)
    path = output or _default_output(source, fmt.suffix, fmt.name)
    check_outputs([(f"the {fmt.name} file", str(path))], [source] + ([params] if params else []))
    origin_opt = parse_origin_option(origin) if origin is not None else None
    result = load_shot_or_plan(source, origin=origin_opt, vehicle=vehicle, terrain=terrain,
                               origin_for=f"{source}: --format {fmt.name}" if fmt.geographic else None)
    shot = result.shot
    for warning in result.warnings:
        warn(source, warning)
    for text in result.notes:
        note(source, text)
    options = ExportOptions(firmware, tolerance_m, tolerance_deg, max_waypoints, gimbal, end, video, vehicle_params,
                            widen_tolerance, shot.vehicle.drag)
    exported = export_trajectory(result.trajectory, fmt, shot.origin, shot.name, shot.limits, options,
                                 keep_out(shot.scene), ground=shot)
    late = _timing_missed(exported, tolerance_m)  # what the mission engine is predicted to lose of the plan's pace
    writes = exported.within_tolerance and (late is None or accept_timing)
    if writes:
        # Written before the summary, which must not claim a file that a failed write never produced.
        write_atomic(path, exported.data)
    summary = {"source": str(source), "file": str(path), "written": writes, **exported.summary()}
    if json_out:
        out_json(summary)
    else:
        _print_table(summary)
    if exported.limit_problems:
        raise ResultError(f"{path}: not written: a {fmt.name} mission cannot fly this plan: "
                          + "; ".join(exported.limit_problems))
    if not exported.within_tolerance:
        wp = exported.plan
        raise ResultError(
            f"{path}: not written: the {fmt.name} mission deviates up to {wp.max_deviation_m:.2f} m and "
            f"{wp.max_deviation_deg:.2f} deg from the plan with {wp.count} waypoints (cap "
            f"{exported.max_waypoints}), beyond the tolerance of {tolerance_m:g} m and "
            f"{tolerance_deg:g} deg; "
            "raise --tolerance-m/--tolerance-deg or --max-waypoints, or choose a format without a cap"
            + (", or pass --widen-tolerance to also try coarser waypoints" if _tuned(exported) and not widen_tolerance
               else "")
        )
    if _tuned(exported) and exported.plan.tolerance_m > tolerance_m * (1 + 1e-9):
        note(source, f"--widen-tolerance: the waypoints kept are those of {exported.plan.tolerance_m:g} m and "
                     f"{exported.plan.tolerance_deg:g} deg, {exported.plan.tolerance_m / tolerance_m:g} times the "
                     f"tolerance asked: {exported.prediction.engine} is predicted to keep the plan's pace better "
                     "with them")
    if late is not None:
        onboard = ("`--format ardupilot-onboard` plays the plan on board on its own clock (ArduPilot with "
                   "SCR_ENABLE 1; fly does so by itself), " if firmware == "ardupilot" else "")
        engine = "ArduCopter's waypoint engine" if firmware == "ardupilot" else exported.prediction.engine
        fix = (f"{late}: {engine} does not keep the plan's timing with this mission; "
               + onboard + ("" if widen_tolerance else "--widen-tolerance tries coarser waypoints that may keep the "
                                                       "pace, ")
               + "and fly --mode stream keeps it")
        if not accept_timing:
            raise ResultError(f"{path}: not written: {fix}; or pass --accept-timing to write it as it is")
        warn(source, f"{fix}; written as it is (--accept-timing)")
    wrote(path)
    return 0


def _tuned(exported) -> bool:
    """An ArduPilot or PX4 waypoint mission, whose waypoints and leg speeds are fitted to its engine."""
    return exported.prediction is not None and not exported.prediction.onboard


def _timing_missed(exported, tolerance_m: float) -> str | None:
    """Why an ArduPilot or PX4 waypoint mission is predicted to miss the plan's timing, or None (judged as fly's
    preflight judges it, against the tolerance asked)."""
    if not _tuned(exported):
        return None
    from wyfiwyg_cli.export.ardupilot_mission import timing_verdict

    ok, detail = timing_verdict(exported.prediction, tolerance_m)
    return None if ok else detail


def _print_table(summary: dict) -> None:
    rows = [("format", summary["format"]), ("file", summary["file"]), ("heights", summary["heights"])]
    if summary["waypoints"] is not None:
        rows += [
            ("waypoints", f"{summary['waypoints']}" + (f" (cap {summary['max_waypoints']})"
                                                       if summary["max_waypoints"] else "")),
            ("max deviation", f"{summary['max_deviation_m']:.3f} m, {summary['max_deviation_deg']:.2f} deg "
                              f"(tolerance {summary['tolerance_m']:g} m, {summary['tolerance_deg']:g} deg)"),
        ]
    if summary["mission_items"] is not None:
        rows.append(("mission items", str(summary["mission_items"])))
    if "min_clearance_m" in summary:
        flown = "the plan" if (summary.get("predicted") or {}).get("onboard") else "the mission's straight legs"
        rows.append(("clearance", f"{summary['min_clearance_m']:.2f} m from {summary['clearance_object']} at the "
                                  f"closest ({flown})"))
    if "mission_min_above_ground_m" in summary:
        rows.append(("over the ground", f"{summary['mission_min_above_ground_m']:.1f} m above the terrain model's "
                                        "ground at the lowest (the mission's straight legs)"))
    p = summary.get("predicted")
    if p is not None and p.get("onboard"):
        rows.append(("predicted flight", f"played on board: {p['duration_s']:.1f} s, on the plan's clock (copy the "
                                         "zip's APM/scripts files to the SD card, SCR_ENABLE 1, reboot)"))
    elif p is not None:
        rows.append(("predicted flight", f"{p['engine']}: {p['duration_s']:.1f} s of "
                                         f"{p['plan_duration_s']:.1f} s ({100 * p['duration_error']:+.0f}%), "
                                         f"{p['position_rms_m']:.2f} m rms and {p['position_max_m']:.2f} m at most "
                                         "from the plan at equal time"))
        suggested = summary.get("suggested_params")
        if suggested:
            rows.append(("to keep the pace", "set " + ", ".join(f"{k} {v:g}" for k, v in suggested.items())
                         + " for the flight (fly --mode mission does, and restores them)"))
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        out(shown(f"{key:<{width}}  {value}"))
