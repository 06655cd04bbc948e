"""`watch --optimize-time`'s re-timing, in a process of its own so that a newer save ends it at once:
reads a pickled Shot on stdin (from its parent, the watcher), prints {"times", "change"} or
{"error": lines} as JSON. `python -m wyfiwyg_cli.watch.retime TOLERANCE_M TOLERANCE_DEG`."""

from __future__ import annotations

import json
import pickle
import sys


def main(argv: list[str]) -> int:
    from wyfiwyg_cli.base.errors import WyfiwygError
    from wyfiwyg_cli.optimiser.timing import optimize_untimed

    shot = pickle.load(sys.stdin.buffer)  # noqa: S301 - written by our own parent process
    try:
        retimed = optimize_untimed(shot, tolerance_m=float(argv[0]), tolerance_deg=float(argv[1]))
        answer = {"times": retimed.shot.times.tolist(), "change": retimed.change()}
    except WyfiwygError as exc:
        answer = {"error": exc.lines()}
    except Exception as exc:  # noqa: BLE001 - said on the page, as any other command's internal error
        answer = {"error": [f"internal error: {type(exc).__name__}: {exc}"]}
    sys.stdout.write(json.dumps(answer))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
