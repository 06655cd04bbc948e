from __future__ import annotations

import typer

from wyfiwyg_cli.commands._common import (
    annotations,
    complete_shot,
    err,
    format_option,
    handles_errors,
    note,
    out,
    out_json,
    print_annotations,
    report_error,
    shown,
    terrain_option,
    warn,
)


@handles_errors
def command(
    shots: list[str] = typer.Argument(
        ..., autocompletion=complete_shot, help="Shot files to check.", metavar="SHOT..."),
    as_json: bool = typer.Option(False, "--json", help="Print one result object per shot."),
    terrain: str | None = terrain_option(),
    fmt: str = format_option("validate"),
    strict: bool = typer.Option(False, "--strict", help="Exit 3 when a keyframe is certain to be missed (as "
                                "plan --strict, without solving)."),
    tolerance_m: float = typer.Option(0.5, "--tolerance-m", help="What counts as missed, m (as for plan)."),
    tolerance_deg: float = typer.Option(3.0, "--tolerance-deg", help="What counts as missed, deg."),
):
    """Parse and check shot files without solving: every problem as FILE:LINE:COL: key: what. Keyframes
    that no plan can reach (a pitch beyond the gimbal, a segment asked faster than the vehicle flies)
    are warnings, exit 3 with --strict."""
    from wyfiwyg_cli.base.diagnostics import of_error
    from wyfiwyg_cli.base.errors import WyfiwygError, worst_exit_code
    from wyfiwyg_cli.optimiser.plannable import precheck
    from wyfiwyg_cli.optimiser.reach import reach_warnings
    from wyfiwyg_cli.shotfile.checks import shot_diagnostics
    from wyfiwyg_cli.shotfile.hints import angle_notes
    from wyfiwyg_cli.shotfile.load import load_shot

    github = annotations(fmt, as_json)
    codes, results, diagnostics = [], [], []
    for path in shots:
        try:
            shot = load_shot(path, terrain=terrain)
            precheck(shot)  # what plan refuses before solving, so that a valid shot is one plan takes
        except Exception as exc:  # noqa: BLE001 - one bad file never stops the others
            code = report_error(exc)
            codes.append(code)
            found = of_error(exc, path)
            diagnostics += found
            lines = exc.lines() if isinstance(exc, WyfiwygError) else [f"internal error: {type(exc).__name__}: {exc}"]
            results.append({"file": path, "valid": False, "exit_code": code, "problems": lines,
                            "diagnostics": [d.to_dict() for d in found]})
            continue
        missed = reach_warnings(shot, tolerance_m, tolerance_deg)
        codes.append(3 if strict and missed else 0)
        for text in shot.warnings + missed:
            warn(path, text)
        notes = angle_notes(shot)
        for text in notes:
            note(shot.marks.where(text.path), text)
        found = shot_diagnostics(shot, shot.warnings + missed) + shot_diagnostics(shot, notes)
        diagnostics += found
        times = [round(t, 3) for t in shot.times]
        results.append({"file": path, "valid": True, "name": shot.name, "keyframes": len(shot.keyframes),
                        "duration_s": shot.duration, "keyframe_times_s": times, "warnings": shot.warnings + missed,
                        "diagnostics": [d.to_dict() for d in found]})
        heights = ""
        if shot.terrain is not None:
            results[-1]["keyframe_above_ground_m"] = [round(k.above_ground, 2) for k in shot.keyframes]
            heights = f"; above the ground {', '.join(f'{k.above_ground:.1f}' for k in shot.keyframes)} m"
        if not as_json and not github:
            out(shown(f"{path}: ok: '{shot.name}', {len(shot.keyframes)} keyframes, {shot.duration:.2f} s "
                      f"(times {', '.join(f'{t:g}' for t in times)}{heights})"))
    if as_json:
        out_json(results[0] if len(results) == 1 else results)
    elif github:
        print_annotations(diagnostics)
    if len(shots) > 1 and not as_json:
        err(f"{codes.count(0)} of {len(shots)} shots valid")
    return worst_exit_code(codes)
