"""The `wyfiwyg` command line: a thin typer layer over the library (see shared CLI contract)."""

from __future__ import annotations

import importlib

import typer

from wyfiwyg_cli import __version__
from wyfiwyg_cli.commands._common import STATE

app = typer.Typer(
    name="wyfiwyg",
    help="What you fly is what you get: design an aerial video shot as camera keyframes, get a smooth, "
    "feasible quadrotor + gimbal trajectory, preview it, export it, fly it.\n\n"
    "Exit codes: 0 done, 1 runtime failure, 2 bad input or usage, 3 result misses what it must.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

# command name -> module in wyfiwyg_cli.commands that defines `command`
COMMANDS = {
    "validate": "validate",
    "plan": "plan",
    "optimize-time": "optimize_time",
    "profiles": "profiles",
    "schema": "schema",
    "export": "export",
    "fly": "fly",
    "preview": "preview",
    "import-flight": "import_flight",
    "compare": "compare",
}


def _version(value: bool):
    if value:
        typer.echo(f"wyfiwyg {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks of errors (for bug reports)."),
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version."),
):
    STATE["debug"] = debug


for _name, _module in COMMANDS.items():
    _mod = importlib.import_module(f"wyfiwyg_cli.commands.{_module}")
    app.command(_name, help=_mod.command.__doc__)(_mod.command)


def _typer_handled(exc: SystemExit, code: int) -> int:
    """The exit code of what typer handled itself, outside the commands' one mapping: an interrupt
    while it parses (a silent 130, SIGTERM too) and a closed stdout while it prints help (exit 1)."""
    from wyfiwyg_cli.commands._common import STDOUT_CLOSED, report_error

    ctx = exc.__context__
    if isinstance(ctx, typer.Exit) and isinstance(ctx.__cause__, KeyboardInterrupt):
        return report_error(ctx.__cause__)
    if isinstance(ctx, BrokenPipeError):  # only help goes to stdout then (rich points it at /dev/null)
        return STDOUT_CLOSED
    return code


def main() -> None:
    """The console script (see wyfiwyg_cli.__main__.run, which also covers the imports)."""
    import sys

    from wyfiwyg_cli.commands._common import STDOUT_CLOSED, stdout_closed
    from wyfiwyg_cli.interrupt import leave

    code = 0
    try:
        app()
    except SystemExit as exc:
        code = _typer_handled(exc, exc.code if isinstance(exc.code, int) else 1)
    try:
        sys.stdout.flush()  # here, not in Python's finalisation, which reports a closed pipe as ignored
    except BrokenPipeError as exc:
        code = STDOUT_CLOSED if stdout_closed(exc) else code
    leave(code)
