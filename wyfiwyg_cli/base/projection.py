"""WGS84 <-> a vehicle's local north/east metres, with the firmware's own math (not a WGS84 tangent plane):
the local frame a setpoint is flown in is the autopilot's, and the two differ by 0.5 m at 300 m.

ArduPilot: an equirectangular sphere (AP_Math/location.h, Location::get_distance_NE and offset).
PX4: an azimuthal equidistant projection on a sphere (lib/geo, MapProjection::project / reproject).
Altitudes are differences of AMSL heights in both.
"""

from __future__ import annotations

import numpy as np

# ArduPilot: metres per 1e-7 degree of latitude (R = 6378100 m).
AP_LOCATION_SCALING_FACTOR = 0.011131884502145034
PX4_EARTH_RADIUS = 6371000.0
_AP_M_PER_DEG = AP_LOCATION_SCALING_FACTOR * 1e7


def to_north_east(lat, lon, ref_lat: float, ref_lon: float, firmware: str) -> np.ndarray:
    """(…, 2) north, east metres of WGS84 degrees from the reference point, as `firmware` computes them."""
    lat, lon = np.asarray(lat, float), np.asarray(lon, float)
    dlon = (lon - ref_lon + 180.0) % 360.0 - 180.0
    if firmware == "px4":
        rlat, rref, rdlon = np.radians(lat), np.radians(ref_lat), np.radians(dlon)
        cos_c = np.clip(np.sin(rref) * np.sin(rlat) + np.cos(rref) * np.cos(rlat) * np.cos(rdlon), -1.0, 1.0)
        c = np.arccos(cos_c)
        k = np.where(c > 1e-12, c / np.where(c > 1e-12, np.sin(c), 1.0), 1.0)
        north = k * (np.cos(rref) * np.sin(rlat) - np.sin(rref) * np.cos(rlat) * np.cos(rdlon))
        east = k * np.cos(rlat) * np.sin(rdlon)
        return np.stack([north, east], axis=-1) * PX4_EARTH_RADIUS
    scale = np.cos(np.radians((lat + ref_lat) / 2.0))
    return np.stack([(lat - ref_lat) * _AP_M_PER_DEG, dlon * _AP_M_PER_DEG * scale], axis=-1)


def from_north_east(ne, ref_lat: float, ref_lon: float, firmware: str) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of to_north_east: (lat, lon) degrees."""
    ne = np.asarray(ne, float)
    north, east = ne[..., 0], ne[..., 1]
    if firmware == "px4":
        x, y = north / PX4_EARTH_RADIUS, east / PX4_EARTH_RADIUS
        c = np.hypot(x, y)
        safe = np.where(c > 1e-12, c, 1.0)
        rref = np.radians(ref_lat)
        sin_c, cos_c = np.sin(c), np.cos(c)
        lat = np.where(c > 1e-12, np.arcsin(np.clip(cos_c * np.sin(rref) + x * sin_c * np.cos(rref) / safe,
                                                    -1.0, 1.0)), rref)
        dlon = np.where(c > 1e-12, np.arctan2(y * sin_c, c * np.cos(rref) * cos_c - x * np.sin(rref) * sin_c),
                        0.0)
        return np.degrees(lat), ref_lon + np.degrees(dlon)
    lat = ref_lat + north / _AP_M_PER_DEG
    scale = np.cos(np.radians((lat + ref_lat) / 2.0))
    return lat, ref_lon + east / (_AP_M_PER_DEG * scale)
