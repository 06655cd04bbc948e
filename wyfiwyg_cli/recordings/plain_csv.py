"""Plain CSV in the shot format's conventions: `t,east,north,up,heading[,pitch]` (s, ENU metres from
the origin, degrees), with an optional `# origin: LAT, LON, ALT` comment line before the header. The
names may carry their unit as `export --format csv` writes them (`t_s`, `east_m`, …, `pitch_deg`), so
that the tool reads its own trajectory CSV back; without the comment, that file's `lat_deg`, `lon_deg`,
`alt_amsl_m` columns give the origin."""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.recordings.textfile import read_table, read_text
from wyfiwyg_cli.recordings.track import Track

COLUMNS = ("t", "east", "north", "up", "heading")
# Other names of the columns: `time`, and the unit-suffixed names of the trajectory CSV export writes.
ALIASES = {"time": "t", "t_s": "t", "east_m": "east", "north_m": "north", "up_m": "up",
           "heading_deg": "heading", "pitch_deg": "pitch", "lat_deg": "lat", "lon_deg": "lon", "alt_amsl_m": "alt"}
GEODETIC = ("lat", "lon", "alt")


def looks_like(head: str) -> bool:
    header = next((ln for ln in head.splitlines() if ln.strip() and not ln.lstrip().startswith("#")), "")
    names = {ALIASES.get(n, n) for n in (h.strip().lower() for h in header.split(","))}
    return {"t", "east", "north", "up"} <= names


def read(path: str, default_pitch: float) -> Track:
    cols, comments = read_table(path, read_text(path), COLUMNS, ("pitch", *GEODETIC), aliases=ALIASES)
    enu = np.column_stack([cols["east"], cols["north"], cols["up"]])
    origin = None
    for c in comments:
        if c.lower().startswith("origin:"):
            try:
                origin = geo.parse_origin_option(c.split(":", 1)[1])
            except InputError as exc:
                raise InputError(f"{path}: '# origin:' comment: {exc.message.split(': ', 1)[1]}") from None
    if origin is None and all(c in cols for c in GEODETIC):
        origin = _origin_of(enu, np.column_stack([cols[c] for c in GEODETIC]))
    has_pitch = "pitch" in cols
    pitch = np.radians(cols["pitch"]) if has_pitch else np.full(len(cols["t"]), default_pitch)
    source = (
        "the file's heading and pitch columns"
        if has_pitch
        else (f"the file's heading column; pitch {math.degrees(default_pitch):g} deg (no pitch column)")
    )
    return Track(
        file=path,
        format="csv",
        t=cols["t"],
        heading_rad=np.radians(cols["heading"]),
        pitch_rad=pitch,
        angle_source=source,
        enu=enu,
        origin=origin,
    )


def _origin_of(enu: np.ndarray, geodetic: np.ndarray):
    """The geodetic point of ENU zero, from the sample nearest to it (where the frames' tilt matters least)."""
    from wyfiwyg_cli.base.geo import Origin

    ok = np.all(np.isfinite(enu), axis=1) & np.all(np.isfinite(geodetic), axis=1)
    if not np.any(ok):
        return None
    i = np.flatnonzero(ok)[np.argmin(np.linalg.norm(enu[ok], axis=1))]
    lat, lon, alt = geo.enu_to_geodetic(-enu[i], Origin(*(float(x) for x in geodetic[i])))
    return Origin(float(lat), float(lon), float(alt))
