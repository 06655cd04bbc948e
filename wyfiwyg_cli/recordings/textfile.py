"""Reading recordings: text decoding with a clear message, CSV tables of numbers by column name, and
the libraries' printed complaints turned into notes."""

from __future__ import annotations

import contextlib
import csv
import io
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.errors import InputError


def read_text(path: str) -> str:
    from wyfiwyg_cli.base.textread import decode_utf8

    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return decode_utf8(data, path)


def read_table(
    path: str,
    text: str,
    required: tuple[str, ...],
    optional: tuple[str, ...] = (),
    aliases: dict[str, str] | None = None,
) -> tuple[dict[str, np.ndarray], list[str]]:
    """Numeric columns of a CSV table with a header line (names compared case-insensitively, spaces
    stripped), and the `#` comment lines before it. Empty cells are NaN; anything else that is not a
    number is an input error naming the line and column."""
    aliases = aliases or {}
    comments: list[str] = []
    lines = text.splitlines()
    start = 0
    while start < len(lines) and (
        not lines[start].strip()
        or lines[start].lstrip().startswith("#")
        or lines[start].strip().lower().startswith("sep=")
    ):
        if lines[start].lstrip().startswith("#"):
            comments.append(lines[start].lstrip()[1:].strip())
        start += 1
    rows = _rows(path, lines, start)
    if not rows:
        raise InputError(f"{path}: expected a header line ({','.join(required)}), found no table")
    header = [aliases.get(h.strip().lower(), h.strip().lower()) for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(
            f"{path}:{start + 1}:1: header: expected the columns {', '.join(required)}, "
            f"missing {', '.join(missing)} (found {', '.join(header) or 'nothing'})"
        )
    wanted = [c for c in required + optional if c in header]
    index = {c: header.index(c) for c in wanted}
    out = {c: np.full(len(rows) - 1, np.nan) for c in wanted}
    for r, row in enumerate(rows[1:]):
        if not any(cell.strip() for cell in row):
            continue
        for c, i in index.items():
            cell = row[i].strip() if i < len(row) else ""
            if not cell:
                continue
            try:
                out[c][r] = float(cell)
            except ValueError:
                raise InputError(
                    f"{path}:{start + r + 2}:{i + 1}: {c}: expected a number, found {cell!r}"
                ) from None
    blank = np.array([not any(cell.strip() for cell in row) for row in rows[1:]], bool)
    return {c: v[~blank] for c, v in out.items()}, comments


def _rows(path: str, lines: list[str], start: int) -> list[list[str]]:
    """The CSV rows of `lines[start:]`, one per line: an unbalanced double quote would make the csv
    module read the rest of the file as one cell."""
    reader = csv.reader(lines[start:])
    rows: list[list[str]] = []
    done = 0  # lines consumed so far
    problem = "a double quote that is never closed on its line"
    try:
        for row in reader:
            if reader.line_num > done + 1:
                break
            rows.append(row)
            done = reader.line_num
        else:
            return rows
    except csv.Error as exc:  # a cell over the csv module's size limit: the same unclosed quote
        if '"' not in lines[start + done]:
            problem = str(exc)
    col = max(0, lines[start + done].find('"')) + 1
    raise InputError(f"{path}:{start + done + 1}:{col}: expected a table of numbers, found {problem}")


@contextlib.contextmanager
def library_chatter(notes: list[str], what: str):
    """pymavlink and pyulog print what they skip, a line per damaged byte, to stdout (where our results
    go) and stderr, from Python and from pymavlink's compiled indexer (straight to the file
    descriptors): keep it off both and report it as one note."""
    buf = io.StringIO()
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = []
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
            except OSError:  # no such descriptor (embedded use): nothing to capture there
                continue
        try:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, _ in saved:
                os.dup2(sink.fileno(), fd)
            with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
                yield
        finally:
            for fd, copy in saved:
                os.dup2(copy, fd)
                os.close(copy)
        sink.seek(0)
        raw = sink.read().decode("utf-8", errors="replace")
    lines = [ln.strip() for ln in (buf.getvalue() + raw).splitlines() if ln.strip()]
    if lines:
        notes.append(f"the {what} reader skipped damaged data ({len(lines)} messages, first: {lines[0]!r})")
