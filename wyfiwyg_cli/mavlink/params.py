"""Vehicle parameters that `fly` sets for one flight, and puts back.

Before a parameter is changed, its value is written to a record file (atomically, merged with what
an earlier flight left there, never overwriting an original already saved). When the flight has
ended (never while AUTO flies the mission) the originals are restored and the record is emptied. A
run that died in between leaves the record, and the next `fly` on that vehicle restores it before
anything else. A parameter is only put back if it still holds the value this tool set: one that
somebody has changed since, or another vehicle answering with the same system id, is left alone.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from wyfiwyg_cli.base.errors import InputError, LinkError
from wyfiwyg_cli.base.fileio import write_json_atomic

RECORD_FORMAT = "wyfiwyg-param-record"
SAME_VALUE = 1e-4  # relative: PARAM_VALUE carries a float32
# PX4 applies COM_OBL_RC_ACT again while its OFFBOARD-loss failsafe holds the vehicle: on its SITL, the
# next fly after a SIGKILLed stream restored the default 0 and the hold became an RTL at once. So it
# stays in the record while the vehicle is armed in a failsafe (state.in_failsafe).
NOT_IN_FAILSAFE = {"COM_OBL_RC_ACT"}


def default_record_path() -> Path:
    """Beside the user's other tool state ($XDG_STATE_HOME, ~/.local/state by default)."""
    base = os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state"
    return Path(base) / "wyfiwyg" / "fly-params.json"


def _same(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=SAME_VALUE, abs_tol=1e-6)


@dataclass
class ParamRecord:
    """The record file: per vehicle (system id), each changed parameter's original and our value."""

    path: Path
    vehicles: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)

    @classmethod
    def load(cls, path: Path) -> ParamRecord:
        try:
            doc = json.loads(Path(path).read_text(encoding="utf-8"))
        except FileNotFoundError:
            return cls(Path(path))
        except (OSError, ValueError) as exc:
            raise InputError(f"{path}: not a parameter record this tool can read ({exc}); move it away to "
                             f"fly without restoring it") from None
        if not isinstance(doc, dict) or doc.get("format") != RECORD_FORMAT:
            raise InputError(f"{path}: format: expected {RECORD_FORMAT!r}, found {doc.get('format')!r}"
                             if isinstance(doc, dict) else f"{path}: expected a JSON object")
        vehicles = {}
        for sysid, params in (doc.get("vehicles") or {}).items():
            vehicles[str(sysid)] = {name: {"original": float(v["original"]), "set": float(v["set"])}
                                    for name, v in params.items()}
        return cls(Path(path), vehicles)

    def save(self) -> None:
        write_json_atomic(self.path, {"format": RECORD_FORMAT, "version": 1,
                                      "vehicles": {k: v for k, v in self.vehicles.items() if v}}, indent=2)


def apply(link, wanted: dict[str, float], record_path: Path) -> dict[str, tuple[float, float]]:
    """Set `wanted` on the vehicle, recording each original first. Returns name -> (original, new)
    for what changed. Raises LinkError when a parameter cannot be read or set (nothing flies then)."""
    from wyfiwyg_cli.mavlink.state import read_param, set_param

    record = ParamRecord.load(record_path)
    mine = record.vehicles.setdefault(str(link.target_system), {})
    changes = {}
    for name, value in wanted.items():
        now = read_param(link, name)
        if now is None:
            raise LinkError(f"the vehicle does not report parameter {name}: not changing it")
        if _same(now, value):
            continue
        entry = mine.get(name)
        # An original saved by an earlier run that was never restored stays the original.
        mine[name] = {"original": entry["original"] if entry else now, "set": float(value)}
        record.save()
        stored = set_param(link, name, value)
        if stored is None or not _same(stored, value):
            raise LinkError(f"the vehicle did not take {name} = {value:g} (it reports {stored})")
        changes[name] = (mine[name]["original"], float(value))
    return changes


def pending(link, record_path: Path) -> bool:
    """Whether the record holds parameters of this vehicle still to be restored."""
    return bool(ParamRecord.load(record_path).vehicles.get(str(link.target_system)))


def restore(link, record_path: Path) -> dict[str, float]:
    """Put back what the record holds for this vehicle; returns name -> restored value. Parameters
    that no longer hold the value we set are left as they are (and dropped from the record); those
    that would change a failsafe under way (NOT_IN_FAILSAFE) wait in the record."""
    from wyfiwyg_cli.mavlink.state import in_failsafe, read_param, set_param

    record = ParamRecord.load(record_path)
    mine = record.vehicles.get(str(link.target_system))
    if not mine:
        return {}
    restored = {}
    for name, entry in list(mine.items()):
        if name in NOT_IN_FAILSAFE and in_failsafe(link):
            continue
        now = read_param(link, name)
        if now is None:
            continue  # not answering now: keep it in the record for the next run
        if _same(now, entry["set"]):
            stored = set_param(link, name, entry["original"])
            if stored is None or not _same(stored, entry["original"]):
                continue
            restored[name] = entry["original"]
        del mine[name]
        record.save()
    return restored
