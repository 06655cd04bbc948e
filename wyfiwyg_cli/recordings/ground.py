"""A recorded flight over a terrain model: its heights above the ground, and where it came closer to
the ground than the clearance (import-flight and compare report it; a warning with the time).

A vehicle's log that starts or ends on the ground climbs off it and descends onto it through the
clearance: those parts (up to the first sample at the clearance, from the last one) are not judged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.recordings.track import Recording

MARGIN_M = 200.0  # the model is read this far around the recording


@dataclass(frozen=True)
class GroundPass:
    t: np.ndarray  # (M,) s, recording time
    position: np.ndarray  # (M, 3) ENU m
    above: np.ndarray  # (M,) m above the model's ground
    judged: np.ndarray  # (M,) bool: in the air (not the climb off the ground nor the descent onto it)
    clearance: float  # m
    terrain: str  # the model's description
    takeoff_amsl: float  # m: the frame's origin height that `up` is measured from
    timed: bool = True  # False: a mission's waypoints, counted instead of timed

    @property
    def lowest(self) -> int:
        return int(np.argmin(np.where(self.judged, self.above, np.inf)))

    @property
    def below(self) -> np.ndarray:
        return self.judged & (self.above < self.clearance)

    def summary(self) -> dict:
        if not self.judged.any():
            return {"terrain": self.terrain, "ground_clearance_m": self.clearance, "min_above_ground_m": None}
        k, below = self.lowest, self.below
        first = float(self.t[np.argmax(below)]) if below.any() else None
        return {"terrain": self.terrain, "ground_clearance_m": self.clearance,
                "min_above_ground_m": round(float(self.above[k]), 3),
                "min_above_ground_t_s": round(float(self.t[k]), 3),
                "min_above_ground_at_m": [round(float(x), 1) for x in self.position[k, :2]],
                "max_above_ground_m": round(float(self.above[self.judged].max()), 3),
                "below_clearance_first_t_s": first, "below_clearance_samples": int(below.sum())}

    def warning(self) -> str | None:
        """What a user must hear when the flight came below the clearance (None when it did not)."""
        below = self.below
        if not below.any():
            return None
        k, first = self.lowest, int(np.argmax(below))
        where = "below" if self.above[k] < 0 else "above"
        return (f"the recorded flight comes below limits.ground_clearance {self.clearance:g} m over the terrain "
                f"model from {self._when(first)} ({int(below.sum())} samples): lowest "
                f"{abs(self.above[k]):.1f} m {where} the ground at {self._when(k)} (east "
                f"{self.position[k, 0]:.0f} m, north {self.position[k, 1]:.0f} m)")

    def _when(self, k: int) -> str:
        return f"t = {self.t[k]:.2f} s" if self.timed else f"waypoint {k}"

    def words(self) -> str:
        s = self.summary()
        if s["min_above_ground_m"] is None:
            return "no sample in the air to measure over the terrain model"
        return (f"{s['min_above_ground_m']:.1f} to {s['max_above_ground_m']:.1f} m above the terrain model's ground "
                f"(lowest at {self._when(self.lowest)}; clearance {self.clearance:g} m)")


def over_ground(rec: Recording, path, origin, takeoff_amsl: float, clearance: float) -> GroundPass:
    """The recording (ENU in the frame of `origin`) over the terrain model at `path`, read around it;
    `takeoff_amsl` (m) is the height `up` is measured from. Exit 2 when the model does not cover it."""
    from wyfiwyg_cli.terrain.load import load_terrain
    from wyfiwyg_cli.terrain.model import Extent

    p = np.asarray(rec.position, float)
    terrain = load_terrain(path, origin, Extent.around(p[:, 0], p[:, 1], margin=MARGIN_M))
    above = terrain.above(p, takeoff_amsl)
    judged = np.ones(len(p), bool)
    high = np.flatnonzero(above >= clearance)
    starts, ends = rec.on_ground
    if starts:
        judged[: high[0] if len(high) else len(p)] = False
    if ends and len(high):
        judged[high[-1] + 1:] = False
    t = rec.t if rec.timed else np.arange(len(p), dtype=float)
    return GroundPass(np.asarray(t, float), p, above, judged, float(clearance), terrain.description, takeoff_amsl,
                      rec.timed)
