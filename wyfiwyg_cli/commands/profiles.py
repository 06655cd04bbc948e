from __future__ import annotations

import typer

from wyfiwyg_cli.commands._common import complete_profile, handles_errors, note, out, out_json, report_error


def template(name: str) -> str:
    """A profile file to start from: every key of profile `name`, with its unit, as `vehicle:` spells it."""
    from wyfiwyg_cli.shotfile.schema import vehicle_key_docs
    from wyfiwyg_cli.shotfile.vehicle import PROFILES
    from wyfiwyg_cli.shotfile.vehicle_files import folder, option_profile

    veh = option_profile(name, "--show")
    lines = [f"# A wyfiwyg vehicle profile: the limits of '{name}', to start from. Save it as",
             f"#   {folder()}/NAME.yaml",
             "# (then `vehicle: NAME`; `wyfiwyg profiles` lists it), or beside a shot (then `vehicle: ./NAME.yaml`).",
             "# Keys left out keep the values of `base`. Units as in a shot's `vehicle`: SI, angles in degrees.",
             f"description: {_yaml_text(veh.description)}",
             f"base: {name if name in PROFILES else 'default'}"]
    docs = vehicle_key_docs()
    for key, value in veh.to_file_dict().items():
        text = f"[{_number(value[0])}, {_number(value[1])}]" if isinstance(value, list) else _number(value)
        lines.append(f"{key}: {text}  # {docs[key]}")
    return "\n".join(lines)


def _number(value: float) -> str:
    """12 digits: what degrees come back from radians as (30, not 29.999999999999996)."""
    return repr(float(f"{value:.12g}"))


def _yaml_text(text: str) -> str:
    import json

    return json.dumps(text)  # a JSON string is a YAML string, quotes and all


@handles_errors
def command(
    as_json: bool = typer.Option(False, "--json", help="Print the profiles as JSON (file units)."),
    show: str | None = typer.Option(None, "--show", metavar="PROFILE", autocompletion=complete_profile,
                                    help="Print this profile as a profile file to start from (a template)."),
):
    """List the vehicle profiles a shot's `vehicle:` can name, with their limits: the built-in ones, then
    your own (`$XDG_CONFIG_HOME/wyfiwyg/vehicles/NAME.yaml`)."""
    from wyfiwyg_cli.base.errors import InputError
    from wyfiwyg_cli.shotfile.vehicle import PROFILES
    from wyfiwyg_cli.shotfile.vehicle_files import find, shadowed, user_profiles

    if show is not None:
        out(template(show))
        return
    own, profiles, code = user_profiles(), dict(PROFILES), 0
    for name in own:
        try:
            profiles[name] = find(name)
        except InputError as exc:  # every problem of that file; the others are listed all the same
            code = report_error(exc)
    files = {name: str(path) for name, path in own.items()}
    for path in shadowed():
        note(path, f"not a profile: '{path.stem}' is a built-in profile's name (rename the file)")
    if as_json:
        out_json({name: {"description": p.description, **({"file": files[name]} if name in files else {}),
                         **p.to_file_dict()} for name, p in profiles.items()})
        return code
    for name, p in profiles.items():
        d = p.to_file_dict()
        out(f"{name}: {p.description}" + (f" ({files[name]})" if name in files else ""))
        out(f"  mass {d['mass']:g} kg, horizontal force {d['max_horizontal_force']:.1f} N, thrust "
            f"{d['min_thrust']:.1f}..{d['max_thrust']:.1f} N, speed {d['max_horizontal_speed']:g} m/s "
            f"(up {d['max_ascent_speed']:g}, down {d['max_descent_speed']:g}), yaw rate {d['max_yaw_rate']:g} deg/s")
        out(f"  gimbal pitch {d['gimbal_pitch_range'][0]:g}..{d['gimbal_pitch_range'][1]:g} deg at "
            f"{d['gimbal_pitch_rate']:g} deg/s, yaw {d['gimbal_yaw_range'][0]:g}..{d['gimbal_yaw_range'][1]:g} deg at "
            f"{d['gimbal_yaw_rate']:g} deg/s, endurance {d['max_flight_time'] / 60:g} min, camera "
            f"{d['camera_hfov']:g} deg")
    return code
