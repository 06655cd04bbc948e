"""Loading a shot file: YAML with file:line marks, the checks, then what the format fills in (look_at
resolved into heading and pitch at its keyframe, headings unwrapped along the shot, missing keyframe
times at cruise pace)."""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.diagnostics import Coded
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.fileio import read_input
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.base.textread import decode_utf8
from wyfiwyg_cli.shotfile import vehicle_files
from wyfiwyg_cli.shotfile.checks import (
    COORD_LIMITS,
    TOP_KEYS,
    Checker,
    Problems,
    check_times,
    found_text,
    inside_envelope,
    inside_object,
    read_keyframe,
    read_limits,
    read_scene,
    read_vehicle,
    simplified_fence,
)
from wyfiwyg_cli.shotfile.pace import segment_nominal_durations
from wyfiwyg_cli.shotfile.types import (
    DEFAULT_CLEARANCE,
    DEFAULT_WEIGHTS,
    MAX_WEIGHT,
    NADIR_TOLERANCE,
    VERSIONS,
    Camera,
    Keyframe,
    Shot,
    Timing,
    Weights,
)
from wyfiwyg_cli.shotfile.yamlmarks import Marks, file_error, load_yaml


def parse_shot(data, marks: Marks, *, resolve_times: bool = True, vehicle: str | None = None,
               terrain: str | None = None) -> Shot:
    """Validate parsed YAML and build a Shot. Raises InputError with every problem found. `vehicle`
    names a profile that replaces the file's own (which is still checked); `terrain` a terrain model
    that replaces the file's own `terrain` (a path from the current folder, as --terrain gives it)."""
    names = {}
    if isinstance(data, dict) and isinstance(data.get("keyframes"), list):
        for i, k in enumerate(data["keyframes"]):
            if isinstance(k, dict) and isinstance(k.get("name"), (str, int)) and not isinstance(k.get("name"), bool):
                names[i] = str(k["name"])
    problems = Problems(marks, names)
    for path, first_line, position in marks.duplicates:
        problems.at(position, path, f"duplicate key (first at line {first_line})", code="duplicate-key")
    for path, chars in marks.oversized:
        problems.add(path, f"expected a number of usual size, found an integer of {chars} digits")
    if marks.oversized:  # read as 0: checking on would talk about a number the file does not have
        problems.raise_if_any()
    ch = Checker(problems)
    if data is None:
        problems.add((), "the file is empty: expected a shot mapping", code="empty-file")
        problems.raise_if_any()
    top = ch.mapping((), data, set(TOP_KEYS), required=("version", "keyframes"))
    if top is None:
        problems.raise_if_any()
    version = top.get("version", 1)
    if version not in VERSIONS or isinstance(version, bool):
        problems.add(("version",), f"expected the integer 1 or 2 (the versions this tool reads), found "
                     f"{found_text(version)}", code="unsupported-version")
        version = max(VERSIONS)

    file = marks.file
    name = Path(file).stem if file not in ("-", "<string>") else "shot"
    if "name" in top:
        name = ch.text(("name",), top["name"]) or name

    origin, alt_given = None, False
    if "origin" in top:
        o = ch.mapping(("origin",), top["origin"], {"lat", "lon", "alt"}, required=("lat", "lon"))
        if o is not None:
            lat = ch.number(("origin", "lat"), o.get("lat"), lo=-90, hi=90) if "lat" in o else None
            lon = ch.number(("origin", "lon"), o.get("lon"), lo=-180, hi=180) if "lon" in o else None
            alt = ch.number(("origin", "alt"), o.get("alt", 0.0), **COORD_LIMITS)
            if None not in (lat, lon, alt):
                origin = Origin(lat, lon, alt)
            alt_given = "alt" in o
    terrain_path = terrain
    if terrain is None and "terrain" in top:
        given = ch.text(("terrain",), top["terrain"])
        if given is not None:  # relative to the shot file, as a file's own references are
            folder = Path(marks.file).parent if marks.file not in ("-", "<string>") else Path()
            terrain_path = str(folder / given)

    here = None if marks.file == "-" else Path(marks.file).parent  # a profile file is the shot's neighbour
    veh = read_vehicle(ch, top.get("vehicle"), lookup=lambda name: vehicle_files.find(name, here))
    if vehicle is not None:
        veh = vehicle_files.option_profile(vehicle)
    limits = read_limits(ch, top.get("limits"), version, terrain=terrain_path is not None)

    timing = Timing()
    if "timing" in top:
        timing = None
        t = ch.mapping(("timing",), top["timing"], {"dt", "start", "end"})
        if t is not None:
            dt = ch.number(("timing", "dt"), t.get("dt", 0.05), lo=0.005, hi=1.0)
            start = ch.choice(("timing", "start"), t.get("start", "rest"), ("rest", "free"))
            end = ch.choice(("timing", "end"), t.get("end", "rest"), ("rest", "free"))
            if None not in (dt, start, end):
                timing = Timing(dt=dt, start=start, end=end)

    wvals = dict(DEFAULT_WEIGHTS)
    if "weights" in top:
        w = ch.mapping(("weights",), top["weights"], set(DEFAULT_WEIGHTS))
        if w is not None:
            for key in DEFAULT_WEIGHTS:
                if key in w:
                    # No smoothness at all would leave the QP without curvature between keyframes.
                    lo = 1 / MAX_WEIGHT if key == "smoothness" else 0
                    v = ch.number(("weights", key), w[key], lo=lo, lo_open=key == "time", mag=MAX_WEIGHT)
                    if v is not None:
                        wvals[key] = v
    weights = Weights(**wvals)

    camera = None
    if veh is not None:
        camera = Camera(hfov=veh.camera_hfov, aspect=veh.camera_aspect)
    if "camera" in top:
        c = ch.mapping(("camera",), top["camera"], {"hfov", "aspect"})
        if c is not None:  # checked even when the vehicle, which gives the defaults, is not valid
            hfov = ch.number(("camera", "hfov"), c["hfov"], lo=0, lo_open=True, hi=179) if "hfov" in c else None
            aspect = ch.number(("camera", "aspect"), c["aspect"], lo=0, lo_open=True) if "aspect" in c else None
            if camera is not None:  # (a value that failed is reported: this camera is never used then)
                camera = Camera(math.radians(hfov) if hfov is not None else camera.hfov,
                                aspect if aspect is not None else camera.aspect)

    scene = read_scene(ch, top.get("scene"), version, limits.clearance if limits is not None else DEFAULT_CLEARANCE,
                       terrain=terrain_path is not None)

    # One slot per keyframe in the file: None where it is not a mapping, NaN in what failed, so that the
    # checks across keyframes run on what is there (a shot with any problem is never built).
    slots: list[Keyframe | None] = []
    raw_kfs = top.get("keyframes")
    if "keyframes" in top:
        if not isinstance(raw_kfs, list) or len(raw_kfs) < 2:
            found = f"a list of {len(raw_kfs)}" if isinstance(raw_kfs, list) else found_text(raw_kfs)
            problems.add(("keyframes",), f"expected a list of at least 2 keyframes, found {found}")
        else:
            slots = [read_keyframe(ch, i, raw) for i, raw in enumerate(raw_kfs)]
    ground, ground_alt, warnings = None, None, []
    if terrain_path is not None and origin is None:
        problems.add(("terrain",) if "terrain" in top else (), "a terrain model needs the shot's origin: add "
                     "`origin: {lat: …, lon: …, alt: …}`", key="terrain" in top, code="missing-key")
    elif terrain_path is not None and limits is not None:
        try:
            ground, ground_alt, warnings = _on_the_ground(terrain_path, origin, alt_given, limits, slots, problems)
            # The take-off point's height AMSL is the model's where the file gives none: every altitude
            # written AMSL (the exports, the plan file's origin) is then on the ground, not at sea level.
            origin = Origin(origin.lat, origin.lon, ground_alt)
            scene, placed = place_on_the_ground(scene, slots, ground, ground_alt)
            warnings += placed
        except InputError as exc:
            if terrain is not None:  # --terrain: the option's own message
                raise InputError(f"--terrain: {exc.message}") from None
            problems.add(("terrain",), exc.message, code="terrain-model")
            problems.raise_if_any()
    else:
        warnings = _flat_ground_note(slots)
        need = "above_ground needs a terrain model (terrain: PATH in the shot, or --terrain PATH)"
        for k in slots:
            if k is not None and k.above_ground is not None:
                problems.add(("keyframes", k.index, "above_ground"), need, key=True, code="needs-terrain")
            if k is not None and k.look_at_above_ground is not None:
                problems.add(("keyframes", k.index, "look_at", "above_ground"), need, key=True,
                             code="needs-terrain")
    for k in slots:
        if limits is not None and k is not None and np.all(np.isfinite(k.position)):
            why = inside_envelope(limits, k.position)
            if why:
                problems.add(("keyframes", k.index, "position"), f"keyframe is {why}", code="keyframe-outside")
        if k is not None and np.all(np.isfinite(k.position)):
            why = inside_object(scene, k.position)
            if why:
                problems.add(("keyframes", k.index, "position"), f"keyframe is {why}", code="keyframe-outside")
    if resolve_times and slots:
        check_times(slots, timing.min_gap if timing is not None else None, problems)
    problems.raise_if_any()
    limits, fence_warnings = simplified_fence(limits, slots)

    shot = Shot(name=name, file=file, vehicle=veh, limits=limits, timing=timing, weights=weights,
                camera=camera, keyframes=slots, origin=origin, scene=scene, version=version, raw=top, marks=marks,
                warnings=warnings + fence_warnings, terrain=ground, ground_alt=ground_alt)
    _resolve_angles(shot)
    if resolve_times:
        fill_times(shot)
    return shot


PAIRWISE_MAX = 256  # keyframes measured pair by pair; beyond, by their projections
FLAT_NOTE_SPAN_M = 1000.0  # a shot wider than this without a terrain model is told the ground is flat
GROUND_MARGIN_M = 1000.0  # around the keyframes and the take-off point: the approach, the return, overshoot


def attach_terrain(shot: Shot, path: str) -> None:
    """A terrain model for the checks of a shot planned without one (`fly --terrain` of such a plan):
    the keyframes stay where they are; `up` is from origin.alt."""
    if shot.origin is None:
        raise InputError("--terrain: a terrain model needs the shot's origin (add one, or pass --origin)")
    try:
        shot.terrain = _ground_around(path, shot.origin, shot.keyframes)
    except InputError as exc:
        raise InputError(f"--terrain: {exc.message}") from None
    shot.ground_alt = shot.origin.alt


def _ground_around(path: str, origin: Origin, keyframes):
    """The terrain model over the keyframes and the take-off point, GROUND_MARGIN_M around them. A
    plan's verification reads its shot again at once: an unchanged file gives the same model."""
    from wyfiwyg_cli.terrain.load import load_terrain
    from wyfiwyg_cli.terrain.model import Extent

    en = np.array([[0.0, 0.0]] + [k.position[:2] for k in keyframes])
    extent = Extent.around(en[:, 0], en[:, 1], margin=GROUND_MARGIN_M)
    try:
        st = os.stat(path)
    except OSError:  # the reader says what is wrong
        st = None
    if st is None or not stat.S_ISREG(st.st_mode):  # a folder's files may change under an unchanged folder
        return load_terrain(path, origin, extent)
    key = (str(Path(path).resolve()), st.st_size, st.st_mtime_ns, origin, extent)
    if key not in _GROUNDS:
        _GROUNDS.clear()  # one model at a time: a batch plans its shots in separate processes
        _GROUNDS[key] = load_terrain(path, origin, extent)
    return _GROUNDS[key]


_GROUNDS: dict = {}  # the last file's model, while its size and time stay (a Terrain is read-only)


def _diameter(points: np.ndarray) -> float:
    """The largest distance between two of `points` (n x 2). Beyond PAIRWISE_MAX points (an imported
    flight's tens of thousands of keyframes, whose pair table would take gigabytes) the widest of
    their projections on directions a degree apart: short of it by at most 1 - cos(0.5 deg), 4e-5."""
    if len(points) <= PAIRWISE_MAX:
        return float(np.max(np.linalg.norm(points[:, None] - points[None], axis=-1)))
    angles = np.radians(np.arange(180.0))
    along = (points - points.mean(axis=0)) @ np.stack([np.cos(angles), np.sin(angles)])
    return float(np.max(along.max(axis=0) - along.min(axis=0)))


def _flat_ground_note(slots) -> list[str]:
    """Without a model the ground is the take-off point's plane: say so where that is a long way."""
    en = np.array([k.position[:2] for k in slots if k is not None and np.all(np.isfinite(k.position[:2]))])
    if len(en) < 2:
        return []
    span = _diameter(en)
    if span <= FLAT_NOTE_SPAN_M:
        return []
    return [Coded("flat-ground", f"the keyframes span {span / 1000:.1f} km and the shot has no terrain model: the "
                  "ground is taken as flat at the take-off height (give one with `terrain: PATH` or --terrain, "
                  "e.g. an SRTM tile)")]


def _on_the_ground(path: str, origin: Origin, alt_given: bool, limits, slots, problems: Problems):
    """The terrain model around the shot, the take-off point's height AMSL, and the warnings: keyframes
    given above the ground placed, those below the clearance lifted to it, those below the ground
    reported."""
    kfs = [k for k in slots if k is not None and np.all(np.isfinite(k.position[:2]))]
    ground = _ground_around(path, origin, kfs)
    at_origin = float(ground.height(0.0, 0.0))
    warnings = []
    ground_alt = origin.alt if alt_given else at_origin
    if alt_given and abs(origin.alt - at_origin) > ground.vertical_error_m:
        warnings.append(Coded("origin-altitude", f"origin.alt {origin.alt:g} m is {origin.alt - at_origin:+.1f} m from "
                              f"the terrain model's ground at the origin ({at_origin:.1f} m AMSL), more than the "
                              f"model's own error ({ground.vertical_error_m:g} m): a take-off from a roof, or an "
                              "origin typed wrong? `up` is measured from origin.alt", ("origin", "alt")))
    clearance = limits.ground_clearance
    for k in kfs:
        under = float(ground.height(k.position[0], k.position[1]))
        if k.above_ground is not None:
            if not math.isfinite(k.above_ground):
                continue
            k.position[2] = under + k.above_ground - ground_alt
        above = ground_alt + k.position[2] - under
        if above < 0:
            problems.add(("keyframes", k.index, "position"), f"keyframe is {-above:.1f} m below the ground of the "
                         f"terrain model ({under:.1f} m AMSL there)", code="below-ground")
        elif above < clearance - 1e-9:
            k.position[2] += clearance - above
            warnings.append(Coded("keyframe-lifted", f"{k.label} lifted by {clearance - above:.2f} m to "
                                  f"limits.ground_clearance ({clearance:g} m above the ground)",
                                  ("keyframes", k.index)))
            above = clearance
        k.above_ground = above
    return ground, ground_alt, warnings


def place_on_the_ground(scene: list, slots, ground, ground_alt: float) -> tuple[list, list[str]]:
    """Boxes and cylinders given a center [e, n] and above_ground, and look_at points given
    {position: [e, n], above_ground}, placed on the terrain model (`up` from `ground_alt`); the flat
    preview-only `ground` element left out (the model is the shot's ground). An object reaches from
    its above_ground over the lowest ground under its footprint to its height over the highest: on a
    slope it is kept out whole."""
    import dataclasses

    from wyfiwyg_cli.shotfile.scene import footprint_points

    out, warnings = [], []
    for o in scene:
        if o.kind == "ground":
            warnings.append(f"scene '{o.name}': the flat `ground` element is left out: the terrain model is the "
                            "shot's ground")
            continue
        if o.above_ground is not None and np.all(np.isfinite(o.center[:2])) and math.isfinite(o.above_ground):
            pts = footprint_points(o, float(ground.spacing))
            h = ground.height(pts[:, 0], pts[:, 1]) - ground_alt
            bottom, top = float(h.min()) + o.above_ground, float(h.max()) + o.above_ground + float(o.size[2])
            o = dataclasses.replace(o, center=np.array([o.center[0], o.center[1], (bottom + top) / 2]),
                                    size=np.array([o.size[0], o.size[1], top - bottom]))
        out.append(o)
    for k in slots:
        if k is not None and k.look_at_above_ground is not None and k.look_at is not None \
                and np.all(np.isfinite(k.look_at[:2])) and math.isfinite(k.look_at_above_ground):
            k.look_at[2] = float(ground.height(k.look_at[0], k.look_at[1])) - ground_alt + k.look_at_above_ground
    return out, warnings


def look_at_angles(position: np.ndarray, target: np.ndarray) -> tuple[float | None, float]:
    """Heading (None when the target is straight above or below) and pitch, radians."""
    d = np.asarray(target, float) - np.asarray(position, float)
    horiz = math.hypot(d[0], d[1])
    if horiz == 0 and d[2] == 0:
        return None, 0.0
    pitch = math.atan2(d[2], horiz)
    if abs(abs(pitch) - math.pi / 2) < NADIR_TOLERANCE:
        return None, pitch
    return math.atan2(d[0], d[1]), pitch


def _resolve_angles(shot: Shot) -> None:
    """look_at -> heading/pitch at that keyframe only, then unwrap headings along the shot."""
    raw_headings: list[float | None] = []
    for k in shot.keyframes:
        if k.look_at is not None:
            h, p = look_at_angles(k.position, k.look_at)
            k.pitch_rad = p
            raw_headings.append(h)
        else:
            raw_headings.append(k.heading_rad)
    # Nadir look_at: heading from the previous keyframe, the next one for the first, 0 if none.
    filled = list(raw_headings)
    for i, h in enumerate(filled):
        if h is None:
            prev = next((filled[j] for j in range(i - 1, -1, -1) if filled[j] is not None), None)
            nxt = next((raw_headings[j] for j in range(i + 1, len(filled)) if raw_headings[j] is not None), None)
            filled[i] = prev if prev is not None else (nxt if nxt is not None else 0.0)
    unwrapped = unwrap_headings(np.array(filled, dtype=float), [k.turn for k in shot.keyframes])
    for k, h in zip(shot.keyframes, unwrapped, strict=True):
        k.heading_rad = float(h)


def unwrap_headings(headings: np.ndarray, turns: list[str | None]) -> np.ndarray:
    """Consecutive headings joined the short way (an exact half turn goes clockwise), unless the later
    keyframe's `turn` forces cw or ccw. The first heading is wrapped to [0, 2 pi)."""
    two_pi = 2 * math.pi
    out = np.empty(len(headings))
    out[0] = headings[0] % two_pi
    for i in range(1, len(headings)):
        delta = (headings[i] - headings[i - 1]) % two_pi  # in [0, 2 pi)
        if turns[i] == "cw":
            pass
        elif turns[i] == "ccw":
            delta = delta - two_pi if delta > 0 else 0.0
        elif delta > math.pi + 1e-12:
            delta -= two_pi
        out[i] = out[i - 1] + delta
    return out


def fill_times(shot: Shot) -> None:
    """Fill missing keyframe times as the shot format says, between times that `check_times` passed;
    explicit times are never moved."""
    kfs = shot.keyframes
    gap = shot.timing.min_gap
    kfs[0].time = 0.0
    nominal = segment_nominal_durations(shot)
    anchors = [0] + [k.index for k in kfs[1:] if k.time_given]
    for a, b in zip(anchors, anchors[1:], strict=False):
        holds = sum(kfs[j].hold for j in range(a, b))
        available = kfs[b].time - kfs[a].time - holds
        share = nominal[a:b] * (available / nominal[a:b].sum())
        if np.any(share < gap):
            # Proportional sharing would squeeze a short segment below the minimum gap: give every
            # segment the gap and share only the spare time in proportion.
            share = gap + (available - gap * (b - a)) * nominal[a:b] / nominal[a:b].sum()
        for j in range(a + 1, b):
            kfs[j].time = kfs[j - 1].time + kfs[j - 1].hold + share[j - 1 - a]
    for j in range(anchors[-1] + 1, len(kfs)):
        kfs[j].time = kfs[j - 1].time + kfs[j - 1].hold + nominal[j - 1]


PLAN_FORMAT = "wyfiwyg-plan"  # a plan file's "format" (optimiser.planfile writes them)


def load_shot(path: str | Path, text: str | None = None, vehicle: str | None = None,
              terrain: str | None = None) -> Shot:
    """Read, validate and resolve a shot file; `vehicle` names a profile to plan it for instead of the
    file's own, `terrain` a terrain model instead of the file's own."""
    file = str(path)
    if text is None:
        text = decode_utf8(read_input(path, "a shot file"), file)
    if not text.strip():
        raise file_error(file, 1, 1, "empty-file",
                         "the file is empty: expected a shot mapping with version and keyframes")
    data, marks = load_yaml(text, file)
    if isinstance(data, dict) and data.get("format") == PLAN_FORMAT:
        where = data.get("summary", {}).get("file") if isinstance(data.get("summary"), dict) else None
        raise InputError(f"{file}: a plan file (\"format\": \"{PLAN_FORMAT}\"), not a shot: validate, plan, "
                         "optimize-time and watch read shot files" + (f" (this plan's is {where})" if where else "")
                         + "; preview, export, fly and compare take a plan file as it is")
    return parse_shot(data, marks, vehicle=vehicle, terrain=terrain)
