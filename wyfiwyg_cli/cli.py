"""The `wyfiwyg` command line: a thin typer layer over the library (docs/cli.md is its contract)."""

from __future__ import annotations

import importlib
import re

import typer
from typer.core import TyperArgument, TyperCommand, TyperOption

from wyfiwyg_cli.base import __version__
from wyfiwyg_cli.commands._common import STATE, show_debug_log

REFERENCE = ("Reference: docs/cli.md (commands, options, exit codes, outputs) and docs/shot-format.md "
             "(shot files) in the wyfiwyg repository.")

app = typer.Typer(
    name="wyfiwyg",
    help="What you fly is what you get: design an aerial video shot as camera keyframes, get a smooth, "
    "feasible quadrotor + gimbal trajectory, preview it, export it, fly it.\n\n"
    "Exit codes: 0 done, 1 runtime failure, 2 bad input or usage, 3 result misses what it must.",
    epilog=REFERENCE,
    no_args_is_help=True,
    add_completion=True,  # --install-completion, --show-completion: typer's, for bash, zsh, fish, PowerShell
    pretty_exceptions_enable=False,
    # Plain help, as a man page has it: rich's panels show Python type names and cut summaries.
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)

# command name -> (module in wyfiwyg_cli.commands that defines `command`, one-line summary for the list)
COMMANDS = {
    "validate": ("validate", "Check shot files without solving."),
    "plan": ("plan", "Solve shots into trajectories and write plan files."),
    "optimize-time": ("optimize_time", "Re-time a shot's keyframes for a smoother plan."),
    "profiles": ("profiles", "List the vehicle profiles and their limits."),
    "schema": ("schema", "Print the JSON Schema of shot files."),
    "export": ("export", "Write a mission, camera tour or trajectory file."),
    "fly": ("fly", "Preflight, then fly a plan over MAVLink."),
    "preview": ("preview", "Draw a shot sheet, contact sheet, video and tour."),
    "import-flight": ("import_flight", "Turn a recorded flight into a shot."),
    "compare": ("compare", "Measure how far a flown log strayed from its plan."),
    "watch": ("watch", "Re-plan shots on every save and show them on a page."),
}

# Value names in help, by option or argument (a command's own entry first); without one an option is
# named after itself (--gradient GRADIENT) and a whole number is N.
METAVARS = {
    "--out": "FILE", "--output": "FILE", "--params": "FILE", "--tlog": "FILE", "--param-record": "FILE",
    "--plot": "FILE", "--out-dir": "DIR", "--origin": "LAT,LON,ALT", "--vehicle": "PROFILE",
    "--connect": "URL", "--tolerance-m": "M", "--corridor": "M", "--max-home-distance": "M",
    "--tolerance-deg": "DEG", "--pitch": "DEG", "--interval": "SECONDS", "--offset": "SECONDS",
    "--link-timeout": "SECONDS", "--ready-timeout": "SECONDS", "--rate": "HZ", "--fps": "FPS",
    "--width": "PX", "--dpi": "DPI", "--baud": "BAUD", "--time-weight": "W", "--rtol": "X",
    "import-flight --start": "T0", "import-flight --end": "T1", "source": "SHOT|PLAN",
}


def _metavar(command: str, param) -> str:
    names = [o for o in param.opts if o.startswith("--")] or [param.name]
    for key in (f"{command} {names[0]}", names[0]):
        if key in METAVARS:
            return METAVARS[key]
    if isinstance(param, TyperOption) and param.type_descriptor.annotation is int:
        return "N"
    return names[0].lstrip("-").upper().replace("-", "_")


def _range_words(help_text: str) -> str:
    """typer writes bounds as x>=0 and 1<=x<=3; a man page says at least 0, 1 to 3."""
    help_text = re.sub(r"(?<=[\[; ])(-?[\d.]+)<=x<=(-?[\d.]+)", r"\1 to \2", help_text)
    help_text = re.sub(r"(?<=[\[; ])x>=(-?[\d.]+)", r"at least \1", help_text)
    return re.sub(r"(?<=[\[; ])x<=(-?[\d.]+)", r"at most \1", help_text)


class ManCommand(TyperCommand):
    """A command whose help names values as a man page does (FILE, N, SECONDS), flags with no value."""

    def __init__(self, name, **kwargs):
        super().__init__(name, **kwargs)
        for param in self.params:
            if param.metavar is None and not getattr(param, "is_flag", False):
                param.metavar = _metavar(name, param)

    def collect_usage_pieces(self, ctx) -> list[str]:
        pieces = [self.options_metavar] if self.options_metavar else []
        for param in self.get_params(ctx):
            if isinstance(param, TyperArgument):
                name = param.metavar + ("..." if param.nargs != 1 and not param.metavar.endswith("...") else "")
                pieces.append(name if param.required else f"[{name}]")
        return pieces

    def format_options(self, ctx, formatter) -> None:
        args, opts = [], []
        for param in self.get_params(ctx):
            if isinstance(param, TyperArgument):
                args.append((param.metavar, param.help or ""))
            elif not param.hidden:
                record = param.get_help_record(ctx)
                if record is not None:
                    opts.append((record[0], _range_words(record[1])))
        for title, rows in (("Arguments", args), ("Options", opts)):
            if rows:
                with formatter.section(title):
                    formatter.write_dl(rows)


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
    show_debug_log(debug)
    if not debug:
        import warnings

        # A library's warning (numpy's overflow, a deprecation) prints a source line that tells the user
        # nothing: what matters reaches them as our own message; --debug shows them all.
        warnings.simplefilter("ignore")


for _name, (_module, _summary) in COMMANDS.items():
    _mod = importlib.import_module(f"wyfiwyg_cli.commands.{_module}")
    app.command(_name, cls=ManCommand, help=_mod.command.__doc__, short_help=_summary, epilog=REFERENCE)(
        _mod.command)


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

    from wyfiwyg_cli.base.errors import OutputError
    from wyfiwyg_cli.base.fileio import stdout_failure, to_stdout
    from wyfiwyg_cli.base.interrupt import exit_code, leave, leaving
    from wyfiwyg_cli.commands._common import STDOUT_CLOSED, report_error, stdout_closed

    code = 0
    try:
        try:
            app()
        except SystemExit as exc:
            code = _typer_handled(exc, exc.code if isinstance(exc.code, int) else 1)
        except OSError as exc:  # help or a usage message that stdout could not take (click lets it by)
            code = report_error(exc if isinstance(exc, BrokenPipeError) else stdout_failure(exc))
    except KeyboardInterrupt as exc:  # a signal just as the command ended
        code = exit_code(exc)
    leaving(code)  # from here a signal ends the process at once, with this code
    try:
        # Here, not in Python's finalisation, which reports a closed pipe as ignored.
        to_stdout(lambda: sys.stdout.flush())
    except BrokenPipeError as exc:
        code = STDOUT_CLOSED if stdout_closed(exc) else code
    except OutputError as exc:
        code = code or report_error(exc)
    leave(code)
