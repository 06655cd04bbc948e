"""Google Earth Studio 3D-tracking export (JSON, Coordinate Space: Global).

Positions are ECEF metres on a sphere of radius 6 371 010 m (not WGS84); rotations are XYZ Euler
degrees with R_cam->ECEF = Rx(x) Ry(y) Rz(z) and camera axes +X right, +Y image-down, +Z optical axis
(see shared/reference/flight-recordings.md, checked on frames of real exports).
"""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.base.textread import load_json
from wyfiwyg_cli.recordings.angles import camera_heading
from wyfiwyg_cli.recordings.textfile import read_text
from wyfiwyg_cli.recordings.track import Track

SPHERE_RADIUS = 6371010.0  # m
# The Local export mode is undocumented; a radius this far from R + altitude means it was used.
RADIUS_TOLERANCE = 50.0  # m


def looks_like(head: str) -> bool:
    return head.lstrip().startswith("{") and '"cameraFrames"' in head


def camera_angles(
    rotation_deg: np.ndarray, lat_deg: np.ndarray, lon_deg: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Camera heading (clockwise from north, where it points; at nadir the image top's direction) and
    pitch, radians, from (M, 3) Earth Studio rotations at the frames' latitudes and longitudes."""
    from scipy.spatial.transform import Rotation

    r_cam = Rotation.from_euler("XYZ", rotation_deg, degrees=True).as_matrix()  # (M, 3, 3)
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    zero = np.zeros_like(lat)
    ecef_to_enu = np.stack(
        [
            np.stack([-so, co, zero], -1),
            np.stack([-sl * co, -sl * so, cl], -1),
            np.stack([cl * co, cl * so, sl], -1),
        ],
        axis=-2,
    )
    r = ecef_to_enu @ r_cam
    fwd, up = r[..., :, 2], -r[..., :, 1]
    pitch = np.arcsin(np.clip(fwd[..., 2], -1.0, 1.0))
    return camera_heading(fwd[..., 1], fwd[..., 0], up[..., 1], up[..., 0], pitch) % (2 * np.pi), pitch


def read(path: str, default_pitch: float) -> Track:
    data = load_json(read_text(path), path, hint="; is the file truncated?")
    frames = data.get("cameraFrames") if isinstance(data, dict) else None
    if not isinstance(frames, list) or not frames:
        raise InputError(f"{path}: cameraFrames: expected a list of camera frames, found none")
    rate = data.get("frameRate")
    if not isinstance(rate, (int, float)) or isinstance(rate, bool) or not rate > 0:
        raise InputError(f"{path}: frameRate: expected a positive number, found {rate!r}")
    try:
        pos = np.array([[f["position"][k] for k in "xyz"] for f in frames], float)
        rot = np.array([[f["rotation"][k] for k in "xyz"] for f in frames], float)
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        bad = next((i for i, f in enumerate(frames) if not _frame_ok(f)), 0)
        raise InputError(
            f"{path}: cameraFrames[{bad}]: expected position {{x, y, z}} and rotation {{x, y, z}} "
            f"numbers, found {type(exc).__name__}"
        ) from None
    for what, values in (("position", pos), ("rotation", rot)):
        bad = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
        if len(bad):  # JSON from JavaScript can hold NaN and Infinity
            raise InputError(
                f"{path}: cameraFrames[{bad[0]}].{what}: expected finite numbers, found "
                f"{', '.join(f'{v:g}' for v in values[bad[0]])} ({len(bad)} frame(s) like it)"
            )
    radius = np.linalg.norm(pos, axis=1)
    lat = np.degrees(np.arcsin(pos[:, 2] / radius))
    lon = np.degrees(np.arctan2(pos[:, 1], pos[:, 0]))
    alt = radius - SPHERE_RADIUS
    # The coordinate is only a cross-check: some exports write it as null.
    given = [c.get("altitude") if isinstance(c := f.get("coordinate"), dict) else None for f in frames]
    if (
        all(isinstance(a, (int, float)) for a in given)
        and np.max(np.abs(alt - np.array(given))) > RADIUS_TOLERANCE
    ):
        raise InputError(
            f"{path}: positions are not Earth-centred (|position| is not 6371010 m + altitude): "
            "export the 3D tracking data with Coordinate Space: Global"
        )
    heading, pitch = camera_angles(rot, lat, lon)
    origin = Origin(float(lat[0]), float(lon[0]), float(alt.min()))
    notes = [
        f"origin at the first frame, its altitude the lowest camera altitude ({alt.min():.1f} m): "
        "Earth Studio does not know the ground; pass --origin LAT,LON,ALT with the ground's altitude"
    ]
    return Track(
        file=path,
        format="earth-studio",
        t=np.arange(len(frames)) / float(rate),
        heading_rad=heading,
        pitch_rad=pitch,
        angle_source="the Earth Studio camera rotations",
        geodetic=np.column_stack([lat, lon, alt]),
        origin=origin,
        sensed=False,  # a virtual camera moves as fast as it is keyed: no glitches to drop
        notes=notes,
    )


def _frame_ok(f) -> bool:
    try:
        # An integer beyond a float's range (10**400) is no coordinate either.
        return all(isinstance(v := f[p][k], (int, float)) and abs(v) < 1e300 for p in ("position", "rotation")
                   for k in "xyz")
    except (KeyError, TypeError):
        return False
