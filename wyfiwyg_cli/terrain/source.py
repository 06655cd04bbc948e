"""What every reader gives the sampler: a grid of samples, where a WGS84 point falls on it, and the
samples of a window. Sample (row r, col c) is a point; rows and columns count from 0."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from wyfiwyg_cli.terrain.model import TerrainFile


class Source(Protocol):
    path: Path
    label: str  # what it is, for descriptions and errors: 'SRTM 3" tile S36E149 (S36E149.hgt.zip)'
    vertical_error_m: float
    rows: int
    cols: int
    decimates: bool  # whether `read` can average a window down to a smaller shape
    block_rows: int  # rows the file stores together (a read of whole ones inflates each block once)

    def pixel(self, lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(col, row) of each WGS84 point as fractional sample indices; NaN where it has none."""

    def spacing_m(self, lat: float) -> float:
        """The finest ground distance between neighbouring samples near latitude `lat` (m)."""

    def coverage(self) -> str:
        """The area it covers, in words ('lat -36..-35, lon 149..150')."""

    def read(self, r0: int, r1: int, c0: int, c1: int, out_shape: tuple[int, int] | None = None) -> np.ndarray:
        """Heights (m AMSL, float32) of rows r0..r1-1 and columns c0..c1-1, NaN where void; averaged
        down to `out_shape` if given (only where `decimates`)."""

    def file(self) -> TerrainFile: ...

    def close(self) -> None: ...
