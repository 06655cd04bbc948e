"""The one exception hierarchy. Each error carries its exit code; the CLI maps them in one place."""

from __future__ import annotations


class WyfiwygError(Exception):
    """Base of every error the tool raises on purpose."""

    exit_code = 1
    code = "failure"  # its diagnostics' code when it was raised without any (base/diagnostics.py)

    def __init__(self, message: str, problems: list[str] | None = None, diagnostics: list | None = None):
        super().__init__(message)
        self.message = message
        self.problems = problems or []
        self.diagnostics = diagnostics or []  # base.diagnostics.Diagnostic, one per problem

    def lines(self) -> list[str]:
        """What the user is shown, one line per problem."""
        return self.problems or [self.message]


class InputError(WyfiwygError):
    """Bad input or usage (exit 2): a malformed file, a bad option, colliding outputs."""

    exit_code = 2
    code = "bad-input"


class InfeasibleError(InputError):
    """Limits that leave no feasible trajectory (exit 2, naming the limits)."""

    code = "infeasible"


class ResultError(WyfiwygError):
    """Valid input whose result misses what it must (exit 3): strict misses, tolerances, preflight."""

    exit_code = 3
    code = "result"


class SolverError(WyfiwygError):
    """The QP solver failed for a reason that is not the input's fault (exit 1)."""


class LinkError(WyfiwygError):
    """A MAVLink link was lost, timed out, or the vehicle refused (exit 1)."""


class OutputError(WyfiwygError):
    """Writing an output failed (exit 1)."""


def worst_exit_code(codes: list[int]) -> int:
    """Severity order of the CLI contract: 1, then 2, then 3, then 0."""
    for code in (1, 2, 3):
        if code in codes:
            return code
    return 0
