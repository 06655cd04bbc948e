"""`wyfiwyg watch SHOT… [--port N] [--open] [--optimize-time] [--no-serve]`: re-plan on every save and
show it (the library is wyfiwyg_cli.watch)."""

from __future__ import annotations

import os
import threading

import typer

from wyfiwyg_cli.commands._common import (
    complete_shot,
    err,
    handles_errors,
    note,
    out,
    report_error,
    terrain_option,
    warn,
)

DEFAULT_PORT = 8765
WAIT_STEP_S = 0.25  # the main thread's waits: short, so that Ctrl-C is taken at once


def _printer(serving: bool):
    """What the terminal says of each re-plan: with the page, a line (and the errors); without it, the
    summary table and every warning too."""
    import time

    from wyfiwyg_cli.commands.plan import format_table

    def report(outcome) -> None:
        file = outcome.section.file
        if outcome.error is not None:
            report_error(outcome.error)
            return
        summary = outcome.result.summary
        what = "re-timed" if outcome.retimed else "planned"
        for text in outcome.section.notes:
            note(file, text)
        if serving:
            err(f"{file}: {what} at {time.strftime('%H:%M:%S')}: {summary['duration_s']:.1f} s, "
                f"{len(summary['warnings'])} warnings, {summary['solve_time_s'] * 1000:.0f} ms")
            return
        err(f"{file}: {what} at {time.strftime('%H:%M:%S')}")
        for w in summary["warnings"]:
            warn(file, w)
        out(format_table([summary]))

    return report


def _watching(shots: list[str], on_change, stop: threading.Event, failed: list) -> threading.Thread:
    from wyfiwyg_cli.watch.files import watch_files

    def run():
        try:
            watch_files(shots, on_change, stop)
        except Exception as exc:  # noqa: BLE001 - the main thread reports it and ends
            failed.append(exc)

    return threading.Thread(target=run, name="wyfiwyg-watch-files", daemon=True)


@handles_errors
def command(
    shots: list[str] = typer.Argument(
        ..., autocompletion=complete_shot, help="Shot files to watch.", metavar="SHOT..."),
    port: int = typer.Option(DEFAULT_PORT, "--port", help="Serve the page at http://127.0.0.1:PORT/ (0: any free "
                             "port).", min=0, max=65535),
    open_page: bool = typer.Option(False, "--open", help="Open the page in the web browser."),
    optimize_time: bool = typer.Option(False, "--optimize-time", help="Also choose the missing keyframe times "
                                       "(the plain plan shows first, the re-timed one follows)."),
    no_serve: bool = typer.Option(False, "--no-serve", help="No page: print the summary table and warnings on "
                                  "every save instead."),
    terrain: str | None = terrain_option(),
):
    """Re-validate and re-plan shot files on every save. The page (on 127.0.0.1 only) updates itself: each
    shot's map, altitude, side view over the ground and progress, its keyframes asked and delivered, the
    summary and every warning, and a timeline that shows the camera's view at any time. A save that does
    not load or plan shows its errors and keeps the last good plan. Ctrl-C ends it."""
    from wyfiwyg_cli.base.errors import InputError, OutputError
    from wyfiwyg_cli.base.interrupt import abandon
    from wyfiwyg_cli.commands.plan import format_table
    from wyfiwyg_cli.watch.replan import Hub, PlanOptions, Replanner

    for path in shots:
        folder = os.path.dirname(os.path.abspath(path))
        if path == "-" or not os.path.isdir(folder):
            raise InputError(f"{path}: expected a shot file in a folder that exists (watch watches files)")
    hub = Hub(shots)
    replanner = Replanner(hub, PlanOptions(optimize_time=optimize_time, terrain=terrain), lambda s: format_table([s]),
                          _printer(serving=not no_serve))
    server = None
    if not no_serve:
        from wyfiwyg_cli.watch.server import WatchServer

        server = WatchServer(hub, port)
    stop, failed = threading.Event(), []
    watcher = _watching(shots, replanner.saved, stop, failed)
    try:
        watcher.start()  # before the first plans, so that a save while they run is seen
        for i in range(len(shots)):
            replanner.saved(i)
        replanner.start()
        if server is not None:
            server.start()
            err(f"serving {server.url} (Ctrl-C to stop)")
            if open_page:
                import webbrowser

                webbrowser.open(server.url)
        while watcher.is_alive():
            stop.wait(WAIT_STEP_S)
        if failed:
            raise OutputError(f"watching the shot files failed: {type(failed[0]).__name__}: {failed[0]}")
    finally:
        stop.set()
        if server is not None:
            server.stop()
        replanner.stop()
        abandon(replanner.worker)  # if it is still solving, the process ends without waiting for it
        watcher.join(timeout=1)
    return 0
