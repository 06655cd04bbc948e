"""The one clock that every wait and stream loop over a link reads: monotonic seconds, the wall
clock, sleeping, and waiting for a file descriptor to become readable.

It is the real clock unless `set_rate` makes it run faster: the tests fly their simulated vehicles
(tests/mav_peer.py, which reads this clock too) at several times real speed. Every duration in the
program (timeouts, link-loss limits, setpoint rates, the tlog's stamps) is in this clock's seconds,
so a faster clock changes how long a flight takes on the wall, not what any check sees."""

from __future__ import annotations

import select as _select
import time as _time

_rate = 1.0
# Where a faster clock started: the real monotonic time, and this clock's monotonic and wall times.
_real0 = _mono0 = _time.monotonic()
_wall0 = _time.time()


def monotonic() -> float:
    if _rate == 1.0:
        return _time.monotonic()
    return _mono0 + (_time.monotonic() - _real0) * _rate


def time() -> float:
    """Seconds since the epoch: the real wall clock, or one that runs with `monotonic` when faster."""
    if _rate == 1.0:
        return _time.time()
    return _wall0 + (_time.monotonic() - _real0) * _rate


def sleep(seconds: float) -> None:
    _time.sleep(max(0.0, seconds) / _rate)


def wait_readable(fd: int, timeout: float) -> None:
    """Until `fd` has something to read or `timeout` seconds pass (sleeping instead where `fd` cannot
    be selected on)."""
    try:
        _select.select([fd], [], [], max(0.0, timeout) / _rate)
    except (OSError, ValueError):
        sleep(min(timeout, 0.01))


def set_rate(rate: float) -> None:
    """Run this clock `rate` times as fast as the real one from now on; back at 1 it is the real clock
    again (and jumps back to it). For tests, between flights: a wait in progress would be misled."""
    global _rate, _real0, _mono0, _wall0
    if rate <= 0:
        raise ValueError(f"clock rate must be positive, found {rate}")
    mono, wall = monotonic(), time()
    _real0, _mono0, _wall0, _rate = _time.monotonic(), mono, wall, float(rate)
