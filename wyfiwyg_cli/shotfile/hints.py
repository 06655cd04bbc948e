"""Notes about a valid shot that is likely not what its author meant: said, never refused."""

from __future__ import annotations

import math

from wyfiwyg_cli.base.diagnostics import Coded

# A heading beyond a full turn either way is read modulo 360 like any other, but is more likely a typo
# (720 for 72) than meant.
LIKELY_TYPO_DEG = 360.0
RADIANS_BOUND = 2 * math.pi  # every angle within a turn in radians, and some fractional: radians, likely


def _given(shot, key: str):
    """(keyframe, value) for each keyframe whose file gives `key` as a number."""
    for k, raw in zip(shot.keyframes, shot.raw.get("keyframes", []), strict=True):
        v = raw.get(key) if isinstance(raw, dict) else None
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            yield k, v


def heading_notes(shot) -> list[Coded]:
    """A note for each keyframe heading the file gives outside [-360, 360]."""
    return [Coded("heading-turns", f"{k.label}.heading: {h:g} is more than a full turn, read as {h % 360:g} "
                  "(modulo 360): a typo?", ("keyframes", k.index, "heading"))
            for k, h in _given(shot, "heading") if abs(h) > LIKELY_TYPO_DEG]


def radian_notes(shot) -> list[Coded]:
    """A note when every heading and pitch the file gives is within +-2 pi and some are
    fractional (`pitch: -0.35`, `heading: 1.57`): angles that look like radians, where degrees are read."""
    given = [(k, key, v) for key in ("heading", "pitch") for k, v in _given(shot, key)]
    if len(given) < 2 or not all(abs(v) <= RADIANS_BOUND for _, _, v in given) \
            or not any(v != round(v) for _, _, v in given):
        return []
    k, key, v = min(given, key=lambda g: g[0].index)
    return [Coded("angle-radians", f"keyframes: every heading and pitch given is within +-{RADIANS_BOUND:.2f} and "
                  f"some are fractional ({k.label}.{key} {v:g}): they look like radians, but angles are read as "
                  f"degrees ({v:g} rad would be {math.degrees(v):.0f} deg)", ("keyframes", k.index, key))]


def angle_notes(shot) -> list[Coded]:
    return heading_notes(shot) + radian_notes(shot)
