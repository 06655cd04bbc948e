"""`wyfiwyg preview SHOT|PLAN… [--out-dir DIR] [--video] [--format png|svg|pdf]`: pictures of a shot before it
is flown. Heavy libraries are imported by the preview modules, when the command runs."""

from __future__ import annotations

from pathlib import Path

import typer

from wyfiwyg_cli.base.fileio import check_out_dir, check_outputs, file_stem, output_path
from wyfiwyg_cli.commands._common import (
    complete_shot_or_plan,
    err,
    force_large_option,
    handles_errors,
    note,
    origin_option,
    out_json,
    report_error,
    shows_progress,
    terrain_option,
    warn,
)


def output_names(inputs: list[str], out_dir: Path, fmt: str, video_fmt: str | None) -> dict:
    """Every file each input will produce; inputs whose outputs would collide are exit 2 up front."""
    from wyfiwyg_cli.base.errors import InputError

    stems = [file_stem(p) for p in inputs]
    seen: dict[str, str] = {}
    for path, stem in zip(inputs, stems, strict=True):
        if stem in seen:
            raise InputError(f"{path} and {seen[stem]} would both be previewed as {out_dir / stem}.*: "
                             "rename one or preview them separately")
        seen[stem] = path
    per_input = [{"contact": output_path(out_dir, s, f".contact.{fmt}"), "kml": output_path(out_dir, s, ".tour.kml"),
                  "video": output_path(out_dir, s, "") if video_fmt else None} for s in stems]
    sheet = output_path(out_dir, "+".join(stems), f".sheet.{fmt}")
    videos = [output_path(out_dir, f["video"].name, f".{ext}") for f in per_input if f["video"]
              for ext in ("mp4", "gif")]
    check_outputs([(str(p), str(p)) for p in [sheet, *videos] + [f[k] for f in per_input for k in ("contact", "kml")]],
                  inputs)
    return {"sheet": sheet, "inputs": per_input}


def _load_all(inputs: list[str], origin, tolerance_m: float, tolerance_deg: float, terrain: str | None) -> list:
    """Every input, or exit with the worst code after reporting each failure (no partial overlay)."""
    from wyfiwyg_cli.base.errors import WyfiwygError, worst_exit_code
    from wyfiwyg_cli.optimiser.planfile import load_shot_or_plan

    results, codes = [], []
    for path in inputs:
        try:
            results.append(load_shot_or_plan(path, origin=origin, tolerance_m=tolerance_m,
                                             tolerance_deg=tolerance_deg, terrain=terrain))
        except WyfiwygError as exc:
            codes.append(report_error(exc))
    if codes:
        raise typer.Exit(worst_exit_code(codes))
    for path, r in zip(inputs, results, strict=True):
        for w in r.warnings:
            warn(path, w)
        for text in r.notes:
            note(path, text)
    return results


@handles_errors
@shows_progress
def command(
    inputs: list[str] = typer.Argument(
        ..., autocompletion=complete_shot_or_plan, help="Shots (YAML) or plan files (*.plan.json); several are "
                                       "overlaid on one sheet.", metavar="SHOT|PLAN..."),
    out_dir: Path = typer.Option(Path("."), "--out-dir", help="Folder for the files written (made if missing)."),
    fmt: str = typer.Option("png", "--format", "-f", help="Figure format: png, svg or pdf."),
    video: bool = typer.Option(False, "--video", help="Also render the whole shot as the camera sees it."),
    fps: float = typer.Option(15.0, "--fps", help="Video frame rate.", min=1.0, max=120.0),
    video_fmt: str = typer.Option("mp4", "--video-format",
                                  help="mp4 (bundled ffmpeg; GIF if it fails) or gif."),
    width: int = typer.Option(640, "--width", help="Video frame width, px (height from the camera aspect).",
                              min=64, max=3840),
    dpi: float = typer.Option(100.0, "--dpi", help="Figure resolution (PNG pixels per inch).",
                              min=20, max=600),
    origin: str | None = origin_option("LAT,LON,ALT (deg, deg, m AMSL) for the Google Earth tour when the shot "
                                       "has no origin."),
    tolerance_m: float = typer.Option(0.5, "--tolerance-m", help="Missed-keyframe tolerance when planning a "
                                      "shot, m.", min=0),
    tolerance_deg: float = typer.Option(3.0, "--tolerance-deg", help="Missed-keyframe tolerance, deg.",
                                        min=0),
    as_json: bool = typer.Option(False, "--json", help="Print the files written as JSON."),
    force_large: bool = force_large_option(),
    terrain: str | None = terrain_option(),
):
    """Pictures of a shot before it is flown: a shot sheet (map coloured by speed over the terrain
    model's relief, a side view over the ground, altitude, progress curves, speeds, angles and force use
    against their limits), a keyframe contact sheet (the frame
    asked for beside the frame delivered), a Google Earth tour (KML) when the shot has an origin, and
    with --video an MP4 of the camera's view. Several inputs are overlaid on one sheet."""
    from wyfiwyg_cli.base.errors import InputError
    from wyfiwyg_cli.base.geo import parse_origin_option
    from wyfiwyg_cli.preview import plots
    from wyfiwyg_cli.preview import video as video_mod

    if fmt not in plots.FORMATS:
        raise InputError(f"--format: expected one of {', '.join(plots.FORMATS)}, found {fmt!r}")
    if video_fmt not in video_mod.FORMATS:
        raise InputError(f"--video-format: expected one of {', '.join(video_mod.FORMATS)}, "
                         f"found {video_fmt!r}")
    check_out_dir(out_dir)
    names = output_names(inputs, out_dir, fmt, video_fmt if video else None)
    origin_opt = parse_origin_option(origin) if origin is not None else None
    results = _load_all(inputs, origin_opt, tolerance_m, tolerance_deg, terrain)
    if video:
        from wyfiwyg_cli.optimiser.budget import check

        for r in results:  # every video's, before the first file is written
            check(video_mod.cost(r, fps, width, video_fmt))

    written: list[dict] = []

    def wrote(kind: str, path: Path, source: str | None = None) -> None:
        err(f"wrote {path}")
        written.append({"kind": kind, "path": str(path), **({"input": source} if source else {})})

    wrote("sheet", plots.save_figure(plots.shot_sheet(results, dpi=dpi), names["sheet"], fmt))
    for path, r, files in zip(inputs, results, names["inputs"], strict=True):
        _per_input(path, r, files, fmt, dpi, wrote)
        if video:
            made = _video(r, files["video"], fps, width, video_fmt)
            if made.warning:
                warn(path, made.warning)
            wrote("video", made.path, path)
    if as_json:
        out_json({"files": written})
    return 0


def _per_input(path: str, result, files: dict, fmt: str, dpi: float, wrote) -> None:
    from wyfiwyg_cli.base.fileio import write_atomic
    from wyfiwyg_cli.export.formats import require_finite_trajectory
    from wyfiwyg_cli.export.kml import kml_document
    from wyfiwyg_cli.preview import contact, plots

    wrote("contact", plots.save_figure(contact.contact_sheet(result, dpi=dpi), files["contact"], fmt), path)
    if result.shot.origin is None:
        note(path, "no origin, so no Google Earth tour (add `origin:` to the shot or pass --origin)")
        return
    require_finite_trajectory(result.trajectory, result.shot.origin, result.shot.name)
    kml = kml_document(result.trajectory, result.shot.origin, result.shot.name, tour=True)
    wrote("kml", write_atomic(files["kml"], kml), path)


def _video(result, stem: Path, fps: float, width: int, video_fmt: str):
    from wyfiwyg_cli.preview.video import write_video

    return write_video(result, stem, fps, width, video_fmt)
