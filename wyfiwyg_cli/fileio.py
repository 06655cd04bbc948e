"""Atomic output: a temporary file beside the target, then a rename, so a failed run never leaves
a half-written file or replaces a good one with a bad one."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

from wyfiwyg_cli.errors import OutputError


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


def write_atomic(path: str | os.PathLike, data: bytes | str) -> Path:
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = _temp_beside(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        _publish(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from exc
        raise
    return path


@contextlib.contextmanager
def growing_file(path: str | os.PathLike):
    """A binary file written as things happen (a flight's telemetry), under a temporary name beside
    `path` and renamed onto it when the block ends, however it ends: no reader sees it half-written in
    its place, and an aborted flight keeps its record."""
    path = Path(path)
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


def read_input(path: str | os.PathLike, what: str, limit: int | None = None) -> bytes:
    """An input file's bytes (the first `limit` of them), or an InputError saying why not."""
    from wyfiwyg_cli.errors import InputError

    try:
        with open(path, "rb") as fh:
            return fh.read() if limit is None else fh.read(limit)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected {what}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None


def file_stem(path: str | os.PathLike) -> str:
    """A shot's or plan's name for the files made from it: `reveal` for reveal.yaml and reveal.plan.json."""
    name = Path(path).name
    for ending in (".plan.json", ".json", ".yaml", ".yml"):
        if name.endswith(ending) and len(name) > len(ending):
            return name[: -len(ending)]
    return Path(path).stem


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
