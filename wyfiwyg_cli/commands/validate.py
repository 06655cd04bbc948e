from __future__ import annotations

import typer

from wyfiwyg_cli.commands._common import err, handles_errors, out, out_json, report_error


@handles_errors
def command(
    shots: list[str] = typer.Argument(..., help="Shot files to check.", metavar="SHOT..."),
    as_json: bool = typer.Option(False, "--json", help="Print one result object per shot."),
):
    """Parse and check shot files without solving: every problem as FILE:LINE:COL: key: what."""
    from wyfiwyg_cli.errors import WyfiwygError, worst_exit_code
    from wyfiwyg_cli.plannable import precheck
    from wyfiwyg_cli.shot import load_shot

    codes, results = [], []
    for path in shots:
        try:
            shot = load_shot(path)
            precheck(shot)  # what plan refuses before solving, so that a valid shot is one plan takes
        except Exception as exc:  # noqa: BLE001 - one bad file never stops the others
            code = report_error(exc)
            codes.append(code)
            lines = exc.lines() if isinstance(exc, WyfiwygError) else [f"internal error: {type(exc).__name__}: {exc}"]
            results.append({"file": path, "valid": False, "exit_code": code, "problems": lines})
            continue
        codes.append(0)
        times = [round(t, 3) for t in shot.times]
        results.append({"file": path, "valid": True, "name": shot.name, "keyframes": len(shot.keyframes),
                        "duration_s": shot.duration, "keyframe_times_s": times})
        if not as_json:
            out(f"{path}: ok: '{shot.name}', {len(shot.keyframes)} keyframes, {shot.duration:.2f} s "
                f"(times {', '.join(f'{t:g}' for t in times)})")
    if as_json:
        out_json(results[0] if len(results) == 1 else results)
    if len(shots) > 1 and not as_json:
        err(f"{codes.count(0)} of {len(shots)} shots valid")
    return worst_exit_code(codes)
