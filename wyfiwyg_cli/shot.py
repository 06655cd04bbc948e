"""Deprecated since 0.3.0, removed in the release after: the shot format is `wyfiwyg_cli.shotfile`
now; use `from wyfiwyg_cli import load_shot`. This module re-exports the 0.2.0 module's public names
so that code written for 0.2.0 keeps working, with a DeprecationWarning where it is imported."""

import warnings

from wyfiwyg_cli.base.geo import *  # noqa: F403
from wyfiwyg_cli.shotfile.checks import *  # noqa: F403
from wyfiwyg_cli.shotfile.load import *  # noqa: F403
from wyfiwyg_cli.shotfile.polygons import *  # noqa: F403
from wyfiwyg_cli.shotfile.types import *  # noqa: F403

warnings.warn("wyfiwyg_cli.shot is deprecated: use `from wyfiwyg_cli import load_shot` (wyfiwyg_cli.shotfile)",
              DeprecationWarning, stacklevel=2)
