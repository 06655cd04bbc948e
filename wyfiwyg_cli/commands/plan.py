from __future__ import annotations

import contextlib
import os

import typer

from wyfiwyg_cli.commands._common import (
    annotations,
    complete_shot,
    err,
    force_large_option,
    format_option,
    handles_errors,
    note,
    out,
    out_json,
    print_annotations,
    shown,
    shows_progress,
    take_stdout,
    terrain_option,
    vehicle_option,
    warn,
    wrote,
)

TABLE_COLUMNS = [
    ("shot", "name", "{}"), ("T s", "duration_s", "{:.1f}"), ("stages", "stages", "{}"),
    ("pos err m", "max_position_error_m", "{:.3f}"), ("head err deg", "max_heading_error_deg", "{:.2f}"),
    ("pitch err deg", "max_pitch_error_deg", "{:.2f}"), ("jerk m/s3", "mean_jerk_mps3", "{:.3f}"),
    ("ang jerk deg/s3", "mean_angular_jerk_dps3", "{:.2f}"), ("h speed m/s", "horizontal", "{:.1f}/{:g}"),
    ("climb m/s", "ascent", "{:.1f}/{:g}"), ("descent m/s", "descent", "{:.1f}/{:g}"),
    ("force use", "max_force_use", "{:.2f}"), ("solve ms", "solve_time_s", "{:.0f}"),
]


def _cell(s: dict, key: str, fmt: str) -> str:
    if key in s["speed_limits_mps"]:  # each speed beside its own limit (m/s)
        return fmt.format(s[f"max_{key}_speed_mps"], s["speed_limits_mps"][key])
    return fmt.format(s[key] * 1000 if key == "solve_time_s" else s[key])


def format_table(summaries: list[dict]) -> str:
    rows = [[h for h, _, _ in TABLE_COLUMNS]]
    for s in summaries:
        rows.append([shown(_cell(s, k, fmt)) for _, k, fmt in TABLE_COLUMNS])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = []
    for r in rows:
        cells = [c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True))]
        lines.append("  ".join(cells))
    return "\n".join(lines)


def _workers(shots: list[str], wanted: int, vehicle: str | None, terrain: str | None) -> int:
    """Parallel jobs within the cores asked for and the memory there is (the note says when fewer)."""
    if wanted <= 1 or len(shots) <= 1:
        return wanted
    from wyfiwyg_cli.base.errors import WyfiwygError
    from wyfiwyg_cli.optimiser.budget import parallel_jobs, shot_estimate
    from wyfiwyg_cli.shotfile.load import load_shot

    estimates = []
    for s in shots:
        with contextlib.suppress(WyfiwygError):  # its worker reports it
            estimates.append(shot_estimate(load_shot(s, vehicle=vehicle, terrain=terrain)))
    workers, note = parallel_jobs(estimates, wanted)
    if note:
        err(note)
    return workers


@handles_errors
@shows_progress
def command(
    shots: list[str] = typer.Argument(
        ..., autocompletion=complete_shot, help="Shot files to plan.", metavar="SHOT..."),
    output: str = typer.Option(None, "-o", "--out", help="Plan file (one shot only; - for stdout). "
                              "Default <stem>.plan.json."),
    out_dir: str = typer.Option(None, "--out-dir", help="Folder for the plan files of several shots."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON (a list for several shots)."),
    jobs: int = typer.Option(0, "--jobs", "-j", help="Parallel processes (default: one per core).", min=0),
    strict: bool = typer.Option(False, "--strict", help="Exit 3 if a keyframe is missed beyond the tolerance."),
    optimize_time: bool = typer.Option(False, "--optimize-time",
                                       help="Choose the missing keyframe times by global time optimisation."),
    fit_timing: bool = typer.Option(False, "--fit-timing", help="Plan at the timing nearest the file's at which "
                                    "every keyframe is reached (explicit times are wishes; the file is not changed)."),
    tolerance_m: float = typer.Option(0.5, "--tolerance-m", help="Position tolerance for a missed keyframe.", min=0),
    tolerance_deg: float = typer.Option(3.0, "--tolerance-deg", help="Angle tolerance for a missed keyframe.",
                                        min=0),
    vehicle: str | None = vehicle_option(),
    terrain: str | None = terrain_option(),
    force_large: bool = force_large_option(),
    fmt: str = format_option("plan"),
):
    """Solve shots into trajectories and write plan files (summary and per-stage samples)."""
    from wyfiwyg_cli.base.errors import worst_exit_code
    from wyfiwyg_cli.commands.batch import PlanJob, output_paths, run_jobs

    if vehicle is not None:
        from wyfiwyg_cli.shotfile.vehicle_files import option_profile

        option_profile(vehicle)  # a wrong name or file is exit 2 before anything is solved
    if optimize_time and fit_timing:
        from wyfiwyg_cli.base.errors import InputError

        raise InputError("--optimize-time and --fit-timing: give one or the other")
    take_stdout(output, as_json)
    from wyfiwyg_cli.optimiser.planfile import is_plan_file
    from wyfiwyg_cli.shotfile.load import load_shot

    for s in shots:
        if is_plan_file(s):
            load_shot(s)  # says it is a plan, and which commands take one (before its name collides with its plan's)
    github = annotations(fmt, as_json)
    paths = output_paths(shots, output, out_dir)
    job_list = [PlanJob(s, p, strict, tolerance_m, tolerance_deg, optimize_time, vehicle, fit_timing, terrain)
                for s, p in zip(shots, paths, strict=True)]
    workers = _workers(shots, jobs or (os.cpu_count() or 1), vehicle, terrain)
    results = run_jobs(job_list, workers)

    codes, summaries, listing = [], [], []
    for r in results:
        if r["ok"] or r.get("summary"):
            summaries.append(r["summary"])
            listing.append({**r["summary"], "diagnostics": r["diagnostics"]})
            for text in r["notes"]:
                note(r["summary"]["file"], text)
            for w in r["summary"]["warnings"]:
                warn(r["summary"]["file"], w)
            wrote(r["summary"]["output"])
        if not r["ok"]:
            for line in r["error"]:
                err(line if line.startswith("error") else f"error: {line}")
            if not r.get("summary"):
                listing.append({"file": r["file"], "error": "; ".join(r["error"]), "exit_code": r["exit_code"],
                                "diagnostics": r["diagnostics"]})
        codes.append(0 if r["ok"] else r["exit_code"])
    if as_json:
        out_json(listing[0] if len(shots) == 1 and listing else listing)
    elif github:
        from wyfiwyg_cli.base.diagnostics import Diagnostic

        print_annotations(Diagnostic(**d) for r in results for d in r["diagnostics"])
    elif summaries:
        out(format_table(summaries))
    return worst_exit_code(codes)
