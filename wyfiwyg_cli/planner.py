"""Deprecated since 0.3.0, removed in the release after: the planner is
`wyfiwyg_cli.optimiser.planner` now; use `from wyfiwyg_cli import plan_shot`. This module re-exports
its public names so that code written for 0.2.0 keeps working, with a DeprecationWarning where it is
imported."""

import warnings

from wyfiwyg_cli.optimiser.planner import *  # noqa: F403

warnings.warn("wyfiwyg_cli.planner is deprecated: use `from wyfiwyg_cli import plan_shot` "
              "(wyfiwyg_cli.optimiser.planner)", DeprecationWarning, stacklevel=2)
