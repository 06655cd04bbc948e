"""The `wyfiwyg` console script and `python -m wyfiwyg_cli`. Signals are set up before anything heavy
is imported, so that a Ctrl-C while the program starts ends it as quietly as one later."""

from __future__ import annotations


def _standard_streams() -> None:
    """A process started with stdin, stdout or stderr closed (`>&-`) gets /dev/null in its place, so
    that no file opened later takes the number (and a solver's printf, or our output, lands in it).
    The stdout put there is read-only: whatever is printed fails as on a closed descriptor, and is
    reported in one line (fileio.to_stdout)."""
    import os
    import sys

    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
            continue
        except OSError:
            pass
        opened = os.open(os.devnull, os.O_WRONLY if fd == 2 else os.O_RDONLY)
        if opened != fd:
            os.dup2(opened, fd)
            os.close(opened)
        if fd == 1:
            sys.stdout = open(1, "w", encoding="utf-8", closefd=False)  # noqa: SIM115 - for the process's life


def run() -> None:
    import sys

    _standard_streams()
    try:
        from wyfiwyg_cli.base import interrupt
    except KeyboardInterrupt:  # before our handlers exist: Python's own turned the Ctrl-C into this
        import os

        sys.stderr.write("interrupted (Ctrl-C)\n")
        sys.stderr.flush()
        os._exit(130)
    interrupt.install()
    try:
        from wyfiwyg_cli.cli import main
    except KeyboardInterrupt as exc:
        sys.stderr.write("interrupted (Ctrl-C)\n" if not isinstance(exc, interrupt.Terminated) else
                         "terminated (SIGTERM)\n")
        interrupt.leave(interrupt.exit_code(exc), at_once=True)
    main()


if __name__ == "__main__":
    run()
