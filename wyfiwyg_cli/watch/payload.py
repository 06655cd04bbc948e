"""What the page draws of one plan, as strict JSON: the plots' series (thinned to what a screen shows),
the side view (height along the path over the ground), the keyframes asked and delivered, the scene,
the limits, the summary table and the warnings."""

from __future__ import annotations

import math

import numpy as np

MAX_POINTS = 1500  # per plotted series: more than a plot's width in pixels


def _thin(n: int) -> np.ndarray:
    """Indices of at most MAX_POINTS samples out of n, both ends kept."""
    return np.unique(np.linspace(0, n - 1, min(n, MAX_POINTS)).round().astype(int))


def _r(values, digits: int = 3) -> list:
    return np.round(np.asarray(values, float), digits).tolist()


def plan_payload(result, table: str) -> dict:
    """The page's data of `result` (a PlanResult); `table` is its summary as `plan` prints it."""
    from wyfiwyg_cli.optimiser.metrics import keyframe_errors
    from wyfiwyg_cli.preview.profile import side_view
    from wyfiwyg_cli.preview.series import path_progress, turn_progress

    traj, shot = result.trajectory, result.shot
    at = _thin(len(traj.t))
    series = {
        "t": _r(traj.t[at]), "east": _r(traj.position[at, 0], 2), "north": _r(traj.position[at, 1], 2),
        "up": _r(traj.position[at, 2], 2), "speed": _r(traj.speed[at], 2),
        "heading_deg": _r(np.degrees(traj.heading_rad[at]), 1),
        "path": _r(path_progress(traj)[at], 4), "turn": _r(turn_progress(traj)[at], 4),
    }
    pose = traj.at_time(np.asarray(traj.keyframe_times, float))
    errs = keyframe_errors(traj, shot, traj.keyframe_times)
    keyframes = [{"name": k.name, "time_s": float(t), "hold_s": float(k.hold),
                  "asked": _r(k.position, 2), "asked_heading_deg": round(math.degrees(k.heading_rad), 1),
                  "asked_pitch_deg": round(math.degrees(k.pitch_rad), 1),
                  "delivered": _r(pose.position[i], 2),
                  "delivered_heading_deg": round(float(np.degrees(pose.heading_rad[i])), 1),
                  "delivered_pitch_deg": round(float(np.degrees(pose.pitch_rad[i])), 1),
                  "error_m": round(float(errs["position_m"][i]), 3),
                  "error_heading_deg": round(float(np.degrees(errs["heading_rad"][i])), 2),
                  "error_pitch_deg": round(float(np.degrees(errs["pitch_rad"][i])), 2)}
                 for i, (k, t) in enumerate(zip(shot.keyframes, traj.keyframe_times, strict=True))]
    scene = [_scene_object(o) for o in shot.scene]
    side = side_view(result)
    lim = shot.limits
    return {
        "name": shot.name,
        "duration_s": float(traj.duration),
        "table": table,
        "warnings": list(result.summary["warnings"]),
        "series": series,
        "keyframes": keyframes,
        "profile": {"distance": _r(side.distance[at], 2), "height": _r(side.height[at], 2),
                    "ground": _r(side.ground[at], 2), "clearance": side.clearance, "amsl": side.amsl,
                    "model": side.model, "keyframe_distance": _r(side.keyframe_distance, 2),
                    "keyframe_height": _r(side.keyframe_height, 2),
                    "keyframe_above_ground": _r(side.keyframe_above_ground, 1),
                    "passed": [{"name": o.name, "start": round(o.start, 2), "end": round(o.end, 2),
                                "bottom": round(o.bottom, 2), "top": round(o.top, 2)} for o in side.passed]},
        "scene": scene,
        "limits": {"min_altitude": lim.min_altitude, "max_altitude": lim.max_altitude,
                   "max_distance": lim.max_distance,
                   "fence": None if lim.fence is None else _r(lim.fence, 2)},
    }


def _scene_object(o) -> dict:
    """A scene object for the map: a solid's footprint (turned boxes and cylinders as they stand) and,
    for one kept out, the footprint grown by its clearance, as the preview's map draws them."""
    from wyfiwyg_cli.shotfile import scene

    d = {"kind": o.kind, "name": o.name, "center": None if o.center is None else _r(o.center, 2)}
    if o.solid:
        d["footprint"] = _r(scene.outline(o), 2)
        d["grown"] = _r(scene.outline(o, o.clearance), 2) if o.keep_out else None
    return d
