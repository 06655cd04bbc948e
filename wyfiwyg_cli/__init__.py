"""wyfiwyg: what you fly is what you get.

Aerial video shots described as camera keyframes become smooth, dynamically feasible quadrotor +
gimbal trajectories (the CHI paper's optimiser), previews, mission files and MAVLink flights. The CLI
(``wyfiwyg``) is a thin layer over this package; everything it does can be called from Python. One
entry point per concern, imported when first used (so that ``wyfiwyg --help`` stays fast)::

    from wyfiwyg_cli import load_shot, plan_shot, optimize_times

The subpackages, lowest layer first (docs/architecture.md): ``base``, ``shotfile``, ``optimiser``,
``mission``, ``preview`` and ``export``, ``recordings``, ``mavlink``, ``watch``, ``commands``.
"""

from __future__ import annotations

import importlib

# name -> the module that defines it. Nothing is imported here: `python -m wyfiwyg_cli` imports this
# package before its signal handlers exist (wyfiwyg_cli/__main__.py), so this stays as short as it can.
_ENTRY_POINTS = {
    "__version__": "wyfiwyg_cli.base",
    "load_shot": "wyfiwyg_cli.shotfile.load",  # a shot file -> Shot
    "Shot": "wyfiwyg_cli.shotfile.types",
    "plan_shot": "wyfiwyg_cli.optimiser.planner",  # Shot -> PlanResult
    "PlanResult": "wyfiwyg_cli.optimiser.planner",
    "optimize_times": "wyfiwyg_cli.optimiser.timing",  # Shot -> re-timed keyframes and plans
    "load_plan": "wyfiwyg_cli.optimiser.planfile",  # a plan file -> PlanResult, verified
    "export_trajectory": "wyfiwyg_cli.export.formats",  # Trajectory -> mission or tour files
    "load_recording": "wyfiwyg_cli.recordings",  # a recorded flight -> Recording
    "WyfiwygError": "wyfiwyg_cli.base.errors",  # what every failure the CLI reports derives from
}

__all__ = list(_ENTRY_POINTS)


def __getattr__(name: str):
    if name in _ENTRY_POINTS:
        value = getattr(importlib.import_module(_ENTRY_POINTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'wyfiwyg_cli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_ENTRY_POINTS))
