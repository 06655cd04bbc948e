"""Commands a vehicle refuses for now, tried again for a bounded time, saying why. On PX4 SITL an arm
was TEMPORARILY_REJECTED while its estimate settled (from start to ~4.5 s: "Preflight Fail: heading
estimate invalid"), and the MISSION mode right after arming ("Switching to Mission is currently not
available": its navigator checks the mission again on arming, valid ~0.1 s later). Any other refusal
ends the flight, with the vehicle's reasons."""

from __future__ import annotations

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.mavlink.link import result_words
from wyfiwyg_cli.mavlink.modes import CMD_DO_SET_MODE, mode_params

CMD_ARM = 400
TEMPORARILY_REJECTED = 1  # MAV_RESULT
RETRY_S = 10.0  # how long a temporary refusal is tried again
MODE_RETRY_S = 3.0  # a mode: PX4 disarms 10 s after an arm without a take-off (COM_DISARM_PRFLT)
RETRY_PERIOD_S = 1.0
MODE_RETRY_PERIOD_S = 0.25
TEXTS_BEFORE_S = 5.0  # an arm: the vehicle's reasons said this long before the first attempt count too
REASONS_S = 0.1  # PX4 SITL's STATUSTEXTs came after its refusal: listened for before saying why


def accepted(link, attempt, pause, what: str, on_note=None, retry_s: float = RETRY_S,
             period_s: float = RETRY_PERIOD_S, reasons_before_s: float = TEXTS_BEFORE_S) -> int:
    """`attempt()` sends the command once and returns its MAV_RESULT (raises LinkError when
    unanswered); `pause(seconds)` between tries. Returns how many times it was refused before it was
    accepted; raises LinkError with the vehicle's reasons (its STATUSTEXTs from `reasons_before_s`
    before the first try) otherwise."""
    start = clock.monotonic()
    refused = 0
    while True:
        result = attempt()
        if result == 0:
            return refused
        pause(REASONS_S)
        said = link.texts_since(start - reasons_before_s)
        why = f" ({'; '.join(said[-3:])})" if said else ""
        waited = clock.monotonic() - start
        if result != TEMPORARILY_REJECTED or waited + period_s > retry_s:
            tried = f" after trying for {waited:.1f} s" if refused else ""
            raise LinkError(f"the vehicle refused {what}{tried}: {result_words(result)}{why}")
        refused += 1
        if on_note is not None and refused == 1:
            on_note(f"{what} temporarily rejected{why}: trying again (for up to {retry_s:g} s)")
        pause(period_s - REASONS_S)


def arm(link, on_note=None, retry_s: float = RETRY_S) -> int:
    """`accepted` for arming with COMMAND_LONG, listening between tries (no setpoints need to flow)."""
    return accepted(link, lambda: link.command(CMD_ARM, (1,), what="arming"), lambda s: listen(link, s), "arming",
                    on_note, retry_s)


def set_mode(link, name: str, on_note=None, retry_s: float = MODE_RETRY_S) -> int:
    """`accepted` for a mode (modes.set_mode, tried again while refused for now)."""
    return accepted(link, lambda: link.command(CMD_DO_SET_MODE, mode_params(link.firmware, name),
                                               what=f"the {name} mode"),
                    lambda s: listen(link, s), f"the {name} mode", on_note, retry_s, MODE_RETRY_PERIOD_S, 0.0)


def listen(link, seconds: float) -> None:
    """Receive (and keep the GCS heartbeat going) for `seconds`."""
    deadline = clock.monotonic() + seconds
    while (left := deadline - clock.monotonic()) > 0:
        link.send_gcs_heartbeat()
        link.recv((), min(left, 0.5))
