"""A terrain model as the camera sees it: a mesh of shaded quads over the model's grid, in the shot's
up frame, handed to the renderer's painter's algorithm with the scene's solids (each quad by the
distance of its centre: a height field seen from above it is ordered so, but for a quad or two at a
ridge's crest). Everything per frame is vectorised but the drawing call of each quad in view; the
renderer (camera.SceneRenderer) projects the vertices and draws."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    def of(cls, terrain, ground_alt: float, sun: np.ndarray, side: int = MAX_SIDE) -> GroundMesh:
        """The mesh over the model's whole grid, at most `side` quads a side."""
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
        return cls(vertices, quads, colours, centres)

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
