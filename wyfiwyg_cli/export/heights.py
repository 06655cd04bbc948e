"""Which height an export's altitudes mean, and a path's heights above mean sea level and the ground.

Every waypoint format keeps altitudes relative to the take-off point, with a terrain model as
without: the plan already holds the ground (its clearance is measured on the model), and the
take-off-relative frame is the one each engine flies as the waypoint chooser and ArduCopter's engine
model assume, from its barometer, straight between waypoints. The engines' terrain modes would put
the heights on another model than the plan's (Litchi's "above ground" converts with its own elevation
data, DJI's aboveGroundLevel with the aircraft's, MAVLink's GLOBAL_TERRAIN_ALT with the vehicle's
terrain database at 100 m spacing in whole metres, and follows it between waypoints), and their
absolute modes on the vehicle's GPS altitude (DJI's WGS84 mode is ellipsoidal, not AMSL). KML, CSV
and GeoJSON are for looking, not flying: they give AMSL (the take-off point's height AMSL plus
`up`), and CSV and GeoJSON the height above the ground too.
"""

from __future__ import annotations

import numpy as np

TAKEOFF = "relative to the take-off point"
AMSL = "above mean sea level"
# What each format's altitudes are, as its summary says it (docs/cli.md has the table with the frames).
REFERENCES = {
    "qgc-plan": f"{TAKEOFF} (MAV_FRAME_GLOBAL_RELATIVE_ALT); plannedHomePosition {AMSL}",
    "wpl": f"{TAKEOFF} (frame 3); the home line {AMSL} (frame 0)",
    "ardupilot-onboard": f"{TAKEOFF} (frame 3); the home line {AMSL} (frame 0)",
    "litchi": f"{TAKEOFF} (altitudemode 0)",
    "dji-kmz": f"{TAKEOFF} (heightMode and executeHeightMode relativeToStartPoint)",
    "kml": f"{AMSL} (altitudeMode absolute)",
    "csv": f"up_m {TAKEOFF}; alt_amsl_m {AMSL}; above_ground_m above the ground",
    "geojson": f"positions {AMSL}; properties alt_amsl_m and above_ground_m",
}


def above_ground(enu, ground=None) -> np.ndarray:
    """(...,) metres above the ground of ENU points (..., 3): over `ground`'s terrain model (a Shot, or
    anything with `terrain` and `ground_alt`), or without one over the flat ground at the take-off
    height that the plan assumed (`up` itself)."""
    p = np.asarray(enu, float)
    if ground is None or getattr(ground, "terrain", None) is None:
        return p[..., 2].copy()
    from wyfiwyg_cli.optimiser.ground import height_above

    return height_above(ground, p)


def lowest_over_ground(path: np.ndarray, ground) -> tuple[float, np.ndarray] | None:
    """The lowest height above `ground`'s terrain model of the straight legs between the (K, 3) ENU
    points of a mission's `path`, and where (None without a model)."""
    if ground is None or getattr(ground, "terrain", None) is None or len(path) == 0:
        return None
    from wyfiwyg_cli.mission.route import along_legs
    from wyfiwyg_cli.optimiser.ground import height_above

    pts = along_legs(path, float(ground.terrain.spacing) / 2) if len(path) > 1 else np.asarray(path, float)
    above = height_above(ground, pts)
    k = int(np.argmin(above))
    return float(above[k]), pts[k]
