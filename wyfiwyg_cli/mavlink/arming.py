"""Arming, with the retries a PX4 needs: while its estimate settles it answers an arm with
TEMPORARILY_REJECTED (its SITL from start to ~4.5 s, "Preflight Fail: heading estimate invalid"), so
such a refusal is tried again for a bounded time, saying why; any other refusal ends the flight."""

from __future__ import annotations

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.mavlink.link import result_words

CMD_ARM = 400
TEMPORARILY_REJECTED = 1  # MAV_RESULT
RETRY_S = 10.0  # how long a temporary refusal is tried again
RETRY_PERIOD_S = 1.0
TEXTS_BEFORE_S = 5.0  # the vehicle's reasons said this long before the first attempt count too


def arm(link, attempt, pause, on_note=None, retry_s: float = RETRY_S) -> int:
    """Arm with `attempt()` (sends one arm command, returns its MAV_RESULT, raises LinkError when
    unanswered), calling `pause(seconds)` between tries. Returns how many times it was refused before
    it was accepted; raises LinkError with the vehicle's reasons (its STATUSTEXTs) otherwise."""
    start = clock.monotonic()
    refused = 0
    while True:
        result = attempt()
        if result == 0:
            return refused
        said = link.texts_since(start - TEXTS_BEFORE_S)
        why = f" ({'; '.join(said[-3:])})" if said else ""
        waited = clock.monotonic() - start
        if result != TEMPORARILY_REJECTED or waited + RETRY_PERIOD_S > retry_s:
            tried = f" after trying for {waited:.1f} s" if refused else ""
            raise LinkError(f"the vehicle refused arming{tried}: {result_words(result)}{why}")
        refused += 1
        if on_note is not None:
            on_note(f"arming temporarily rejected{why}: trying again (for up to {retry_s:g} s)")
        pause(RETRY_PERIOD_S)


def arm_waiting(link, on_note=None, retry_s: float = RETRY_S) -> int:
    """`arm` with COMMAND_LONG, listening between tries (when no setpoints need to flow)."""
    return arm(link, lambda: link.command(CMD_ARM, (1,), what="arming"), lambda s: _listen(link, s), on_note,
               retry_s)


def _listen(link, seconds: float) -> None:
    deadline = clock.monotonic() + seconds
    while (left := deadline - clock.monotonic()) > 0:
        link.send_gcs_heartbeat()
        link.recv((), min(left, 0.5))
