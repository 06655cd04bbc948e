from __future__ import annotations

import typer

from wyfiwyg_cli.commands._common import handles_errors, out, out_json


@handles_errors
def command(as_json: bool = typer.Option(False, "--json", help="Print the profiles as JSON (file units).")):
    """List the vehicle profiles a shot's `vehicle:` can name, with their limits."""
    from wyfiwyg_cli.shotfile.vehicle import PROFILES

    if as_json:
        out_json({name: {"description": p.description, **p.to_file_dict()} for name, p in PROFILES.items()})
        return
    for name, p in PROFILES.items():
        d = p.to_file_dict()
        out(f"{name}: {p.description}")
        out(f"  mass {d['mass']:g} kg, horizontal force {d['max_horizontal_force']:.1f} N, thrust "
            f"{d['min_thrust']:.1f}..{d['max_thrust']:.1f} N, speed {d['max_horizontal_speed']:g} m/s "
            f"(up {d['max_ascent_speed']:g}, down {d['max_descent_speed']:g}), yaw rate {d['max_yaw_rate']:g} deg/s")
        out(f"  gimbal pitch {d['gimbal_pitch_range'][0]:g}..{d['gimbal_pitch_range'][1]:g} deg at "
            f"{d['gimbal_pitch_rate']:g} deg/s, yaw {d['gimbal_yaw_range'][0]:g}..{d['gimbal_yaw_range'][1]:g} deg at "
            f"{d['gimbal_yaw_rate']:g} deg/s, endurance {d['max_flight_time'] / 60:g} min, camera "
            f"{d['camera_hfov']:g} deg")
