"""The `wyfiwyg` console script and `python -m wyfiwyg_cli`. Signals are set up before anything heavy
is imported, so that a Ctrl-C while the program starts ends it as quietly as one later."""

from __future__ import annotations


def run() -> None:
    import sys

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
