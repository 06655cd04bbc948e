"""GeoJSON (RFC 7946): positions [lon, lat, alt]; timing and camera in `properties` (our convention).

Features, each with `properties.kind`: the `trajectory` LineString (with `t_s` per position; cut into
a MultiLineString where it crosses the antimeridian), one `waypoint` Point per waypoint (arrival time,
leg speed, heading, gimbal pitch, hold), one `keyframe` Point per keyframe, and a `fence` Polygon
(counter-clockwise, as RFC 7946 asks) for the fence and one for the max_distance circle (with
`radius_m`), each with the altitude band.
Positions' heights are metres above mean sea level (the take-off point's alt plus up); every feature
also carries `alt_amsl_m` and `above_ground_m` in its properties (lists along the trajectory): above
the shot's terrain model, or without one above the flat ground at the take-off height the plan
assumed (`up`).
"""

from __future__ import annotations

import json

import numpy as np

from wyfiwyg_cli.base.geo import enu_to_geodetic, wrap_deg_360
from wyfiwyg_cli.export.heights import above_ground
from wyfiwyg_cli.export.waypoints import WaypointPlan
from wyfiwyg_cli.optimiser.trajectory import Trajectory


def _positions(enu, origin) -> list[list[float]]:
    lat, lon, alt = enu_to_geodetic(np.asarray(enu, float), origin)
    return np.column_stack([np.round(lon, 8), np.round(lat, 8), np.round(alt, 2)]).tolist()


def _line_geometry(coords: list[list[float]]) -> dict:
    """A LineString, or a MultiLineString cut at the antimeridian (RFC 7946 3.1.9) where it crosses it:
    GIS tools draw a segment from lon 179.99 to -179.99 round the whole globe."""
    lon = np.array([c[0] for c in coords])
    jumps = np.flatnonzero(np.abs(np.diff(lon)) > 180.0)
    if not len(jumps):
        return {"type": "LineString", "coordinates": coords}
    lines, start, entry = [], 0, []
    for j in jumps:
        a, b = np.array(coords[j], float), np.array(coords[j + 1], float)
        edge = 180.0 if a[0] > 0 else -180.0
        f = (edge - a[0]) / (b[0] + 2 * edge - a[0])  # b seen from a's side of the antimeridian
        lat = round(float(a[1] + f * (b[1] - a[1])), 8)
        alt = round(float(a[2] + f * (b[2] - a[2])), 2)
        lines.append([*entry, *coords[start : j + 1], [edge, lat, alt]])
        start, entry = j + 1, [[-edge, lat, alt]]
    lines.append([*entry, *coords[start:]])
    return {"type": "MultiLineString", "coordinates": lines}


def _ring(ne, origin) -> list[list[float]]:
    ring = np.vstack([ne, ne[:1]])
    return [c[:2] for c in _positions(np.column_stack([ring, np.zeros(len(ring))]), origin)]


def _fences(limits, origin) -> list[dict]:
    """The polygon fence and the max_distance circle (as a 64-gon), each with the altitude band."""
    band = {"kind": "fence", "min_altitude_m": limits.min_altitude, "max_altitude_m": limits.max_altitude}
    rings = []
    if limits.fence is not None:
        rings.append((np.asarray(limits.fence, float), {}))
    if limits.max_distance is not None:
        a = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
        circle = limits.max_distance * np.column_stack([np.cos(a), np.sin(a)])  # counter-clockwise
        rings.append((circle, {"radius_m": float(limits.max_distance)}))
    return [{"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [_ring(ne, origin)]},
             "properties": {**band, **extra}} for ne, extra in rings]


def _point(coords, props, height: float) -> dict:
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": coords},
            "properties": {**props, "alt_amsl_m": coords[2], "above_ground_m": round(float(height), 2)}}


def geojson_document(traj: Trajectory, plan: WaypointPlan | None, origin, name: str, limits=None,
                     ground=None) -> str:
    """`ground`: the shot (its terrain model and take-off height) the heights above the ground are on."""
    coords = _positions(traj.position, origin)
    features = [{
        "type": "Feature",
        "geometry": _line_geometry(coords),
        "properties": {"kind": "trajectory", "name": name, "duration_s": round(traj.duration, 4),
                       "t_s": np.round(traj.t, 4).tolist(), "alt_amsl_m": [c[2] for c in coords],
                       "above_ground_m": np.round(above_ground(traj.position, ground), 2).tolist()},
    }]
    if plan is not None:
        enu = np.array([w.position for w in plan.waypoints], float)
        coords = _positions(enu, origin)
        for i, (w, c, h) in enumerate(zip(plan.waypoints, coords, above_ground(enu, ground), strict=True)):
            features.append(_point(c, {
                "kind": "waypoint", "index": i, "t_s": round(w.t, 4), "speed_mps": round(w.speed, 3),
                "heading_deg": round(float(wrap_deg_360(w.heading_deg)), 3),
                "gimbal_pitch_deg": round(w.gimbal_pitch_deg, 3), "hold_s": round(w.hold_s, 3),
            }, h))
    if len(traj.keyframe_names):
        kp = traj.at_time(np.asarray(traj.keyframe_times, float)).position
        kc = _positions(kp, origin)
        for kname, kt, c, h in zip(traj.keyframe_names, traj.keyframe_times, kc, above_ground(kp, ground),
                                   strict=True):
            features.append(_point(c, {"kind": "keyframe", "name": kname, "t_s": round(float(kt), 4)}, h))
    if limits is not None:
        features += _fences(limits, origin)
    return json.dumps({"type": "FeatureCollection", "features": features}, allow_nan=False) + "\n"
