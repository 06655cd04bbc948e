"""The safe abort: whatever ends a flight early (Ctrl-C, a lost link, leaving the corridor, any
error) commands a hold before the tool exits, so the vehicle is never left without a command."""

from __future__ import annotations

import contextlib
import signal
import threading

from wyfiwyg_cli.base.errors import LinkError, WyfiwygError
from wyfiwyg_cli.mavlink.modes import HOLD, set_mode

HOLD_TIMEOUT = 0.3


class LinkLost(LinkError):
    """No heartbeat from the vehicle within the link timeout."""


class CorridorExit(LinkError):
    """The vehicle left the corridor around the plan."""


class PilotTookOver(LinkError):
    """Someone else changed the vehicle's mode: the tool stops and commands nothing more."""


@contextlib.contextmanager
def _sigint_ignored():
    """A second Ctrl-C must not interrupt the hold command itself."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def command_hold(link) -> str:
    """Try each hold mode of the firmware, quickly; says what happened (never raises)."""
    refusals = []
    with _sigint_ignored():
        for name in HOLD.get(link.firmware, ("LOITER",)):
            try:
                set_mode(link, name, timeout=HOLD_TIMEOUT, retries=2)
                return f"commanded {name} (acknowledged)"
            except LinkError as exc:
                refusals.append(exc.message)
            except OSError as exc:
                refusals.append(f"cannot send: {exc}")
    return ("hold command not confirmed (" + "; ".join(refusals) + "); the vehicle's own failsafe applies")


def confirmed(held: str) -> bool:
    """Whether command_hold's answer says the vehicle acknowledged the hold."""
    return held.startswith("commanded ")


@contextlib.contextmanager
def holds_on_failure(link, on_hold=None):
    """Run a flight step; on any failure or interruption command a hold, then raise LinkError (exit 1)
    that says why and what the vehicle was told, or let Ctrl-C / SIGTERM go on (exit 130 / 143)."""
    try:
        yield
    except PilotTookOver as exc:
        raise PilotTookOver(exc.message, [exc.message, "abort: stopped streaming; the vehicle stays in the "
                                          "mode it was put in"]) from exc
    except BaseException as exc:
        held = command_hold(link)
        if on_hold is not None:
            on_hold(held)
        if isinstance(exc, KeyboardInterrupt):
            raise
        reason = exc.message if isinstance(exc, WyfiwygError) else f"{type(exc).__name__}: {exc}"
        lines = exc.lines() if isinstance(exc, WyfiwygError) else [reason]
        kind = type(exc) if isinstance(exc, LinkError) else LinkError
        raise kind(f"{reason}; {held}", [*lines, f"abort: {held}"]) from exc
