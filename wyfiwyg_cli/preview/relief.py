"""The ground's relief as the pictures draw it: hillshade and contour heights over an area of a terrain
model, vectorised over the whole grid (the model's own bilinear heights)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Light from the north-west, 45 degrees up: the convention of shaded relief maps (hills read as raised).
LIGHT = np.array([-0.5, 0.5, np.sqrt(0.5)])
CONTOUR_STEPS = (1.0, 2.0, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0, 200.0, 500.0)  # m
MAX_CONTOURS = 16
SAMPLES = 300  # across the longer side
EXAGGERATION = 3.0  # slopes steepened for the shading: a field's gentle rise still reads


@dataclass(frozen=True)
class Relief:
    east: np.ndarray  # (C,) m
    north: np.ndarray  # (R,) m
    heights: np.ndarray  # (R, C) m AMSL
    shade: np.ndarray  # (R, C) 0 (away from the light) to 1 (facing it)

    @property
    def contour_step(self) -> float:
        """The finest step that gives at most MAX_CONTOURS contour lines over these heights."""
        span = float(np.ptp(self.heights))
        return next((s for s in CONTOUR_STEPS if span / s <= MAX_CONTOURS), CONTOUR_STEPS[-1])

    @property
    def levels(self) -> np.ndarray:
        step = self.contour_step
        return np.arange(np.ceil(self.heights.min() / step), np.floor(self.heights.max() / step) + 1) * step


def relief(terrain, east_min: float, east_max: float, north_min: float, north_max: float,
           samples: int = SAMPLES) -> Relief | None:
    """The relief over the box (clipped to the model's grid), or None where the box misses the grid."""
    g = terrain.grid_extent
    e0, e1 = max(east_min, g.east_min), min(east_max, g.east_max)
    n0, n1 = max(north_min, g.north_min), min(north_max, g.north_max)
    if e1 <= e0 or n1 <= n0:
        return None
    step = max(e1 - e0, n1 - n0) / (samples - 1)
    east = np.linspace(e0, e1, max(2, round((e1 - e0) / step) + 1))
    north = np.linspace(n0, n1, max(2, round((n1 - n0) / step) + 1))
    ee, nn = np.meshgrid(east, north)
    # Central differences a grid step either side, not the bilinear patch's own gradient: that is constant
    # over each cell, and would shade the map in squares.
    s = terrain.spacing

    def at(de, dn):
        return terrain.height(np.clip(ee + de, g.east_min, g.east_max), np.clip(nn + dn, g.north_min, g.north_max))

    gx, gy = (at(s, 0) - at(-s, 0)) / (2 * s), (at(0, s) - at(0, -s)) / (2 * s)
    normal = np.stack([-EXAGGERATION * gx, -EXAGGERATION * gy, np.ones_like(gx)], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return Relief(east, north, np.asarray(terrain.height(ee, nn), float), np.clip(normal @ LIGHT, 0.0, 1.0))
