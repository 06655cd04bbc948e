from __future__ import annotations

import math

import typer

from wyfiwyg_cli.commands._common import (
    complete_shot,
    force_large_option,
    handles_errors,
    out,
    out_json,
    shown,
    shows_progress,
    take_stdout,
    terrain_option,
    warn,
    wrote,
)

# label, summary key, unit, format, whether a relative change means something
COMPARE = [
    ("duration", "duration_s", "s", "{:.2f}", True),
    ("jerk", "mean_jerk_mps3", "m/s^3", "{:.3f}", True),
    ("angular jerk", "mean_angular_jerk_dps3", "deg/s^3", "{:.2f}", True),
    ("max position error", "max_position_error_m", "m", "{:.3f}", False),
    ("max heading error", "max_heading_error_deg", "deg", "{:.2f}", False),
    ("max pitch error", "max_pitch_error_deg", "deg", "{:.2f}", False),
    ("max speed", "max_speed_mps", "m/s", "{:.1f}", True),
]


def before_after_table(result) -> str:
    b, a = result.before.summary, result.after.summary
    lines = [f"{'':20} {'before':>10} {'after':>10} {'change':>8}"]
    for label, key, unit, fmt, relative in COMPARE:
        change = f"{(a[key] - b[key]) / b[key]:+.0%}" if relative and b[key] else ""
        lines.append(f"{label + ' ' + unit:20} {fmt.format(b[key]):>10} {fmt.format(a[key]):>10} {change:>8}")
    lines.append("")
    lines.append(f"{'keyframe':20} {'time before':>11} {'after':>10} {'moved':>8}")
    for k, t0, t1 in zip(result.shot.keyframes, b["keyframe_times_s"], a["keyframe_times_s"], strict=True):
        lines.append(f"{shown(k.name):20} {t0:>11.3f} {t1:>10.3f} {t1 - t0:>+8.3f}")
    return "\n".join(lines)


@handles_errors
@shows_progress
def command(
    shot: str = typer.Argument(
        ..., autocompletion=complete_shot, help="The shot file to re-time.", metavar="SHOT"),
    keep_duration: bool = typer.Option(False, "--keep-duration", help="Keep the last keyframe's time fixed."),
    time_weight: float = typer.Option(None, "--time-weight",
                                      help="Cost per second of duration, > 0 (default: the shot's weights.time)."),
    output: str = typer.Option(None, "-o", "--out", help="Re-timed shot file (- for stdout; default "
                                "<stem>.retimed.yaml); its plan goes beside it as <its stem>.plan.json."),
    as_json: bool = typer.Option(False, "--json", help="Print {before, after, iterations, time_s, stop_reason, …}."),
    gradient: str = typer.Option("envelope", "--gradient",
                                 help="envelope (one solve per step) or fd (the paper's finite differences)."),
    max_iter: int = typer.Option(60, "--max-iter", help="Iteration cap of the descent.", min=1),
    rtol: float | None = typer.Option(None, "--rtol", help="Stop when the relative improvement falls below this "
                                      "(default 1e-4).", min=0),
    camera_weight: float | None = typer.Option(
        None, "--camera-weight", help="How much the camera's smoothness counts against the position's, each "
        "relative to its value at the start times, >= 0 (default 0.5; more favours the camera's rotation)."),
    feasible: bool = typer.Option(False, "--feasible", help="Instead: the timing nearest the file's at which "
                                  "every keyframe is reached (explicit times are wishes), with what each segment "
                                  "needs and why."),
    tolerance_m: float = typer.Option(0.5, "--tolerance-m", help="Position tolerance for a missed keyframe.", min=0),
    tolerance_deg: float = typer.Option(3.0, "--tolerance-deg", help="Angle tolerance for a missed keyframe.",
                                        min=0),
    terrain: str | None = terrain_option(),
    force_large: bool = force_large_option(),
):
    """Globally smooth timing: move keyframes in time to minimise the plan's cost (+ weight x duration)."""
    from pathlib import Path

    from wyfiwyg_cli.base.errors import InputError
    from wyfiwyg_cli.base.fileio import check_outputs, dumps_strict_json, file_stem, read_input, write_all_atomic
    from wyfiwyg_cli.optimiser.planfile import checked_plan_dict
    from wyfiwyg_cli.optimiser.timing import CAMERA_WEIGHT, RTOL, optimize_times
    from wyfiwyg_cli.shotfile.load import load_shot
    from wyfiwyg_cli.shotfile.retime_yaml import with_times

    if feasible and (keep_duration or time_weight is not None or camera_weight is not None):
        raise InputError("--feasible and --keep-duration, --time-weight or --camera-weight: give one or the other "
                         "(the nearest feasible timing has no smoothness search)")
    if keep_duration and time_weight is not None:
        raise InputError("--keep-duration and --time-weight: give one or the other (a fixed duration has no weight)")
    if time_weight is not None and not (math.isfinite(time_weight) and time_weight > 0):
        raise InputError(f"--time-weight: expected a number > 0 (with 0 the shot would grow without end), "
                         f"found {time_weight:g}")
    if gradient not in ("envelope", "fd"):
        raise InputError(f"--gradient: expected envelope or fd, found {gradient!r}")
    take_stdout(output, as_json)
    default_out = file_stem(shot) + ".retimed.yaml"
    shot_out = output or default_out
    beside = default_out if shot_out == "-" else shot_out
    plan_out = str(Path(beside).parent / (file_stem(beside) + ".plan.json"))
    check_outputs([("the re-timed shot", shot_out), ("its plan", plan_out)], [shot])
    original = load_shot(shot, terrain=terrain)
    if feasible:
        from wyfiwyg_cli.optimiser.fit_timing import fit_timing

        result = fit_timing(original, tolerance_m=tolerance_m, tolerance_deg=tolerance_deg)
    else:
        result = optimize_times(original, keep_duration=keep_duration, time_weight=time_weight, gradient=gradient,
                                max_iter=max_iter, rtol=RTOL if rtol is None else rtol, tolerance_m=tolerance_m,
                                tolerance_deg=tolerance_deg,
                                camera_weight=CAMERA_WEIGHT if camera_weight is None else camera_weight)
    text = read_input(shot, "a shot file").decode("utf-8")
    result.after.summary["file"] = shot_out
    plan = checked_plan_dict(result.after)
    # Unchanged, the file is written as it was: its filled-in times stay implicit, as the user left them.
    # The shot and its plan are written together, or neither is.
    for path in write_all_atomic([(shot_out, with_times(text, result.shot.times, file=shot) if result.changed
                                   else text), (plan_out, dumps_strict_json(plan) + "\n")]):
        wrote(path)
    for w in result.after.warnings:
        warn(shot_out, w)
    if as_json:
        out_json(result.to_json())
    elif feasible:
        out(result.table(), names=[k.name for k in original.keyframes])
        out(f"\n{result.solves} solves, {result.time_s:.2f} s: {result.change()}")
    else:
        out(before_after_table(result))
        out(f"\n{result.iterations} iterations, {result.evaluations} solves, {result.time_s:.2f} s: "
            f"{result.stop_reason}")
        out(result.change())
