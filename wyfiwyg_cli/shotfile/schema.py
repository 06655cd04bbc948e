"""JSON Schema (draft 2020-12) of shot files, for editors' YAML language servers.

Built from the same key lists the validator uses (shot.TOP_KEYS, shot.KEYFRAME_KEYS, shot.SCENE_KINDS,
vehicle.FILE_KEYS, the default weights); tests check that the key sets agree and that every
bundled shot validates against it.
"""

from __future__ import annotations

from wyfiwyg_cli.shotfile import types as shot_types
from wyfiwyg_cli.shotfile import vehicle as vehicle_mod

NUM = {"type": "number"}
POSITIVE = {**NUM, "exclusiveMinimum": 0}
_CLEARANCE = {**NUM, "minimum": 0}


def _vec(n: int, description: str, mag: float | None = None) -> dict:
    items = {**NUM, "minimum": -mag, "maximum": mag} if mag else NUM
    return {"type": "array", "items": items, "minItems": n, "maxItems": n, "description": description}


def _on_ground_centre(mag: float) -> dict:
    return {"oneOf": [_vec(3, "[east, north, up] of its centre", mag),
                      _vec(2, "[east, north] of its centre, with above_ground: standing on the terrain model", mag)]}


_ABOVE_GROUND = {**NUM, "description": "with a terrain model and a center [east, north]: metres from the ground "
                 "to its base (0: standing on it; from the lowest ground under it, its height over the highest)"}


_VEHICLE_DOC = {
    "mass": "kg", "max_horizontal_force": "N, bound on the horizontal force's magnitude",
    "max_thrust": "N, upper bound of the vertical force", "min_thrust": "N, lower bound of the vertical force",
    "yaw_inertia": "kg m^2", "max_yaw_torque": "N m", "max_horizontal_speed": "m/s", "max_ascent_speed": "m/s",
    "max_descent_speed": "m/s", "max_yaw_rate": "deg/s, body", "gimbal_pitch_range": "[min, max] deg",
    "gimbal_yaw_range": "[min, max] deg relative to the body", "gimbal_pitch_rate": "deg/s",
    "gimbal_yaw_rate": "deg/s", "cruise_speed": "m/s, fills in missing keyframe times",
    "cruise_yaw_rate": "deg/s, fills in missing keyframe times", "max_flight_time": "s, endurance",
    "camera_hfov": "deg", "camera_aspect": "width / height",
    "max_horizontal_jerk": "m/s^3, bound on the horizontal jerk's magnitude (absent: unbounded)",
    "max_vertical_jerk": "m/s^3, bound on the vertical jerk (absent: unbounded)",
    "drag": "1/s, linear air drag: the horizontal force bound holds m (a + drag v)",
}


def vehicle_key_docs() -> dict[str, str]:
    """Each key of a vehicle mapping with its unit and meaning (the schema's descriptions)."""
    return dict(_VEHICLE_DOC)


def shot_schema() -> dict:
    profiles = list(vehicle_mod.PROFILES)
    vehicle_props = {
        key: (_vec(2, doc) if key.endswith("_range") else {**NUM, "description": doc})
        for key, doc in _VEHICLE_DOC.items()
    }
    vehicle_props["base"] = {"enum": profiles, "description": "profile that the other keys override"}
    w = shot_types.DEFAULT_WEIGHTS
    m, t_max, w_max = shot_types.MAX_COORDINATE_M, shot_types.MAX_TIME_S, shot_types.MAX_WEIGHT
    keyframe = {
        "type": "object",
        "additionalProperties": False,
        "required": ["position"],
        "properties": {
            "position": {"oneOf": [_vec(3, "[east, north, up] metres from the origin", m),
                                   _vec(2, "[east, north] metres from the origin, with above_ground", m)]},
            "above_ground": {**NUM, "description": "with a terrain model and a position [east, north]: metres "
                             "above the model's ground there"},
            "heading": {**NUM, "description": "camera heading, degrees clockwise from north"},
            "pitch": {**NUM, "minimum": -90, "maximum": 90, "description": "camera pitch, degrees, negative down"},
            "look_at": {"oneOf": [
                _vec(3, "[east, north, up] point centred at this keyframe (instead of heading/pitch)", m),
                {"type": "object", "additionalProperties": False, "required": ["position", "above_ground"],
                 "description": "with a terrain model: a point [east, north] above_ground metres over the ground",
                 "properties": {"position": _vec(2, "[east, north] metres from the origin", m),
                                "above_ground": NUM}}]},
            "time": {**NUM, "minimum": 0, "maximum": t_max,
                     "description": "seconds from the start; filled in when missing"},
            "turn": {"enum": ["cw", "ccw"], "description": "direction of the heading change from the previous one"},
            "hold": {**NUM, "minimum": 0, "maximum": t_max, "description": "seconds to hold this pose"},
            "weight": {**NUM, "minimum": 0, "maximum": shot_types.MAX_KEYFRAME_WEIGHT,
                       "description": "multiplies this keyframe's costs"},
            "name": {"type": "string"},
        },
        "not": {"required": ["look_at", "heading"]},
        "if": {"required": ["above_ground"]},
        "then": {"properties": {"position": {"maxItems": 2}}},
        "else": {"properties": {"position": {"minItems": 3}}},
    }
    props = {
        "version": {"enum": list(shot_types.VERSIONS),
                    "description": "2: scene boxes and cylinders are keep-out volumes; 1: scenes for previews only"},
        "name": {"type": "string"},
        "origin": {
            "type": "object", "additionalProperties": False, "required": ["lat", "lon"],
            "properties": {"lat": {**NUM, "minimum": -90, "maximum": 90},
                           "lon": {**NUM, "minimum": -180, "maximum": 180},
                           "alt": {**NUM, "description": "metres above mean sea level"}},
        },
        "vehicle": {"oneOf": [
            {"enum": profiles},
            # A profile file beside the shot; the user's own profiles, by name, are unknown to a schema.
            {"type": "string", "pattern": r"(/|\.ya?ml$)", "not": {"enum": profiles},
             "description": "a profile file, relative to the shot (./my.yaml)"},
            {"type": "object", "additionalProperties": False, "properties": vehicle_props},
        ]},
        "limits": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "min_altitude": {**NUM, "default": 0}, "max_altitude": {**NUM, "default": 120},
                "fence": {"type": "array", "minItems": 3, "items": _vec(2, "[east, north]", m),
                          "description": "convex polygon the trajectory stays inside"},
                "max_distance": {**NUM, "exclusiveMinimum": 0, "description": "m from the origin (16-gon)"},
                "clearance": {**_CLEARANCE, "default": shot_types.DEFAULT_CLEARANCE,
                              "description": "version 2: m the path keeps from every keep-out object"},
                "ground_clearance": {**NUM, "minimum": 0, "default": shot_types.DEFAULT_GROUND_CLEARANCE,
                                     "description": "with a terrain model: m the path keeps above the ground"},
                "max_above_ground": {**NUM, "exclusiveMinimum": 0, "default": shot_types.DEFAULT_MAX_ABOVE_GROUND,
                                     "description": "with a terrain model: m above the ground the path stays "
                                     "below"},
            },
        },
        "terrain": {"type": "string", "description": "terrain model relative to the shot file: an SRTM .hgt or "
                    ".hgt.zip tile, a GeoTIFF, or a folder of them"},
        "timing": {
            "type": "object", "additionalProperties": False,
            "properties": {"dt": {**NUM, "minimum": 0.005, "maximum": 1, "default": 0.05},
                           "start": {"enum": ["rest", "free"], "default": "rest"},
                           "end": {"enum": ["rest", "free"], "default": "rest"}},
        },
        "weights": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "position": {**NUM, "minimum": 0, "maximum": w_max, "default": w["position"],
                             "description": "E^k, per m^2"},
                "orientation": {**NUM, "minimum": 0, "maximum": w_max, "default": w["orientation"],
                                "description": "E^o, per rad^2"},
                "smoothness": {**NUM, "minimum": 1 / w_max, "maximum": w_max, "default": w["smoothness"],
                               "description": "E^d, per (m/s^3)^2 s"},
                "time": {**NUM, "exclusiveMinimum": 0, "maximum": w_max, "default": w["time"],
                         "description": "cost per second of duration in time optimisation"},
            },
        },
        "keyframes": {"type": "array", "minItems": 2, "items": keyframe},
        "camera": {"type": "object", "additionalProperties": False,
                   "properties": {"hfov": {**NUM, "exclusiveMinimum": 0, "maximum": 179},
                                  "aspect": {**NUM, "exclusiveMinimum": 0}}},
        "scene": {"type": "array", "items": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "name": {"type": "string"},
                "box": {"type": "object", "additionalProperties": False, "required": ["center", "size"],
                        "properties": {"center": _on_ground_centre(m), "above_ground": _ABOVE_GROUND,
                                       "size": {**_vec(3, "[x, y, z] metres", m), "items": POSITIVE},
                                       "heading": {**NUM, "description": "version 2: the box's y axis, degrees "
                                                   "clockwise from north"}}},
                "cylinder": {"type": "object", "additionalProperties": False,
                             "required": ["center", "radius", "height"],
                             "description": "version 2: a vertical cylinder",
                             "properties": {"center": _on_ground_centre(m), "above_ground": _ABOVE_GROUND,
                                            "radius": POSITIVE, "height": POSITIVE}},
                "point": _vec(3, "[east, north, up]"),
                "ground": {"type": ["object", "null"], "properties": {"size": NUM}},
                "clearance": {**_CLEARANCE, "description": "version 2, boxes and cylinders: m the path keeps "
                              "from this object (default limits.clearance)"},
                "keep_out": {"type": "boolean", "default": True,
                             "description": "version 2, boxes and cylinders: false for previews only"},
            },
            "oneOf": [{"required": [kind]} for kind in shot_types.SCENE_KINDS],
            "if": {"anyOf": [{"required": ["point"]}, {"required": ["ground"]}]},
            "then": {"not": {"anyOf": [{"required": ["clearance"]}, {"required": ["keep_out"]}]}},
        }},
    }
    version_1 = {  # scenes for previews only: none of version 2's keep-out keys
        "properties": {
            "limits": {"not": {"required": ["clearance"]}},
            "scene": {"items": {
                "not": {"anyOf": [{"required": ["cylinder"]}, {"required": ["clearance"]},
                                  {"required": ["keep_out"]}, {"properties": {"box": {"required": ["heading"]}},
                                                               "required": ["box"]}]}}},
        },
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://wyfiwyg.invalid/schema/shot-v2.json",
        "title": "wyfiwyg shot file, version 2 (or 1)",
        "type": "object",
        "additionalProperties": False,
        "required": ["version", "keyframes"],
        "properties": props,
        "if": {"properties": {"version": {"const": 1}}},
        "then": version_1,
    }
