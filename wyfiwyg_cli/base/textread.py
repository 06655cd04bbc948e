"""Text and JSON from files, with every way they can be unreadable reported as an InputError at its
line and column: bytes that are not UTF-8, JSON syntax, nesting too deep to read, integers too long to
convert."""

from __future__ import annotations

import json
import re
import sys

from wyfiwyg_cli.base.errors import InputError

# Python refuses to convert integers of more digits than this from text (a guard against slow parsing).
_LONG_DIGITS = re.compile(rf"\d{{{sys.get_int_max_str_digits() + 1},}}")


def line_col(text: str | bytes, offset: int) -> tuple[int, int]:
    """1-based line and column of `offset` in `text` (a column counts bytes in bytes)."""
    newline = b"\n" if isinstance(text, bytes) else "\n"
    offset = max(0, min(offset, len(text)))
    line = text.count(newline, 0, offset) + 1
    return line, offset - (text.rfind(newline, 0, offset) + 1) + 1


def decode_utf8(data: bytes, file: str) -> str:
    """UTF-8 text (a byte order mark dropped); a bad byte is reported where it is."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line, col = line_col(data, exc.start)
        raise InputError(f"{file}:{line}:{col}: expected UTF-8 text, found the byte 0x{data[exc.start]:02x} "
                         f"({exc.reason})") from None


def load_json(text: str, file: str, hint: str = "") -> object:
    """Parse JSON; a syntax error, a nesting a reader cannot follow or an integer too long to convert is
    an InputError at its position. `hint` follows a syntax error's message."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{file}:{exc.lineno}:{exc.colno}: invalid JSON ({exc.msg}{hint})") from None
    except RecursionError:
        raise InputError(f"{file}:1:1: invalid JSON: nested too deeply to read") from None
    except ValueError:  # Python's limit on the digits of an integer it converts from text
        match = _LONG_DIGITS.search(text)
        line, col = line_col(text, match.start()) if match else (1, 1)
        raise InputError(f"{file}:{line}:{col}: expected a number of usual size, found an integer of "
                         f"{len(match.group()) if match else 'thousands of'} digits") from None
