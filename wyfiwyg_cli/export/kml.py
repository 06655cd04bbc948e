"""KML: the flight path and a camera tour (Google Earth plays the shot through the planned camera).

One writer for `export --format kml` and the preview. Altitudes are absolute (KML's "absolute" is
above mean sea level, like the origin's alt); the tour is a gx:FlyTo per sample, each with a Camera
whose tilt is 90 + pitch (0 looks straight down, 90 at the horizon).
"""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base.geo import enu_to_geodetic, wrap_deg_360
from wyfiwyg_cli.export._text import format_table, xml_text
from wyfiwyg_cli.optimiser.trajectory import Trajectory

TOUR_RATE_HZ = 5.0


def _coords(lat, lon, alt) -> str:
    return format_table(np.column_stack([lon, lat, alt]), [8, 8, 2], newline=" ").rstrip()


def kml_document(
    traj: Trajectory, origin, name: str, tour: bool = True, rate_hz: float = TOUR_RATE_HZ
) -> str:
    lat, lon, alt = enu_to_geodetic(traj.position, origin)
    title = xml_text(name)
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<kml xmlns="http://www.opengis.net/kml/2.2" xmlns:gx="http://www.google.com/kml/ext/2.2">',
        "<Document>",
        f"<name>{title}</name>",
        '<Style id="path"><LineStyle><color>ff00a5ff</color><width>3</width></LineStyle></Style>',
        "<Placemark>",
        f"<name>{title} path</name>",
        "<styleUrl>#path</styleUrl>",
        "<LineString><altitudeMode>absolute</altitudeMode>",
        f"<coordinates>{_coords(lat, lon, alt)}</coordinates>",
        "</LineString>",
        "</Placemark>",
    ]
    if len(traj.keyframe_names):
        kp = traj.at_time(np.asarray(traj.keyframe_times, float)).position
        klat, klon, kalt = enu_to_geodetic(kp, origin)
        for kname, a, b, c in zip(traj.keyframe_names, klat, klon, kalt, strict=True):
            parts.append(
                f"<Placemark><name>{xml_text(kname)}</name><Point><altitudeMode>absolute</altitudeMode>"
                f"<coordinates>{b:.8f},{a:.8f},{c:.2f}</coordinates></Point></Placemark>"
            )
    if tour:
        parts += _tour(traj, origin, title, rate_hz)
    parts += ["</Document>", "</kml>", ""]
    return "\n".join(parts)


def _tour(traj: Trajectory, origin, title: str, rate_hz: float) -> list[str]:
    pose = traj.sample(rate_hz)
    lat, lon, alt = enu_to_geodetic(pose.position, origin)
    heading = wrap_deg_360(np.degrees(pose.heading_rad))
    tilt = np.clip(90.0 + np.degrees(pose.pitch_rad), 0.0, 180.0)
    durations = np.diff(pose.t, prepend=pose.t[0])
    out = ["<gx:Tour>", f"<name>{title} camera</name>", "<gx:Playlist>"]
    for d, a, b, c, h, ti in zip(durations, lat, lon, alt, heading, tilt, strict=True):
        out.append(
            f"<gx:FlyTo><gx:duration>{d:.3f}</gx:duration><gx:flyToMode>smooth</gx:flyToMode>"
            f"<Camera><longitude>{b:.8f}</longitude><latitude>{a:.8f}</latitude><altitude>{c:.2f}</altitude>"
            f"<heading>{h:.2f}</heading><tilt>{ti:.2f}</tilt><roll>0</roll>"
            "<altitudeMode>absolute</altitudeMode></Camera></gx:FlyTo>"
        )
    out += ["</gx:Playlist>", "</gx:Tour>"]
    return out
