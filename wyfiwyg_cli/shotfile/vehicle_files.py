"""Vehicle profiles as files: `vehicle: ./my.yaml` in a shot (relative to the shot), `--vehicle my.yaml`
(relative to the current folder), and the user's own profiles in `$XDG_CONFIG_HOME/wyfiwyg/vehicles/`
(`NAME.yaml` is the profile NAME), each checked as a shot is, every problem as FILE:LINE:COL."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from wyfiwyg_cli.base.diagnostics import Diagnostic
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.shotfile.vehicle import PROFILES, Vehicle, unknown_profile

SUFFIXES = (".yaml", ".yml")
MAX_PROFILE_BYTES = 64 << 10  # a profile is a few dozen lines


def folder() -> Path:
    """Where the user's own profiles are (the XDG base directory rule: ~/.config without the variable)."""
    base = os.environ.get("XDG_CONFIG_HOME") or ""
    return Path(base if os.path.isabs(base) else Path.home() / ".config") / "wyfiwyg" / "vehicles"


def user_profiles() -> dict[str, Path]:
    """The user's profiles by name, in name order; a file named as a built-in profile is not one of them
    (`profiles` says so), so that `vehicle: default` means the same on every machine."""
    try:
        entries = sorted(folder().iterdir())
    except OSError:  # no folder: no profiles of one's own
        return {}
    return {p.stem: p for p in entries if p.suffix in SUFFIXES and p.is_file() and p.stem not in PROFILES}


def shadowed() -> list[Path]:
    """The user's files that a built-in profile's name hides."""
    try:
        return [p for p in sorted(folder().iterdir()) if p.suffix in SUFFIXES and p.stem in PROFILES]
    except OSError:
        return []


def names() -> list[str]:
    return list(PROFILES) + list(user_profiles())


def is_file_name(name: str) -> bool:
    """A `vehicle:` or `--vehicle` value that names a file rather than a profile."""
    return name.endswith(SUFFIXES) or "/" in name or os.sep in name


def unknown(name) -> str:
    return unknown_profile(name, user_profiles(), files=True)


def read_profile(path: Path) -> Vehicle:
    """A profile file: the keys of a shot's `vehicle` mapping (`base` a built-in profile) and an optional
    `description`; named after the file. InputError with every problem, in the file's own lines."""
    # Here, not above: shell completion lists the profiles' names without numpy and YAML.
    from wyfiwyg_cli.base.fileio import read_input
    from wyfiwyg_cli.base.textread import decode_utf8
    from wyfiwyg_cli.shotfile.checks import Checker, Problems, read_vehicle
    from wyfiwyg_cli.shotfile.yamlmarks import load_yaml

    file = str(path)
    data, marks = load_yaml(decode_utf8(read_input(path, "a vehicle profile", cap=MAX_PROFILE_BYTES), file), file)
    problems = Problems(marks)
    ch = Checker(problems)
    description = f"from {file}"
    if isinstance(data, dict) and "description" in data:
        description = ch.text(("description",), data["description"]) or description
        data = {k: v for k, v in data.items() if k != "description"}
    veh = read_vehicle(ch, data, path=(), extra_keys={"description"})
    problems.raise_if_any()
    return dataclasses.replace(veh, name=path.stem, description=description)


def find(name: str, folder_of_names: Path | None = None) -> Vehicle:
    """The profile `name` names: a built-in, a file (relative to `folder_of_names`, the shot's folder,
    when given), or one of the user's; InputError otherwise, or with the profile file's problems."""
    if name in PROFILES:
        return PROFILES[name]
    if is_file_name(name):
        path = Path(name).expanduser()
        return read_profile(path if folder_of_names is None or path.is_absolute() else folder_of_names / path)
    own = user_profiles().get(name)
    if own is None:
        raise InputError(unknown(name), diagnostics=[Diagnostic("unknown-profile", "error", unknown(name))])
    return read_profile(own)


def option_profile(name: str, option: str = "--vehicle") -> Vehicle:
    """An option's profile (a file relative to the current folder)."""
    if name not in PROFILES and not is_file_name(name) and name not in user_profiles():
        raise InputError(f"{option}: {unknown(name)}")
    return find(name)
