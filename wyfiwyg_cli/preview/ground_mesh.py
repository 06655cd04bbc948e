"""A terrain model as the camera sees it: a mesh of shaded quads over the model's grid, in the shot's
up frame, handed to the renderer's painter's algorithm with the scene's solids (each quad by the
distance of its centre: a height field seen from above it is ordered so, but for a quad or two at a
ridge's crest). Everything per frame is vectorised but the drawing call of each quad in view; the
renderer (camera.SceneRenderer) projects the vertices and draws."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HORIZON_M = 6000.0  # how far around the shot's model the horizon's ground is read
MAX_SIDE = 48  # quads a side: ~2300 in all, of which a frame draws the half or so in view
BASE = np.array([122.0, 145.0, 98.0])  # the flat ground's green (camera.GROUND)
HIGH = np.array([168.0, 152.0, 118.0])  # the highest ground: dry grass, rock
HAZE = np.array([190.0, 200.0, 205.0])  # what the far ground fades to
HAZE_M = 6000.0  # distance at which 63 % of a quad's colour is haze


@dataclass(frozen=True)
class GroundMesh:
    vertices: np.ndarray  # (V, 3) ENU, up from the take-off point
    quads: np.ndarray  # (Q, 4) vertex indices, counter-clockwise seen from above
    colours: np.ndarray  # (Q, 3) shaded RGB, before haze
    centres: np.ndarray  # (Q, 3)

    @classmethod
    def of(cls, terrain, ground_alt: float, sun: np.ndarray, side: int = MAX_SIDE, hole=None) -> GroundMesh:
        """The mesh over the model's whole grid, at most `side` quads a side, less the quads wholly in the
        extent `hole` (where a finer mesh is drawn)."""
        g = terrain.grid_extent
        cols = int(np.clip(round((g.east_max - g.east_min) / terrain.spacing), 1, side))
        rows = int(np.clip(round((g.north_max - g.north_min) / terrain.spacing), 1, side))
        east, north = np.linspace(g.east_min, g.east_max, cols + 1), np.linspace(g.north_min, g.north_max, rows + 1)
        ee, nn = np.meshgrid(east, north)
        up = np.asarray(terrain.height(ee, nn), float) - ground_alt
        vertices = np.column_stack([ee.ravel(), nn.ravel(), up.ravel()])
        j, i = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
        a = (j * (cols + 1) + i).ravel()
        quads = np.column_stack([a, a + 1, a + cols + 2, a + cols + 1])
        corners = vertices[quads]  # (Q, 4, 3)
        normal = np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        light = 0.55 + 0.45 * np.clip(normal @ sun, 0.0, 1.0)
        centres = corners.mean(axis=1)
        span = max(float(np.ptp(up)), 1e-9)
        high = ((centres[:, 2] - up.min()) / span)[:, None]
        colours = (BASE * (1 - high) + HIGH * high) * light[:, None]
        keep = np.ones(len(quads), bool)
        if hole is not None:  # only quads wholly inside: those across its edge overlap the finer mesh, no gap
            e, n = corners[..., 0], corners[..., 1]
            keep = ~((e >= hole.east_min) & (e <= hole.east_max) & (n >= hole.north_min)
                     & (n <= hole.north_max)).all(axis=1)
        return cls(vertices, quads[keep], colours[keep], centres[keep])

    @classmethod
    def around(cls, terrain, ground_alt: float, sun: np.ndarray) -> tuple[GroundMesh, ...]:
        """The model's mesh, and the horizon's: the same files read HORIZON_M further round it, coarser,
        where they cover that (a model from a grid, or files that end sooner, give no horizon)."""
        near = cls.of(terrain, ground_alt, sun)
        far = horizon_model(terrain)
        if far is None:
            return (near,)
        return near, cls.of(far, ground_alt, sun, hole=terrain.grid_extent)

    def in_view(self, position: np.ndarray, cam: np.ndarray, px: np.ndarray, width: int, height: int,
                near: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """From the vertices in camera space (`cam`, (V, 3)) and their pixels (`px`, (V, 2), NaN behind
        the camera): the quads wholly in front and on the image, those cut by the near plane (for the
        renderer to clip), and every quad's distance and hazed colour."""
        z = cam[self.quads, 2]  # (Q, 4)
        front = (z >= near).all(axis=1)
        partly = ~front & (z >= near).any(axis=1)
        corners = px[self.quads]
        lo, hi = corners.min(axis=1), corners.max(axis=1)  # NaN (a corner behind) compares false: not seen
        seen = front & (hi[:, 0] >= 0) & (lo[:, 0] <= width) & (hi[:, 1] >= 0) & (lo[:, 1] <= height)
        depth = np.linalg.norm(self.centres - position, axis=1)
        haze = (1 - np.exp(-depth / HAZE_M))[:, None]
        colours = np.clip(self.colours * (1 - haze) + HAZE * haze, 0, 255).astype(int)
        return np.flatnonzero(seen), np.flatnonzero(partly), depth, colours


def horizon_model(terrain):
    """The model's files over HORIZON_M around its area, at a spacing that gives about MAX_SIDE quads a
    side, or None where they do not cover that area."""
    from wyfiwyg_cli.base.errors import InputError
    from wyfiwyg_cli.terrain.load import load_terrain

    if terrain.source is None or terrain.origin is None:
        return None
    area = terrain.grid_extent.padded(HORIZON_M)
    step = max(area.east_max - area.east_min, area.north_max - area.north_min) / MAX_SIDE
    try:
        return load_terrain(terrain.source, terrain.origin, area, spacing=max(step, terrain.spacing))
    except InputError:
        return None
