"""Write new keyframe times into a shot file, keeping its comments, order and layout (ruamel.yaml's
round trip), so a re-timed shot is the user's own file with only the times changed."""

from __future__ import annotations

import io

from wyfiwyg_cli.base.errors import InputError


def with_times(text: str, times, file: str = "<shot>") -> str:
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    yaml = YAML(typ="rt")
    yaml.preserve_quotes = True
    yaml.width = 4096  # never re-wrap the user's lines
    offset = _sequence_offset(text)
    yaml.indent(mapping=2, sequence=offset + 2, offset=offset)
    try:
        data = yaml.load(text)
    except YAMLError as exc:
        raise InputError(f"{file}: cannot re-read the shot for writing times: {exc}") from None
    keyframes = data["keyframes"]
    if len(keyframes) != len(times):
        raise InputError(f"{file}: keyframes: expected {len(times)} keyframes, found {len(keyframes)}")
    for kf, t in zip(keyframes, times, strict=True):
        given = kf.get("time")
        if isinstance(given, (int, float)) and not isinstance(given, bool) and float(given) == float(t):
            continue  # an anchor: the user's own spelling stays
        # The times come rounded where they were chosen and exact where they were kept: write them
        # as they are (Python's shortest float repr), so planning the file reproduces the plan.
        value = float(t)
        kf["time"] = int(value) if value == int(value) else value
    buf = io.StringIO()
    yaml.dump(data, buf)
    return buf.getvalue()


def _sequence_offset(text: str) -> int:
    """How far the file indents a block sequence's dashes under their key (ruamel needs telling)."""
    for line in text.splitlines():
        stripped = line.lstrip(" ")
        if stripped.startswith("- "):
            return len(line) - len(stripped)
    return 2
