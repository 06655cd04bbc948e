"""Geography and frame conventions: local ENU metres <-> WGS84 through a shot's origin, ENU <-> NED.

Altitudes: the local `up` is height above the origin's ground (take-off point). The origin's `alt`
is metres above mean sea level, so AMSL = origin.alt + up, and relative-to-home = up. pymap3d works
on the ellipsoid; for the few kilometres of a shot, treating AMSL as ellipsoidal height around the
origin only offsets every point by the same geoid separation, which cancels in local coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base.errors import InputError


@dataclass(frozen=True)
class Origin:
    """A shot's geographic origin: the take-off point, where ENU is (0, 0, 0)."""

    lat: float  # deg (geodetic coordinates stay in degrees, as every geodesy library takes them)
    lon: float
    alt: float  # m above mean sea level


def parse_origin_option(text: str) -> Origin:
    """`--origin LAT,LON,ALT` -> Origin; exit 2 with the expected form otherwise."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) not in (2, 3) or not all(np.isfinite(vals)) or not (-90 <= vals[0] <= 90) or not (
        -180 <= vals[1] <= 180
    ):
        raise InputError(f"--origin: expected LAT,LON[,ALT] in degrees and metres AMSL, found {text!r}")
    return Origin(vals[0], vals[1], vals[2] if len(vals) == 3 else 0.0)


def require_origin(origin, what: str):
    if origin is None:
        raise InputError(
            f"{what} needs a geographic origin: add `origin: {{lat: …, lon: …, alt: …}}` to the shot "
            "or pass --origin LAT,LON,ALT"
        )
    return origin


def enu_to_geodetic(enu: np.ndarray, origin) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(…, 3) ENU metres -> (lat deg, lon deg, alt m AMSL)."""
    import pymap3d

    enu = np.asarray(enu, dtype=float)
    lat, lon, h = pymap3d.enu2geodetic(enu[..., 0], enu[..., 1], enu[..., 2], origin.lat, origin.lon, origin.alt)
    return np.asarray(lat), np.asarray(lon), np.asarray(h)


def geodetic_to_enu(lat, lon, alt, origin) -> np.ndarray:
    """WGS84 degrees and metres AMSL -> (…, 3) ENU metres from the origin."""
    import pymap3d

    e, n, u = pymap3d.geodetic2enu(np.asarray(lat, float), np.asarray(lon, float), np.asarray(alt, float),
                                   origin.lat, origin.lon, origin.alt)
    return np.stack([np.asarray(e), np.asarray(n), np.asarray(u)], axis=-1)


def enu_to_ned(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def ned_to_enu(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def wrap_deg_360(deg):
    """Degrees into [0, 360) (np.mod gives 360.0 itself for a tiny negative angle)."""
    out = np.mod(deg, 360.0)
    return np.where(out >= 360.0, 0.0, out)


def wrap_deg_180(deg):
    """Degrees into [-180, 180)."""
    return (np.asarray(deg, float) + 180.0) % 360.0 - 180.0
