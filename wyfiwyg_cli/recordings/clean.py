"""From a reader's `Track` to a clean `Recording`: one local frame, time order, and every defect a
real log has (bad values, repeated timestamps, GPS glitches, the time on the ground, gaps) handled
and reported in a note, never silently."""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.track import Recording, Track
from wyfiwyg_cli.shotfile.types import MAX_COORDINATE_M

# A jump faster than this between two samples is a GPS glitch: no camera drone flies at 60 m/s.
MAX_PLAUSIBLE_SPEED = 60.0  # m/s
# Slack for position noise when deciding whether the vehicle could have reached a sample.
JUMP_SLACK = 2.0  # m
# Take-off: the first time the vehicle is this far above where the log starts.
TAKEOFF_RISE = 1.0  # m
# A log that starts (or ends) higher than this above home starts (ends) in flight: more than the
# barometer drifts on the ground.
IN_THE_AIR = 5.0  # m
# A pause in the samples this long (and many times the usual spacing) is reported as a gap.
MIN_GAP = 1.0  # s
# Fewer samples than this between two gaps (or a gap and an end) are damaged timestamps.
STRAY_RUN = 3


def localise(track: Track, origin: Origin | None) -> tuple[np.ndarray, Origin | None]:
    """ENU positions in the frame of `origin` (given) or else the one the track names."""
    if track.enu is not None:
        if origin is not None and track.origin is not None and origin != track.origin:
            lat, lon, alt = geo.enu_to_geodetic(track.enu, track.origin)
            return geo.geodetic_to_enu(lat, lon, alt, origin), origin
        return np.asarray(track.enu, float), origin or track.origin
    frame = origin or track.origin
    if frame is None:  # readers of geodetic files always name a take-off point
        raise InputError(f"{track.file}: no origin for its geographic positions; pass --origin LAT,LON,ALT")
    lat, lon, alt = (track.geodetic[:, i] for i in range(3))
    if track.relative_alt:
        alt = alt + frame.alt
    return geo.geodetic_to_enu(lat, lon, alt, frame), frame


def prepare(
    track: Track, origin: Origin | None = None, start: float | None = None, end: float | None = None
) -> Recording:
    """Clean a track into a recording. `start`/`end` are seconds from the log's first sample."""
    if not track.timed and (start is not None or end is not None):
        raise InputError(
            f"{'--start' if start is not None else '--end'}: {track.file} is a mission without times, "
            "which cannot be cut by time"
        )
    if len(track.heading_rad) and not np.isfinite(track.heading_rad).any():
        raise InputError(f"{track.file}: no camera or body heading in the log ({track.angle_source})")
    position, frame = localise(track, origin)
    notes = list(track.notes)
    n_read = len(position)
    t = np.asarray(track.t, float)
    heading = np.asarray(track.heading_rad, float)
    pitch = np.asarray(track.pitch_rad, float)
    holds = track.holds

    keep = np.all(np.isfinite(position), axis=1) & np.isfinite(heading) & np.isfinite(pitch)
    if track.timed:
        keep &= np.isfinite(t)
    if not keep.all():
        notes.append(f"dropped {int((~keep).sum())} samples with missing or non-finite values")
    # A shot's positions stay within MAX_COORDINATE_M of its origin: farther is a damaged sample.
    far = keep & ~np.all(np.abs(np.where(keep[:, None], position, 0.0)) <= MAX_COORDINATE_M, axis=1)
    if far.any():
        notes.append(f"dropped {int(far.sum())} samples farther than {MAX_COORDINATE_M / 1000:g} km from the "
                     "origin (a shot's positions stay within it)")
        keep &= ~far
    t, position, heading, pitch = t[keep], position[keep], heading[keep], pitch[keep]
    holds = holds[keep] if holds is not None else None
    log_zero = 0.0
    on_ground = (False, False)

    if track.timed and len(t):
        t, position, heading, pitch = _time_order(t, position, heading, pitch, notes)
        stray = _strays(t)
        if stray.any():
            notes.append(
                f"dropped {int(stray.sum())} samples whose timestamps stand apart from the rest "
                f"(damaged times, up to {np.abs(t[stray] - np.median(t)).max():.0f} s away)"
            )
            t, position, heading, pitch = t[~stray], position[~stray], heading[~stray], pitch[~stray]
        log_zero = float(t[0]) if len(t) else 0.0
        sel = np.ones(len(t), bool)
        if start is not None:
            sel &= t >= log_zero + start
        if end is not None:
            sel &= t <= log_zero + end
        if not sel.all():
            notes.append(f"kept {int(sel.sum())} of {len(t)} samples between --start and --end")
        t, position, heading, pitch = t[sel], position[sel], heading[sel], pitch[sel]
        bad = _glitches(t, position) if track.sensed else np.zeros(len(t), bool)
        if bad.any():
            jumps = np.linalg.norm(np.diff(position, axis=0), axis=1)
            steps = np.diff(t)
            worst = int(np.argmax(jumps / np.maximum(steps, 1e-9)))
            notes.append(
                f"dropped {int(bad.sum())} samples that jump {jumps[worst]:.0f} m in {steps[worst]:.2g} s "
                f"(GPS glitches, faster than {MAX_PLAUSIBLE_SPEED:g} m/s), first at "
                f"{t[bad][0] - log_zero:.1f} s"
            )
            t, position, heading, pitch = t[~bad], position[~bad], heading[~bad], pitch[~bad]
        if track.vehicle_log and len(t) > 1:
            height = position[:, 2] + _home_height(track, frame)
            on_ground = (bool(height[0] <= IN_THE_AIR), bool(height[-1] <= IN_THE_AIR))
            sel = _airborne(height)
            if not sel.all():
                lo, hi = np.flatnonzero(sel)[[0, -1]]
                parts = []
                if lo > 0:
                    parts.append(f"{t[lo] - t[0]:.1f} s before take-off")
                if hi < len(t) - 1:
                    parts.append(f"{t[-1] - t[hi]:.1f} s after landing")
                notes.append(f"dropped {int((~sel).sum())} samples on the ground ({' and '.join(parts)})")
                t, position, heading, pitch = t[sel], position[sel], heading[sel], pitch[sel]

    if len(t) < 2:
        raise InputError(
            f"{track.file}: fewer than two usable samples ({len(t)} left of {n_read} read); "
            "a shot needs at least two keyframes"
        )
    heading = np.unwrap(heading) if track.timed else heading
    gaps: list[tuple[float, float]] = []
    if track.timed:
        log_start = float(t[0] - log_zero)
        t = t - t[0]
        for i in np.flatnonzero(np.diff(t) > _gap_limit(t)):
            gaps.append((float(t[i]), float(t[i + 1])))
        if gaps:
            longest = max(b - a for a, b in gaps)
            notes.append(
                f"{len(gaps)} gap(s) without samples (longest {longest:.1f} s, first at "
                f"{gaps[0][0] + log_start:.1f} s)"
            )
    else:
        log_start = 0.0
    return Recording(
        file=track.file,
        format=track.format,
        t=t,
        position=position,
        heading_rad=heading,
        pitch_rad=pitch,
        origin=frame,
        angle_source=track.angle_source,
        timed=track.timed,
        holds=holds,
        log_start=log_start,
        samples_read=n_read,
        gaps=gaps,
        on_ground=on_ground,
        notes=notes,
        shot=track.shot,
    )


def _time_order(t, position, heading, pitch, notes):
    order = np.argsort(t, kind="stable")
    if np.any(np.diff(order) < 0):
        notes.append(f"sorted {int(np.sum(np.diff(t) < 0))} samples that came out of time order")
    t, position, heading, pitch = t[order], position[order], heading[order], pitch[order]
    _, first = np.unique(t, return_index=True)
    if len(first) < len(t):
        notes.append(
            f"dropped {len(t) - len(first)} samples with repeated timestamps (kept the first of each)"
        )
    return t[first], position[first], heading[first], pitch[first]


def _gap_limit(t: np.ndarray) -> float:
    return max(MIN_GAP, 10 * float(np.median(np.diff(t))))


def _strays(t: np.ndarray) -> np.ndarray:
    """Samples in runs of fewer than STRAY_RUN, cut off from the rest by gaps: a damaged timestamp
    (a log's clock does not jump away and back)."""
    if len(t) < 2:
        return np.zeros(len(t), bool)
    run = np.concatenate([[0], np.cumsum(np.diff(t) > _gap_limit(t))])
    size = np.bincount(run)
    if size.max() < STRAY_RUN:
        return np.zeros(len(t), bool)
    return size[run] < STRAY_RUN


def _glitches(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Samples no vehicle could have reached. Each jump faster than the plausible speed starts a run of
    bad samples that ends at the first sample reachable from the last good one; when none is (the
    log started in a glitch), the part before the jump is the bad one."""
    bad = np.zeros(len(t), bool)
    if len(t) < 2:
        return bad
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    i = 0
    for j in np.flatnonzero(speed > MAX_PLAUSIBLE_SPEED) + 1:  # one pass per glitch, not per sample
        if j <= i or bad[j]:
            continue
        good = j - 1
        reach = (
            np.linalg.norm(p[j:] - p[good], axis=1) <= MAX_PLAUSIBLE_SPEED * (t[j:] - t[good]) + JUMP_SLACK
        )
        if reach.any():
            back = j + int(np.argmax(reach))
            bad[j:back] = True
            i = back
        else:
            bad[:j] = True
            i = j
    return bad


def _home_height(track: Track, frame: Origin | None) -> float:
    """Height of `frame`'s ground above the take-off point the log names (its home), to judge the
    ground by the height above home: a log may start in the air, or be cut with --start."""
    if frame is None or track.origin is None or track.relative_alt:
        return 0.0
    return frame.alt - track.origin.alt


def _airborne(height: np.ndarray) -> np.ndarray:
    """From the last sample on the ground before take-off to the first one after landing (both kept,
    so the shot starts and ends where the vehicle stood); `height` is above home. An end higher
    than IN_THE_AIR is in flight: nothing is cut there."""
    keep = np.ones(len(height), bool)
    keep[: _take_off(height)] = False
    keep[len(height) - _take_off(height[::-1]) :] = False
    return keep


def _take_off(height: np.ndarray) -> int:
    """Index of the last sample on the ground before the first take-off (0: none or in the air)."""
    ground = height[0]
    if ground > IN_THE_AIR:
        return 0
    above = np.flatnonzero(height > ground + TAKEOFF_RISE)
    if not len(above):
        return 0
    low = np.flatnonzero(height[: above[0]] <= ground + 0.2 * TAKEOFF_RISE)
    return int(low[-1]) if len(low) else 0
