"""Problems and warnings as records a pipeline can key on: a stable code (docs/cli.md lists them), the
file, line, column and key path, a severity, the message; and what each becomes in `--json` and as a
GitHub Actions annotation (`--format github`).

Warnings travel through the program as text (a plan's `summary.warnings` is a list of text): `Coded`
is that text carrying its code and key path from where it is made, so that nothing reads them back
out of the words."""

from __future__ import annotations

from dataclasses import asdict, dataclass

# code -> (severity, what it means). Stable: a pipeline may match on them; a new one may come, none changes meaning.
CODES = {
    # errors: the input is wrong (exit 2)
    "yaml-syntax": ("error", "the file is not YAML, or YAML a shot cannot be (a tag, a forbidden character)"),
    "empty-file": ("error", "the file is empty"),
    "unsupported-version": ("error", "a `version` this tool does not read"),
    "unknown-key": ("error", "a key the format does not have (the message names the nearest one)"),
    "missing-key": ("error", "a key that must be there is not"),
    "duplicate-key": ("error", "a key given twice in one mapping"),
    "invalid-value": ("error", "a value of the wrong kind or out of its range"),
    "unknown-profile": ("error", "a vehicle name that is no profile"),
    "infeasible-limits": ("error", "limits that leave no feasible trajectory"),
    "needs-version-2": ("error", "a key that only version 2 files have"),
    "needs-terrain": ("error", "a key that needs a terrain model"),
    "terrain-model": ("error", "a terrain model that cannot be read or does not cover the shot"),
    "below-ground": ("error", "a keyframe below the terrain model's ground"),
    "keyframe-outside": ("error", "a keyframe outside the limits, the fence or inside a keep-out object"),
    "keyframe-times": ("error", "keyframe times out of order or too close"),
    "bad-polygon": ("error", "a fence that is not a simple convex polygon with an area"),
    "too-large": ("error", "a shot over the stage cap, a plan or render over the budget (without --force-large)"),
    "infeasible": ("error", "a shot whose plan cannot exist with its limits (the hover thrust, the stages)"),
    "bad-input": ("error", "any other bad input or usage"),
    "keyframe-missed-strict": ("error", "--strict: a keyframe missed beyond the tolerance (exit 3)"),
    "result": ("error", "any other result that misses what it must (exit 3)"),
    "failure": ("error", "a runtime failure (exit 1): the solver, a file that cannot be written"),
    # warnings and notes: the plan is made, but not quite as asked (exit 0; with --strict a miss is exit 3)
    "keyframe-missed": ("warning", "a keyframe the plan misses beyond the tolerance, and the limit holding it back"),
    "limit-touched": ("warning", "a vehicle or envelope limit the plan touches, with when"),
    "keyframe-in-clearance": ("warning", "a keyframe inside a keep-out object's clearance, which the plan keeps"),
    "object-crossed": ("warning", "the path crossing a scene object that is not kept out"),
    "solver-status": ("warning", "the solver ended with another status than solved"),
    "keyframe-lifted": ("warning", "a keyframe below limits.ground_clearance, lifted to it"),
    "origin-altitude": ("warning", "origin.alt far from the terrain model's ground at the origin"),
    "flat-ground": ("warning", "a wide shot without a terrain model, whose ground is taken as flat"),
    "fence-simplified": ("warning", "a fence simplified into the polygon the plan keeps"),
    "keyframe-unreachable": ("warning", "validate: a keyframe no plan can reach at the times asked, and the time "
                             "that would"),
    "angle-radians": ("note", "every heading and pitch given looks like radians, where degrees are read"),
    "heading-turns": ("note", "a heading of more than a full turn (a typo?), read modulo 360"),
    "retimed": ("note", "what --optimize-time or --fit-timing changed"),
}

class Coded(str):
    """A message (a str wherever messages are text) with its code and the key path it is about."""

    code = "bad-input"
    path: tuple = ()

    def __new__(cls, code: str, text: str, path: tuple = ()):
        self = super().__new__(cls, text)
        self.code, self.path = code, tuple(path)
        return self

    def __getnewargs__(self):  # pickled to a batch's workers and back: the text, then the attributes
        return (self.code, str(self), self.path)


@dataclass(frozen=True)
class Diagnostic:
    code: str
    severity: str
    message: str
    file: str | None = None
    line: int | None = None
    column: int | None = None
    key: str | None = None  # the key path as messages write it: keyframes[1] (k2).pitch

    def to_dict(self) -> dict:
        return asdict(self)

    def github(self) -> str:
        """The GitHub Actions workflow command that shows it on its line of the file."""
        level = {"error": "error", "warning": "warning", "note": "notice"}[self.severity]
        props = [f"{name}={_escape(value, True)}" for name, value in
                 (("file", self.file), ("line", self.line), ("col", self.column)) if value is not None]
        props.append(f"title={_escape(self.code, True)}")
        # A problem's message says what is wrong with its key; a warning's names what it is about itself.
        text = self.message if not self.key or self.message.startswith(self.key) else f"{self.key}: {self.message}"
        return f"::{level} {','.join(props)}::{_escape(text)}"


def _escape(value, prop: bool = False) -> str:
    """The escapes of GitHub's workflow commands (toolkit's command.ts): a message keeps its colons."""
    text = str(value).replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
    return text.replace(":", "%3A").replace(",", "%2C") if prop else text


def of_error(exc: BaseException, file: str | None = None) -> list[Diagnostic]:
    """An error's diagnostics: those it was raised with, else one per line it shows, coded by its kind."""
    from wyfiwyg_cli.base.errors import WyfiwygError

    if isinstance(exc, WyfiwygError):
        if exc.diagnostics:
            return [d if d.file else Diagnostic(**{**d.to_dict(), "file": file}) for d in exc.diagnostics]
        return [Diagnostic(exc.code, "error", line, file=file) for line in exc.lines()]
    return [Diagnostic("failure", "error", f"internal error: {type(exc).__name__}: {exc}", file=file)]
