"""Progress of long work (re-timing searches, keep-out and ground rounds, waypoint fitting, a video's
frames), for whoever shows it. The library reports here; the CLI listens and draws a line on a
terminal's stderr; with no one listening (a script, a batch's worker process) a report costs a call."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

# listener(task, done, total): `task` has come `done` of `total` (None: unknown); done None: it ended.
Listener = Callable[[str, "float | None", "float | None"], None]
_LISTENERS: list[Listener] = []


def report(task: str, done: float | None, total: float | None = None) -> None:
    """`task` ("keep-out rounds") has come `done` of `total`; None for `done` ends it."""
    for listener in _LISTENERS:
        listener(task, done, total)


@contextmanager
def span(task: str) -> Iterator[None]:
    """The work inside reports `task` (a loop that may end early or raise): its end ends the task."""
    try:
        yield
    finally:
        report(task, None)


@contextmanager
def listening(listener: Listener) -> Iterator[None]:
    _LISTENERS.append(listener)
    try:
        yield
    finally:
        _LISTENERS.remove(listener)
