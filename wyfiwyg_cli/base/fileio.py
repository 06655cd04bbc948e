"""Atomic output: a temporary file beside the target, then a rename, so a failed run never leaves
a half-written file or replaces a good one with a bad one. `-` is stdout; a symlink is written
through (its target replaced, the link kept); a directory, device or FIFO is refused up front.
Inputs are read only from regular files (or stdin), within a size cap."""

from __future__ import annotations

import contextlib
import json
import os
import stat
import sys
import tempfile
from pathlib import Path

from wyfiwyg_cli.base.errors import InputError, OutputError

STDOUT = "-"
# What a file name ends with, so that `--out-dir reveal.png` is taken for the mistake it is.
FILE_SUFFIXES = (".json", ".yaml", ".yml", ".png", ".svg", ".pdf", ".mp4", ".gif", ".kml", ".kmz", ".csv",
                 ".plan", ".waypoints", ".geojson", ".tlog", ".txt")


def output_target(path: str | os.PathLike) -> Path:
    """The file a write to `path` replaces: through symlinks to their target, so that the link is kept.
    A directory, device or FIFO is exit 2 (the kernel's stat says what /dev/stdout really is)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        mode = None  # nothing there yet (or a dangling link: its target is made)
    if mode is not None and stat.S_ISDIR(mode):
        raise InputError(f"{path}: is a directory, expected a file name")
    if mode is not None and not stat.S_ISREG(mode):
        raise InputError(f"{path}: not a regular file (a device, FIFO or socket): give a file name, or - "
                         "for stdout")
    target = Path(os.path.realpath(path))
    if mode is None and os.path.islink(path) and not target.parent.is_dir():
        # A folder the user named is made; one that a dangling link points into is not theirs to make.
        raise InputError(f"{path}: a symlink to {os.readlink(path)}, whose folder {target.parent} does not "
                         "exist: make the folder, or give -o another name")
    return target


def check_outputs(outputs: list[tuple[str, str]], inputs=(), hint: str = "choose different names") -> None:
    """Before any work: every output (what, path) can be written, no two land on one file, and none on
    an input (exit 2)."""
    sources = {os.path.realpath(p): str(p) for p in inputs if str(p) != STDOUT}
    seen: dict[str, str] = {}
    for what, p in outputs:
        key = STDOUT if str(p) == STDOUT else str(output_target(p))
        if key in seen:
            raise InputError(f"{seen[key]} and {what} would both be written to "
                             f"{'stdout' if key == STDOUT else p}: {hint}")
        if key in sources:
            raise InputError(f"{what}: {p} would overwrite the input {sources[key]}; choose another name")
        seen[key] = what


def check_out_dir(path: str | os.PathLike) -> None:
    """--out-dir names a folder (made if missing), never a file (`--out-dir foo.png` is a slip)."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError(f"--out-dir {path}: exists and is not a folder")
    if not os.path.isdir(path) and Path(path).suffix.lower() in FILE_SUFFIXES:
        raise InputError(f"--out-dir {path}: looks like a file name, not a folder (-o names one file)")


def _temp_beside(path: Path) -> tuple[int, str]:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from exc


def _publish(tmp: str, path: Path) -> None:
    """Rename the finished temporary file onto `path`. mkstemp creates 0600; give the file the
    permissions an ordinary write would (umask applied)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def silence_stdout() -> None:
    """Point stdout's descriptor at /dev/null, so that nothing written or flushed later (Python's own
    flush at exit) fails again once a failure has been reported."""
    fd = sys.stdout.fileno()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def stdout_failure(exc: OSError) -> OutputError:
    """What a failed write to stdout is reported as (exit 1, one line), stdout silenced after it."""
    import errno

    with contextlib.suppress(AttributeError, OSError, ValueError):
        silence_stdout()
    why = "it is closed" if exc.errno == errno.EBADF else exc.strerror or exc
    return OutputError(f"cannot write to stdout: {why}")


def to_stdout(write) -> None:
    """Run `write()`, which writes to stdout. A stdout that is closed (`>&-`) or cannot take it
    (`> /dev/full`) is an OutputError (exit 1, one line); a pipe whose reader has gone stays a
    BrokenPipeError (the quiet exit 141)."""
    if sys.stdout is None:
        raise OutputError("cannot write to stdout: it is closed")
    try:
        write()
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise stdout_failure(exc) from exc


def _write_stdout(payload: bytes) -> None:
    sys.stdout.flush()
    sys.stdout.buffer.write(payload)
    sys.stdout.buffer.flush()


def write_atomic(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write `data` to `path` (or stdout for `-`); returns `path` as given, for the message saying so."""
    return write_all_atomic([(path, data)])[0]


def write_all_atomic(files: list[tuple[str | os.PathLike, bytes | str]]) -> list[Path]:
    """Write each (path, data), or none of them (a re-timed shot and its plan): every file goes to a
    temporary file beside its target first, what goes to stdout (`-`) once they all are, then all are
    renamed into place with Ctrl-C and SIGTERM held back for the moment that takes. Of several, each
    target's old file is kept aside until all are in place, and put back if a rename fails. Returns the
    paths as given."""
    from wyfiwyg_cli.base.interrupt import held

    staged: list[tuple[str | os.PathLike, Path | None, bytes | str]] = []  # (path, target, temp or payload)
    try:
        for path, data in files:
            payload = data.encode("utf-8") if isinstance(data, str) else data
            if str(path) == STDOUT:
                staged.append((path, None, payload))
            else:
                target = output_target(path)
                staged.append((path, target, _staged(path, target, payload)))
        for _, target, payload in staged:
            if target is None:
                to_stdout(lambda payload=payload: _write_stdout(payload))
        with held():
            _publish_all([(path, target, tmp) for path, target, tmp in staged if target is not None])
    except BaseException:
        for _, target, tmp in staged:
            if target is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
        raise
    return [Path(path) for path, _ in files]


def _staged(path, target: Path, payload: bytes) -> str:
    """`payload` written and synced to a temporary file beside `target`: its name."""
    fd, tmp = _temp_beside(target)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from exc
        raise
    return tmp


def _publish_all(staged: list[tuple[str | os.PathLike, Path, str]]) -> None:
    """Rename each temporary file onto its target; of several, a failure puts the old files back."""
    kept: list[tuple[Path, str | None, bool]] = []  # (target, its old file kept aside, whether it existed)
    path = None
    try:
        for entry in staged:
            path, target, tmp = entry
            existed, backup = target.exists(), None
            if existed and len(staged) > 1:
                with contextlib.suppress(OSError):  # no hard links here: that file cannot be put back
                    os.link(target, tmp + ".old")
                    backup = tmp + ".old"
            kept.append((target, backup, existed))
            _publish(tmp, target)
    except OSError as exc:
        if len(staged) > 1:
            for target, backup, existed in reversed(kept):
                with contextlib.suppress(OSError):
                    if backup is not None:
                        os.replace(backup, target)
                    elif not existed:
                        os.unlink(target)
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from exc
    finally:
        for _, backup, _ in kept:
            if backup is not None:
                with contextlib.suppress(OSError):
                    os.unlink(backup)


@contextlib.contextmanager
def growing_file(path: str | os.PathLike):
    """A binary file written as things happen (a flight's telemetry), under a temporary name beside
    `path` and renamed onto it when the block ends, however it ends: no reader sees it half-written in
    its place, and an aborted flight keeps its record."""
    path = output_target(path)
    fd, tmp = _temp_beside(path)
    fh = os.fdopen(fd, "wb")
    try:
        yield fh
    finally:
        try:
            fh.close()
            _publish(tmp, path)
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from exc


STDIN = "-"
MAX_INPUT_BYTES = 4 << 20  # a shot file: 10,000 keyframes take about 1 MB
MAX_PLAN_BYTES = 64 << 20  # a plan file: about 300 bytes a stage, so some 200,000 stages


def check_input(path: str | os.PathLike, what: str) -> None:
    """Exit 2 unless `path` is a regular file, known from stat alone: a FIFO without a writer would
    block the open for ever, and /dev/zero never ends."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if stat.S_ISDIR(mode):
        raise InputError(f"{path}: is a directory, expected {what}")
    if not stat.S_ISREG(mode):
        raise InputError(f"{path}: not a regular file (a device, FIFO or socket), expected {what}")


_STDIN: list = []  # (the stream, what it held): read once, as a plan file is sniffed and then read


def _stdin() -> bytes:
    if not _STDIN or _STDIN[0] is not sys.stdin:
        _STDIN[:] = [sys.stdin, sys.stdin.buffer.read(MAX_PLAN_BYTES + 1)]
    return _STDIN[1]


def read_input(path: str | os.PathLike, what: str, limit: int | None = None, cap: int = MAX_INPUT_BYTES) -> bytes:
    """An input file's bytes (the first `limit` of them), or an InputError saying why not; `-` is stdin.
    A whole file larger than `cap` bytes is exit 2, found without reading more than that."""
    size = limit if limit is not None else cap + 1
    if str(path) == STDIN:
        data = _stdin()[:size]
    else:
        check_input(path, what)
        try:
            # Non-blocking: a FIFO put in the file's place since the stat still cannot hang the open.
            fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
            with os.fdopen(fd, "rb") as fh:
                if not stat.S_ISREG(os.fstat(fd).st_mode):
                    raise InputError(f"{path}: not a regular file, expected {what}")
                os.set_blocking(fd, True)
                data = fh.read(size)
        except OSError as exc:
            raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if limit is None and len(data) > cap:
        raise InputError(f"{path}: larger than {cap >> 20} MiB, too large for {what}")
    return data


def file_stem(path: str | os.PathLike) -> str:
    """A shot's or plan's name for the files made from it: `reveal` for reveal.yaml and reveal.plan.json."""
    name = Path(path).name
    for ending in (".plan.json", ".json", ".yaml", ".yml"):
        if name.endswith(ending) and len(name) > len(ending):
            return name[: -len(ending)]
    return Path(path).stem


def output_path(folder: str | os.PathLike, stem: str, ending: str) -> Path:
    """The one naming rule for what is made from a shot or plan: its stem (`file_stem`) then the ending,
    appended, never replacing a suffix (`a.retimed` + `.mp4` is `a.retimed.mp4`, not `a.mp4`)."""
    return Path(folder) / f"{stem}{ending}"


def dumps_strict_json(obj, indent: int | None = None) -> str:
    """Strict JSON (no NaN/Infinity tokens): non-finite floats become null."""
    return json.dumps(_finite(obj), indent=indent, allow_nan=False)


def _finite(obj):
    import math

    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _finite(obj.tolist())
    return obj


def write_json_atomic(path: str | os.PathLike, obj, indent: int | None = None) -> Path:
    return write_atomic(path, dumps_strict_json(obj, indent=indent) + "\n")
