"""What every command shares: error-to-exit-code mapping (the one place), output streams, options."""

from __future__ import annotations

import contextlib
import functools
import re
import sys
import traceback

import typer

from wyfiwyg_cli.base.errors import WyfiwygError
from wyfiwyg_cli.optimiser import budget

STATE = {"debug": False, "stdout_taken": False}


def origin_option(help_text: str = "LAT,LON,ALT (deg, deg, m AMSL) when the shot has no origin."):
    """The --origin option of every geographic command (parsed by geo.parse_origin_option)."""
    return typer.Option(None, "--origin", help=help_text)


def complete_profile(incomplete: str) -> list[str]:
    """Shell completion of a profile: the names (built-in, then the user's), or profile files."""
    from wyfiwyg_cli.shotfile.vehicle_files import SUFFIXES, is_file_name, names

    if is_file_name(incomplete) or incomplete.startswith("."):
        return complete_files(incomplete, SUFFIXES)
    return [n for n in names() if n.startswith(incomplete)] or complete_files(incomplete, SUFFIXES)


def complete_files(incomplete: str, suffixes: tuple[str, ...]) -> list[str]:
    """Shell completion of a file argument: the folders and the files with one of `suffixes` whose
    path begins with what is typed (hidden ones only when a dot is typed)."""
    import os

    folder, start = os.path.split(incomplete)
    try:
        entries = sorted(os.scandir(folder or "."), key=lambda e: e.name)
    except OSError:
        return []
    found = []
    for entry in entries:
        if not entry.name.startswith(start) or (entry.name.startswith(".") and not start.startswith(".")):
            continue
        if entry.is_dir():
            found.append(os.path.join(folder, entry.name) + "/")
        elif entry.name.endswith(suffixes):
            found.append(os.path.join(folder, entry.name))
    return found


def complete_shot(incomplete: str) -> list[str]:
    return complete_files(incomplete, (".yaml", ".yml"))


def complete_shot_or_plan(incomplete: str) -> list[str]:
    return complete_files(incomplete, (".yaml", ".yml", ".json"))


def vehicle_option():
    """The --vehicle option: plan a shot for another profile than the one its file names."""
    return typer.Option(None, "--vehicle", autocompletion=complete_profile,
                        help="Plan for this vehicle profile (a name `wyfiwyg profiles` lists, or a profile file) "
                        "instead of the shot's own.")


def terrain_option(help_text: str = "Terrain model (an SRTM .hgt or .hgt.zip tile, a GeoTIFF, or a folder of "
                                    "them) instead of the shot's own `terrain`."):
    """--terrain, of every command that reads shots (one terrain model for many shots) or flights."""
    return typer.Option(None, "--terrain", help=help_text)


def format_option(command: str):
    """--format github, of validate and plan: the results as GitHub Actions annotations on stdout."""
    return typer.Option("text", "--format", callback=_one_of("text", "github"),
                        help=f"text (default), or github: every problem and warning as a GitHub Actions "
                        f"workflow command on stdout, shown on its line of the shot file (instead of {command}'s "
                        "results; not with --json).")


def _one_of(*choices: str):
    def check(value: str) -> str:
        if value not in choices:
            raise typer.BadParameter(f"expected one of {', '.join(choices)}, found {value!r}")
        return value

    return check


def annotations(fmt: str, as_json: bool) -> bool:
    """Whether stdout takes GitHub annotations (--format github), which --json or `-o -` (take_stdout,
    first) would share it with."""
    if fmt == "github" and (as_json or STATE["stdout_taken"]):
        from wyfiwyg_cli.base.errors import InputError

        other = "--json" if as_json else "-o -"
        raise InputError(f"--format github and {other}: both would be written to stdout; give one")
    return fmt == "github"


def print_annotations(diagnostics) -> None:
    for d in diagnostics:
        out(d.github())


def _force_large(value: bool) -> bool:
    budget.configure(force=value, notify=err)
    return value


def force_large_option():
    """--force-large, of every command that plans or renders: run what the estimate refuses (set as the
    options are parsed, so that each command's estimates see it, with their warnings on stderr)."""
    return typer.Option(False, "--force-large", callback=_force_large,
                        help="Plan or render even when the estimated time or memory is too large (more than "
                        f"{budget.duration(budget.REFUSE_S)} or {budget.gigabytes(budget.REFUSE_BYTES)}, or half "
                        "the available memory).")


# What a terminal acts on rather than shows: C0 (escape sequences, a carriage return, a bell), DEL, C1, and
# the bidirectional overrides that reorder what is shown.
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def shown(text, newlines: bool = False) -> str:
    """`text` as the terminal is given it: every control character written out as Python writes it in a
    string (`\\x1b`, `\\n`), so that a name from a file or a vehicle cannot set the terminal's title,
    move its cursor or forge a line of its own; with `newlines`, the line breaks of a table stay. All
    terminal output comes through here (err, out); files keep the characters."""
    return _CONTROL.sub(lambda m: m.group() if newlines and m.group() == "\n" else repr(m.group())[1:-1], str(text))


def err(message: str = "") -> None:
    """Warnings, progress and the paths written go to stderr."""
    typer.echo(shown(message, newlines=True), err=True)


def show_debug_log(debug: bool) -> None:
    """--debug shows the package's debug log (what a solver printed) on stderr, where our own messages
    go; without it, nothing below a warning. Without --debug, and before anything has logged, logging
    is not imported: Python's default already drops the debug log, and start-up stays short."""
    if not debug and "logging" not in sys.modules:
        return
    import logging

    log = logging.getLogger("wyfiwyg_cli")
    if not any(getattr(h, "wyfiwyg_debug", False) for h in log.handlers):
        handler = logging.Handler()
        handler.emit = lambda record: err(handler.format(record))
        handler.wyfiwyg_debug = True
        log.addHandler(handler)
    log.setLevel(logging.DEBUG if debug else logging.WARNING)


def warn(source, message: str) -> None:
    """A warning about one input, worded the same way by every command: one line, whatever it names."""
    err(shown(f"{source}: warning: {message}"))


def note(source, message: str) -> None:
    err(shown(f"{source}: note: {message}"))


def wrote(path) -> None:
    """The path of a file written, as the user gave it (or as made from what they gave)."""
    if str(path) != "-":
        err(shown(f"wrote {path}"))


def take_stdout(output, as_json: bool) -> None:
    """`-o -`: the file written is stdout, so the results (a table) go to stderr, and --json, which
    would share stdout with the file, is a usage error. Every command with -o comes here first: an
    empty -o is exit 2 (no command takes it for its default name)."""
    if output is not None and not str(output):
        from wyfiwyg_cli.base.errors import InputError

        raise InputError('-o "": an empty file name; give a file name, or - for stdout')
    if str(output) != "-":
        return
    if as_json:
        from wyfiwyg_cli.base.errors import InputError

        raise InputError("-o - and --json: both would be written to stdout; give -o a file name")
    STATE["stdout_taken"] = True


def out(message: str = "", names=()) -> None:
    """Results go to stdout (to stderr when the file written is stdout), control characters shown
    escaped, and newlines too where they are in one of `names` (the user's, in a block of lines). A
    stdout that cannot take them is exit 1 in one line (fileio.to_stdout)."""
    message = str(message)
    for name in names:
        if _CONTROL.search(name):
            message = message.replace(name, shown(name))
    message = shown(message, newlines=True)
    if STATE["stdout_taken"]:
        typer.echo(message, err=True)
        return
    from wyfiwyg_cli.base.fileio import to_stdout

    to_stdout(lambda: typer.echo(message))


def out_json(obj) -> None:
    from wyfiwyg_cli.base.fileio import dumps_strict_json

    out(dumps_strict_json(obj, indent=2))


def is_terminal(stream=None) -> bool:
    stream = stream or sys.stderr
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def shows_progress(fn):
    """A command whose long work shows progress at a terminal (not with its --json)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with showing_progress(kwargs.get("as_json", kwargs.get("json_out", False))):
            return fn(*args, **kwargs)

    return wrapper


@contextlib.contextmanager
def showing_progress(quiet: bool = False):
    """The library's progress reports (base/progress.py) as lines on stderr, each saying what it does and
    how far, while the work inside runs: at a terminal only, and not with --json (`quiet`). rich colours
    them only on a terminal and not at all with NO_COLOR set; the lines go when the work is done."""
    if quiet or not is_terminal():
        yield
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

    from wyfiwyg_cli.base.progress import listening

    tasks: dict[str, int] = {}

    def show(task: str, done, total) -> None:
        if done is None:
            if task in tasks:
                bar.remove_task(tasks.pop(task))
            return
        if task not in tasks:
            tasks[task] = bar.add_task(shown(task), total=total)
        bar.update(tasks[task], completed=done, total=total)

    columns = (TextColumn("{task.description}", markup=False), BarColumn(), TaskProgressColumn(
        "{task.completed:.0f}/{task.total:.0f}", text_format_no_percentage="{task.completed:.0f}"),
        TimeElapsedColumn())
    # Our own lines on stderr are printed above the progress lines; so is stdout when it is the same
    # terminal, and left alone otherwise (rich would send it to the progress lines' stream).
    with Progress(*columns, console=Console(stderr=True, highlight=False), transient=True,
                  redirect_stdout=is_terminal(sys.stdout)) as bar, listening(show):
        yield


STDOUT_CLOSED = 141  # 128 + SIGPIPE: what a Unix tool killed by writing to a closed pipe exits with


def stdout_closed(exc: BaseException) -> bool:
    """Whether `exc` is stdout's reader having gone (`wyfiwyg profiles | head -1`), a normal end, and not
    a link's socket closed: then stdout is pointed at /dev/null, so that nothing written or flushed
    later (Python's own flush at exit) fails again."""
    if not isinstance(exc, BrokenPipeError):
        return False
    import select

    from wyfiwyg_cli.base.fileio import silence_stdout

    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        if not any(events & select.POLLERR for _, events in poller.poll(0)):  # a pipe without a reader
            return False
        silence_stdout()
    except (AttributeError, OSError, ValueError):  # no real descriptor (a test runner's stream)
        return False
    return True


def report_error(exc: BaseException) -> int:
    """Print an error the way the CLI contract says and return its exit code."""
    if stdout_closed(exc):
        return STDOUT_CLOSED
    if isinstance(exc, WyfiwygError):
        for line in exc.lines():
            err(shown(f"error: {line}" if not line.startswith(("error", "warning")) else line))
        if STATE["debug"]:
            traceback.print_exception(exc, file=sys.stderr)
        return exc.exit_code
    from wyfiwyg_cli.base.interrupt import interrupt_in

    exc = interrupt_in(exc) or exc
    if isinstance(exc, KeyboardInterrupt):
        from wyfiwyg_cli.base.interrupt import Terminated, exit_code

        err("terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted (Ctrl-C)")
        return exit_code(exc)
    err(shown(f"internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)"))
    if STATE["debug"]:
        traceback.print_exception(exc, file=sys.stderr)
    return 1


def handles_errors(fn):
    """Wrap a command: WyfiwygError -> its exit code, anything else -> exit 1, never a traceback."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from wyfiwyg_cli.base.interrupt import rearm

        STATE["stdout_taken"] = False
        rearm()
        try:
            code = fn(*args, **kwargs)
        except typer.Exit:
            raise
        except (WyfiwygError, Exception, KeyboardInterrupt) as exc:  # noqa: BLE001 - the one mapping
            raise typer.Exit(report_error(exc)) from None
        raise typer.Exit(code or 0)

    return wrapper
