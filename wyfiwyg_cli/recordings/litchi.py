"""Litchi mission CSV: waypoints without times (the shot fills them in at cruise pace, as the shot
format says). Altitudes are above the take-off point, in metres or feet; gimbal mode 2 interpolates
the given pitch, mode 1 points at the point of interest, 0 leaves the gimbal alone; a "stay" action
becomes a hold."""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.textfile import read_table, read_text
from wyfiwyg_cli.recordings.track import Track

REQUIRED = ("latitude", "longitude", "altitude(m)", "heading(deg)")
OPTIONAL = (
    "gimbalmode",
    "gimbalpitchangle",
    "altitudemode",
    "poi_latitude",
    "poi_longitude",
    "poi_altitude(m)",
    *[f"action{k}{i}" for i in range(1, 16) for k in ("type", "param")],
)
ACTION_STAY = 0  # param: milliseconds
FOOT = 0.3048  # m


def looks_like(head: str) -> bool:
    header = head.splitlines()[0].lower() if head.strip() else ""
    return "latitude" in header and "gimbalpitchangle" in header


def read(path: str, default_pitch: float) -> Track:
    text = read_text(path)
    header = {h.strip().lower() for h in (text.splitlines() or [""])[0].split(",")}
    # Mission Hub in imperial units names its length columns in feet.
    feet = "altitude(ft)" in header and "altitude(m)" not in header
    aliases = {f"{c}(ft)": f"{c}(m)" for c in ("altitude", "poi_altitude")} if feet else None
    cols, _ = read_table(path, text, REQUIRED, OPTIONAL, aliases=aliases)
    for c in ("altitude(m)", "poi_altitude(m)"):
        if feet and c in cols:
            cols[c] = cols[c] * FOOT
    n = len(cols["latitude"])
    lat, lon, rel = cols["latitude"], cols["longitude"], cols["altitude(m)"]
    origin = Origin(float(lat[0]), float(lon[0]), 0.0) if n else None
    notes = [
        "waypoints without times: the shot's times are filled in at the vehicle's cruise pace",
        "origin at the first waypoint, altitude 0 AMSL (the mission's altitudes are above the take-off "
        "point, whose altitude it does not give): pass --origin LAT,LON,ALT for geographic exports",
    ]
    mode = cols.get("gimbalmode", np.full(n, 2.0))
    pitch = np.where(mode == 2, np.radians(cols.get("gimbalpitchangle", np.zeros(n))), default_pitch)
    if "poi_latitude" in cols and np.any(mode == 1) and origin is not None:
        wp = geo.geodetic_to_enu(lat, lon, rel, origin)
        poi = geo.geodetic_to_enu(
            cols["poi_latitude"], cols["poi_longitude"], cols.get("poi_altitude(m)", np.zeros(n)), origin
        )
        d = poi - wp
        pitch = np.where(mode == 1, np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])), pitch)
    if feet:
        notes.append("altitudes in feet (Litchi imperial units), converted to metres")
    if np.any(cols.get("altitudemode", np.zeros(n)) == 1):
        notes.append("altitudes above ground (altitudemode 1) are taken as above the take-off point")
    holds = np.zeros(n)
    for i in range(1, 16):
        kind, param = cols.get(f"actiontype{i}"), cols.get(f"actionparam{i}")
        if kind is not None and param is not None:
            holds += np.where(kind == ACTION_STAY, np.nan_to_num(param) / 1000.0, 0.0)
    source = (
        "the waypoints' headings and gimbal pitch"
        if np.all(mode != 0)
        else f"the waypoints' headings; pitch {math.degrees(default_pitch):g} deg where the gimbal is not set"
    )
    return Track(
        file=path,
        format="litchi",
        t=np.full(n, np.nan),
        heading_rad=np.radians(cols["heading(deg)"]),
        pitch_rad=pitch,
        angle_source=source,
        geodetic=np.column_stack([lat, lon, rel]),
        origin=origin,
        relative_alt=True,
        timed=False,
        holds=holds,
        notes=notes,
    )
