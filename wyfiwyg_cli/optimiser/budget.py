"""What a plan or a render will cost, estimated before it starts: a warning with the expected time and
memory above one threshold, exit 2 naming the cause above a higher one (--force-large insists), and
how many plans may run side by side in the memory there is.

Calibrated on this 2-core machine (2026-12-15, bench/bench.py's synthetic shots): OSQP plans take
0.5 s and 240 MB at 5 000 stages, 3.9 s and 0.9 GB at 30 000 (the bench's largest), 17 s and 1.7 GB
at 60 000; with a keyframe more than every 50 stages OSQP fails and PIQP takes over, at about 3 ms
and 1.7x the memory a stage (10 000 keyframes over 90 000 stages: 324 s, 3.7 GB). Each fence side and
max_distance side is a row at every stage, and rows of many sides cost more each (the factorisation
fills in): 16 sides add 0.16 GB and 3.7 s at 30 000 stages, 1 000 sides 1.2 GB and 20 s at 1 200. A video frame
costs about 75 ns a pixel to render and encode, and 3 bytes per 1 000 pixels of MP4.

Keep-out objects a plan can reach (keepout.reachable; farther ones cost nothing) are sampled at every
stage: 264 of them 100 to 300 m from a 60 s shot's path added 63 MB and 1.3 s, some 200 bytes and 4 us
a stage each. Where the path runs near one (its rows, the rounds) a stage costs 5 to 12 kB and 70 to
270 us more: 60, 200 and 500 boxes 3 to 40 m from that path added 56 MB and 0.9 s, 138 MB and 3 s,
520 MB and 11 s.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

from wyfiwyg_cli.base import progress
from wyfiwyg_cli.base.errors import InputError

WARN_S, REFUSE_S = 30.0, 600.0
WARN_BYTES, REFUSE_BYTES = 1 << 30, 5 << 29  # 1 GiB, 2.5 GiB
_BASE_BYTES = 90e6  # the interpreter with numpy, scipy and the solvers
_STAGE_BYTES = 27e3
_OSQP_STAGE_S = 1.0e-4  # and the factorisation outgrows the cache: x (1 + stages / 40 000)
_FALLBACK_STAGE_S = 3e-3
_HALFPLANE_BYTES, _HALFPLANE_S = 330.0, 8e-6  # per side and stage, x (1 + sides / 500) and (1 + sides / 1 000)
_FALLBACK_DENSITY = 0.02  # keyframes per stage beyond which OSQP fails and PIQP solves
_OBJECT_STAGE_BYTES, _OBJECT_STAGE_S = 200.0, 4e-6  # per keep-out object within reach and stage
_NEAR_STAGE_BYTES, _NEAR_STAGE_S = 10e3, 2e-4  # per stage near an object, and the object
_FALLBACK_MEMORY = 1.7
_PIXEL_S = 75e-9
_MP4_PIXEL_BYTES = 3e-3

_STATE = {"force": False, "notify": None, "warned": None}


@dataclass(frozen=True)
class Estimate:
    what: str  # "planning reveal.yaml (400 stages, 5 keyframes)"
    seconds: float
    bytes: float
    remedy: str  # what makes it smaller


def configure(force: bool = False, notify=None) -> None:
    """--force-large (run whatever the estimate), and where warnings go (the CLI: stderr)."""
    _STATE.update(force=force, notify=notify, warned=None)


def plan_estimate(name: str, stages: int, keyframes: int, sides: int = 0, objects: int = 0,
                  near: int = 0) -> Estimate:
    """One QP over `stages` stages with `keyframes` cost points, a horizontal envelope (the fence and
    the max_distance polygon) of `sides` half-planes, `objects` keep-out objects within reach and
    `near` stages near one (counted once per object: keepout.load)."""
    fallback = keyframes > _FALLBACK_DENSITY * stages
    per_stage = _FALLBACK_STAGE_S if fallback else _OSQP_STAGE_S * (1 + stages / 40_000)
    memory = _BASE_BYTES + stages * _STAGE_BYTES * (_FALLBACK_MEMORY if fallback else 1.0)
    rows = stages * sides
    what = f"{stages} stages, {keyframes} keyframes" + (f", {sides} fence and max_distance sides" if sides else "")
    what += f", {objects} keep-out object{'s' * (objects > 1)} within reach" if objects else ""
    scene_s = stages * objects * _OBJECT_STAGE_S + near * _NEAR_STAGE_S
    scene_bytes = stages * objects * _OBJECT_STAGE_BYTES + near * _NEAR_STAGE_BYTES
    return Estimate(f"planning {name} ({what})",
                    stages * per_stage + rows * _HALFPLANE_S * (1 + sides / 1000) + scene_s,
                    memory + rows * _HALFPLANE_BYTES * (1 + sides / 500) + scene_bytes,
                    "shorten or split the shot, raise timing.dt or space the keyframes"
                    + (", or give a fence of fewer sides" if sides else "")
                    + (", or fewer keep-out objects near the path (keep_out: false)" if objects else ""))


def stage_count(duration: float, dt: float) -> int:
    """The planner's stages for a shot of `duration` at timing.dt (the unit of every plan estimate)."""
    return max(2, int(round(duration / dt)))


def shot_estimate(shot, stages: int | None = None) -> Estimate:
    """A plan of `shot`, on its own stages or on `stages` (a search's grid)."""
    stages = stage_count(shot.duration, shot.timing.dt) if stages is None else stages
    objects = near = 0
    if any(o.keep_out for o in shot.scene):
        from wyfiwyg_cli.optimiser.keepout import load

        objects, near = load(shot, stages)
    return plan_estimate(shot.file, stages, len(shot.keyframes), len(shot.limits.halfplanes()[1]), objects, near)


def render_estimate(name: str, frames: int, width: int, height: int, gif: bool = False) -> Estimate:
    """A video of `frames` frames: the encoded MP4 is held in memory before its atomic write, a GIF's
    palette frames all are."""
    pixels = frames * width * height
    held = pixels * (1.0 if gif else _MP4_PIXEL_BYTES)
    return Estimate(f"rendering {name} ({frames} frames of {width}x{height})", pixels * _PIXEL_S,
                    _BASE_BYTES + held + 3 * width * height * 4, "lower --fps or --width")


def available_bytes() -> float:
    """Memory the system can give without swapping (MemAvailable), or the free pages elsewhere."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def refuse_bytes() -> float:
    return min(REFUSE_BYTES, available_bytes() / 2)


def _over(seconds: float, nbytes: float) -> list[str]:
    """What of the higher thresholds `seconds` and `nbytes` pass."""
    over = []
    if seconds > REFUSE_S:
        over.append(f"more than {duration(REFUSE_S)}")
    if nbytes > refuse_bytes():
        over.append(f"more than {gigabytes(refuse_bytes())} of memory")
    return over


class TooLarge(InputError):
    """Work over the budget, refused unless --force-large (exit 2)."""

    code = "too-large"


def check(estimate: Estimate) -> None:
    """Warn above the lower thresholds; exit 2 above the higher ones unless --force-large."""
    size = f"an expected {duration(estimate.seconds)} and {gigabytes(estimate.bytes)}"
    over = _over(estimate.seconds, estimate.bytes)
    if over and not _STATE["force"]:
        raise TooLarge(f"{estimate.what}: {size}, {' and '.join(over)}: {estimate.remedy}, or pass "
                       "--force-large to run it anyway")
    if (over or estimate.seconds > WARN_S or estimate.bytes > WARN_BYTES) and _STATE["notify"] is not None:
        if _STATE["warned"] != estimate:  # time optimisation checks its shot, then plans it: one warning
            _STATE["notify"](f"warning: {estimate.what}: {size}")
        _STATE["warned"] = estimate


_clock = time.monotonic  # (what a search's time is measured by)


class Search:
    """The budget of a search of many plans (time optimisation, the nearest feasible timing): `plan`'s,
    for the whole search. Before each plan, its memory as `plan` checks its own, and the search's time
    so far with the plan's: above the higher thresholds the search ends with exit 2, saying how far it
    got, unless --force-large. (Its plans warn nothing: the shot's own plan warned.)"""

    def __init__(self, what: str):
        self.what = what  # "fitting the timing of reveal.yaml"
        self.start = _clock()
        self.plans = 0

    def charge(self, estimate: Estimate) -> None:
        spent = _clock() - self.start
        over = _over(spent + estimate.seconds, estimate.bytes)
        if over and not _STATE["force"]:
            raise TooLarge(f"{self.what}: {self.plans} plans in {duration(spent)}; the next, {estimate.what}, an "
                           f"expected {duration(estimate.seconds)} and {gigabytes(estimate.bytes)}, would take it "
                           f"to {' and '.join(over)}: {estimate.remedy}, or pass --force-large to search on")
        self.plans += 1
        progress.report(f"{self.what}: plans", self.plans)


def parallel_jobs(estimates: list[Estimate], wanted: int) -> tuple[int, str | None]:
    """How many plans may run at once: at most `wanted`, and the largest of them together within half
    the available memory (one always runs); with the note that says why, when fewer."""
    if wanted <= 1 or len(estimates) <= 1:
        return wanted, None
    budget = available_bytes() / 2
    sizes = sorted((e.bytes for e in estimates), reverse=True)
    jobs = 1
    while jobs < min(wanted, len(sizes)) and sum(sizes[: jobs + 1]) <= budget:
        jobs += 1
    if jobs >= min(wanted, len(sizes)):
        return jobs, None
    return jobs, (f"note: {jobs} parallel job{'s' if jobs > 1 else ''} instead of {min(wanted, len(sizes))}: "
                  f"the largest plans need an estimated {gigabytes(sum(sizes[:jobs + 1]))} together, half the "
                  f"available memory is {gigabytes(budget)}")


def duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.0f} h"


def gigabytes(n: float) -> str:
    return f"{n / 1e9:.1f} GB"
