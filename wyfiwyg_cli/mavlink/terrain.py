"""The vehicle's terrain database filled from the shot's terrain model: ArduPilot's terrain protocol.

The vehicle (libraries/AP_Terrain) keeps the ground as grids of 28 x 32 heights (north x east) at
TERRAIN_SPACING metres, whole metres AMSL, and asks for the 4 x 4 blocks it lacks with
TERRAIN_REQUEST (a grid's SW corner and a 56-bit mask); it keeps a TERRAIN_DATA only for a grid in its
cache (TerrainGCS.cpp handle_terrain_data). A grid is placed as the vehicle places it: from the
whole degree south-west of it, north = (lat - lat0) * LATLON_TO_M and east = dlon * LATLON_TO_M *
cos(mid-latitude) (Location::get_distance_NE), block b's SW sample at north 4 * spacing * (b // 8),
east 4 * spacing * (b % 8) of the grid's corner, sample i of the block at north spacing * (i // 4),
east spacing * (i % 4). MAVProxy's terrain module places them by true offsets from the grid's corner,
but the vehicle's east metres are scaled by the cosine of the latitude midway to the degree, not of
their own: its samples land up to 12 m (at CMAC, -35.4 deg) to 26 m (at 47.9 deg) from where the
vehicle reads them, towards a grid's far corner.

A block the model does not cover is not sent (the vehicle goes on asking, and TERRAIN_CHECK there
reports no data): `uncovered` says which. TERRAIN_CHECK at points of the flight makes the vehicle
load their grids; `wait_loaded` waits until its TERRAIN_REPORT has data at each and nothing pending.
"""

from __future__ import annotations

import collections
import contextlib
import math
from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import InputError

MSG_TERRAIN_REQUEST = 133
REQUEST_RATE_HZ = 2.0  # AP_Terrain sends a request at most every 2 s for where it is anyway
LATLON_TO_M = 0.011131884502145034  # AP_Math's metres per 1e-7 degree of latitude
BLOCKS_NORTH, BLOCKS_EAST, BLOCK = 7, 8, 4  # TERRAIN_GRID_BLOCK_MUL_X, _MUL_Y, TERRAIN_GRID_MAVLINK_SIZE
GRID_STEP_NORTH, GRID_STEP_EAST = (BLOCKS_NORTH - 1) * BLOCK, (BLOCKS_EAST - 1) * BLOCK  # grids overlap by one
CHECK_PERIOD_S = 1.0  # between TERRAIN_CHECKs of the points still without data


def _degree_e7(v_e7: int) -> int:
    """The whole degree at or below a latitude or longitude in 1e-7 degrees (calculate_grid_info)."""
    return v_e7 // 10_000_000 * 10_000_000


def _scale(lat_e7) -> np.ndarray:
    """Location::longitude_scale."""
    return np.maximum(np.cos(np.radians(np.asarray(lat_e7, float) * 1e-7)), 0.01)


def block_points(lat_e7: int, lon_e7: int, spacing: int, bits) -> tuple[np.ndarray, np.ndarray]:
    """(lat, lon) in degrees, shape (len(bits), 16), of the samples of each 4 x 4 block `bits` of the
    grid whose SW corner a TERRAIN_REQUEST names, where the vehicle takes them to be."""
    lat0, lon0 = _degree_e7(lat_e7), _degree_e7(lon_e7)
    corner_n = (lat_e7 - lat0) * LATLON_TO_M
    corner_e = (lon_e7 - lon0) * LATLON_TO_M * _scale((lat_e7 + lat0) // 2)
    # The corner is whole grid steps from the degree (AP_Terrain put it there with Location::offset).
    gx = round(corner_n / (GRID_STEP_NORTH * spacing))
    gy = round(corner_e / (GRID_STEP_EAST * spacing))
    bits = np.asarray(bits, int)[:, None]
    i = np.arange(BLOCK * BLOCK)[None, :]
    north = (gx * GRID_STEP_NORTH + BLOCK * (bits // BLOCKS_EAST) + i // BLOCK) * float(spacing)
    east = (gy * GRID_STEP_EAST + BLOCK * (bits % BLOCKS_EAST) + i % BLOCK) * float(spacing)
    lat = lat0 + north / LATLON_TO_M
    lon = lon0 + east / (LATLON_TO_M * _scale((lat + lat0) / 2))
    return lat * 1e-7, lon * 1e-7


def set_bits(mask: int) -> list[int]:
    return [b for b in range(BLOCKS_NORTH * BLOCKS_EAST) if mask >> b & 1]


class Ground:
    """Heights (m AMSL) of the shot's terrain model at WGS84 points; where the vehicle asks beyond
    the area the shot's model was read over (where it does not fly), its files are read again over
    that area, at the model's spacing or a quarter of the vehicle's, whichever is coarser (3" SRTM's
    25 m: the same grid nodes, so the same heights where the two overlap; a 1 m LIDAR model is read
    every 25 m there, not every metre over a 3 km grid)."""

    def __init__(self, terrain):
        self.terrain = terrain
        self.models = [terrain]

    def heights(self, lat, lon, vehicle_spacing: float = 0.0) -> np.ndarray | None:
        """Heights at every point, or None when the model's files do not cover all of them."""
        from wyfiwyg_cli.base.geo import geodetic_to_enu

        o = self.terrain.origin
        enu = geodetic_to_enu(lat, lon, np.full(np.shape(lat), o.alt), o)
        e, n = enu[..., 0], enu[..., 1]
        for model in self.models:
            if model.covers(e, n).all():
                return np.asarray(model.height(e, n), float)
        if self.terrain.source is None:
            return None
        from wyfiwyg_cli.terrain.load import load_terrain
        from wyfiwyg_cli.terrain.model import Extent

        try:
            step = max(self.terrain.spacing, vehicle_spacing / 4)
            model = load_terrain(self.terrain.source, o, Extent.around(e, n, margin=2 * step), spacing=step,
                                 vertical_error_m=self.terrain.vertical_error_m)
        except InputError:
            return None
        self.models.append(model)
        return np.asarray(model.height(e, n), float)


@dataclass
class TerrainServer:
    """Answers the vehicle's TERRAIN_REQUEST with TERRAIN_DATA, whenever the link receives one."""

    link: object
    ground: Ground
    sent: int = 0  # TERRAIN_DATA messages sent
    requests: int = 0
    # TERRAIN_REPORTs seen, oldest first (wait_loaded takes them)
    reports: collections.deque = field(default_factory=lambda: collections.deque(maxlen=256))
    off_model: set = field(default_factory=set)  # ((lat_e7, lon_e7, spacing), bit): blocks the model does not cover

    def start(self) -> None:
        """Listen on the link, and ask the vehicle for its requests (Copter's EXTRA3 stream, which
        carries them, is off by default)."""
        from wyfiwyg_cli.base.errors import LinkError
        from wyfiwyg_cli.mavlink.state import CMD_SET_MESSAGE_INTERVAL

        self.link.handlers["TERRAIN_REQUEST"] = self.answer
        self.link.handlers["TERRAIN_REPORT"] = self.reports.append
        # A vehicle that does not answer may send its requests anyway; wait_loaded says what is missing.
        with contextlib.suppress(LinkError):
            self.link.command(CMD_SET_MESSAGE_INTERVAL, (MSG_TERRAIN_REQUEST, 1e6 / REQUEST_RATE_HZ), timeout=0.5,
                              retries=2)

    def answer(self, msg) -> None:
        self.requests += 1
        grid = (int(msg.lat), int(msg.lon), int(msg.grid_spacing))
        bits = [b for b in set_bits(int(msg.mask)) if (grid, b) not in self.off_model]
        if not bits or msg.grid_spacing <= 0:
            return
        lat, lon = block_points(msg.lat, msg.lon, msg.grid_spacing, bits)
        h = self.ground.heights(lat, lon, msg.grid_spacing)
        # A grid across the edge of the model's files: the blocks they cover go, one by one.
        blocks = zip(bits, h, strict=True) if h is not None else \
            ((b, self.ground.heights(lat[k], lon[k], msg.grid_spacing)) for k, b in enumerate(bits))
        for b, row in blocks:
            if row is None:
                self.off_model.add((grid, b))
                continue
            data = [int(v) for v in np.clip(np.rint(row), -32768, 32767)]
            self.link.mav.terrain_data_send(msg.lat, msg.lon, msg.grid_spacing, b, data)
            self.sent += 1

    @property
    def uncovered(self) -> dict:
        """(lat_e7, lon_e7, spacing) of a grid -> how many of its blocks the model does not cover."""
        return dict(collections.Counter(grid for grid, _ in self.off_model))

    def uncovered_words(self) -> str:
        return "; ".join(f"{n} blocks of the grid at {lat * 1e-7:.5f}, {lon * 1e-7:.5f} ({s} m)"
                         for (lat, lon, s), n in self.uncovered.items())


@dataclass(frozen=True)
class CheckPoint:
    lat: float
    lon: float
    where: str  # "home", "approach at t = 3.0 s", …


def check_points(prepared_setpoints, origin, home_enu, spacing: float, end: str) -> list[CheckPoint]:
    """Points of the flight for TERRAIN_CHECK: home, the approach and the shot every `spacing` metres
    (the vehicle's grid step), and the straight way home from the last pose (an RTL's). Points close
    together ask for the same data: one is kept in each square of 4 spacings (a block's size)."""
    from wyfiwyg_cli.base.geo import enu_to_geodetic

    sp = prepared_setpoints
    p = np.asarray(sp.position, float)
    step = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(step)])
    picks = np.unique(np.searchsorted(s, np.arange(0.0, s[-1] + spacing, spacing)).clip(0, len(p) - 1))
    last, home = p[-1, :2], np.asarray(home_enu, float)[:2]
    n_back = max(1, int(math.ceil(np.linalg.norm(home - last) / spacing))) if end == "rtl" else 0
    back = last + np.linspace(0.0, 1.0, n_back + 1)[1:, None] * (home - last) if n_back else np.empty((0, 2))
    en = np.vstack([home[None], p[picks, :2], back])
    words = (["home"] + [f"{sp.phase_at(float(sp.t[k]))} at t = {sp.t[k]:.1f} s" for k in picks]
             + [f"the way home, {100 * (j + 1) / n_back:.0f}%" for j in range(n_back)])
    _, first = np.unique(np.floor(en / (BLOCK * spacing)), axis=0, return_index=True)
    keep = np.sort(first)
    lat, lon, _ = enu_to_geodetic(np.column_stack([en[keep], np.zeros(len(keep))]), origin)
    return [CheckPoint(float(a), float(b), words[k]) for a, b, k in zip(lat, lon, keep, strict=True)]


def wait_loaded(link, server: TerrainServer, points: list[CheckPoint], timeout: float):
    """TERRAIN_CHECK every point until the vehicle reports terrain data at each and nothing pending
    (answering its requests meanwhile). Returns a preflight Check: pass, or fail naming what is missing."""
    from wyfiwyg_cli.mavlink.preflight import FAIL, PASS, Check

    name = "vehicle terrain"
    keys = {(round(p.lat * 1e7), round(p.lon * 1e7)): p for p in points}
    have: set = set()
    pending = None
    start = clock.monotonic()
    deadline = start + timeout
    last_check = -math.inf
    while True:
        now = clock.monotonic()
        if now - last_check >= CHECK_PERIOD_S:
            for key in keys:
                if key not in have:
                    link.mav.terrain_check_send(*key)
            if len(have) == len(keys):
                link.mav.terrain_check_send(*next(iter(keys)))  # a fresh report of what is pending
            last_check = now
        link.recv("TERRAIN_REPORT", min(0.2, max(0.0, deadline - now)))
        while server.reports:
            r = server.reports.popleft()
            key = (int(r.lat), int(r.lon))
            if key in keys:
                pending = int(r.pending)
                if r.spacing > 0:
                    have.add(key)
                if len(have) == len(keys) and pending == 0:
                    return Check(name, PASS, f"the vehicle holds the terrain model's ground at {len(keys)} points "
                                             f"of the flight ({server.sent} blocks sent, "
                                             f"{clock.monotonic() - start:.0f} s)")
        if clock.monotonic() >= deadline:
            break
    missing = [p.where for k, p in keys.items() if k not in have]
    words = f"after {timeout:g} s the vehicle has "
    if missing:
        words += f"no terrain data at {len(missing)} of {len(keys)} points of the flight ({', '.join(missing[:4])}"
        words += ", …)" if len(missing) > 4 else ")"
    else:
        words += "terrain data at every point of the flight"
    if pending is None:
        words += "; it answered no TERRAIN_CHECK"
    elif pending:
        words += f"; it still waits for {pending} blocks"
    if server.uncovered:
        words += f"; the terrain model does not cover {server.uncovered_words()}"
    elif not server.requests:
        words += "; it sent no TERRAIN_REQUEST"
    return Check(name, FAIL, words + " (give a model that covers the flight, or wait longer with --ready-timeout)")


def serve(link, shot) -> TerrainServer | None:
    """An ArduPilot vehicle flying a shot over a terrain model gets the model's ground, from now on."""
    if link.firmware != "ardupilot" or shot.terrain is None:
        return None
    server = TerrainServer(link, Ground(shot.terrain))
    server.start()
    return server


def load_on_vehicle(link, server: TerrainServer | None, shot, prepared, info, end: str, timeout: float):
    """The preflight check that the vehicle holds the ground along the flight (None when it has no
    terrain database to fill: preflight's "terrain database" check says why)."""
    if server is None or info is None or info.capabilities.get("TERRAIN_ENABLE") != 1:
        return None
    from wyfiwyg_cli.mavlink.preflight import home_enu

    spacing = info.capabilities.get("TERRAIN_SPACING") or 100.0
    points = check_points(prepared.setpoints, shot.origin, home_enu(shot, info), spacing, end)
    return wait_loaded(link, server, points, timeout)
