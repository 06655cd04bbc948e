"""Deprecated since 0.3.0, removed in the release after: global time optimisation is
`wyfiwyg_cli.optimiser.timing` now; use `from wyfiwyg_cli import optimize_times`. This module
re-exports its public names so that code written for 0.2.0 keeps working, with a DeprecationWarning
where it is imported."""

import warnings

from wyfiwyg_cli.optimiser.timing import *  # noqa: F403

warnings.warn("wyfiwyg_cli.timing is deprecated: use `from wyfiwyg_cli import optimize_times` "
              "(wyfiwyg_cli.optimiser.timing)", DeprecationWarning, stacklevel=2)
