"""Safe YAML loading that remembers where every key and value stood in the file.

PyYAML's SafeLoader composes a node tree with marks, then builds plain Python values from it; we keep
both: the values for the program and a map from key path to (line, column) for messages. Tags that
would build Python objects are refused by the safe constructor and reported like any other problem.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import yaml

from wyfiwyg_cli.base.diagnostics import Diagnostic
from wyfiwyg_cli.base.errors import InputError

Path = tuple  # of str keys and int indices


@dataclass
class Marks:
    """Where things are in one source file: `where(path)` gives 'FILE:LINE:COL'."""

    file: str
    values: dict = field(default_factory=dict)  # path -> (line, col) of the value, 1-based
    keys: dict = field(default_factory=dict)  # path -> (line, col) of the mapping key
    duplicates: list = field(default_factory=list)  # (path, first line, (line, col) of the repeat)
    oversized: list = field(default_factory=list)  # (path, characters) of integers too long to read

    def where(self, path: Path, key: bool = False) -> str:
        line, col = self.position(path, key)
        return f"{self.file}:{line}:{col}"

    def position(self, path: Path, key: bool = False) -> tuple[int, int]:
        """(line, column) of the path's key or value, else of the nearest enclosing one that has a mark."""
        table = self.keys if key else self.values
        p = tuple(path)
        while p:
            if p in table:
                return table[p]
            if p in self.values:
                return self.values[p]
            p = p[:-1]
        return self.values.get((), (1, 1))


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's floats: 1e3 is a number (YAML 1.1 wants 1.0e+3), as
    ruamel.yaml, which writes re-timed shots, and every other current YAML reader agree."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


_INT_TAG = "tag:yaml.org,2002:int"
_MAX_INT_CHARS = 100


def file_error(file: str, line: int, col: int, code: str, message: str) -> InputError:
    """A problem with the file as a whole, or with its YAML, at one place: FILE:LINE:COL: what."""
    return InputError(f"{file}:{line}:{col}: {message}",
                      diagnostics=[Diagnostic(code, "error", message, file, line, col)])


def load_yaml(text: str, file: str) -> tuple[object, Marks]:
    """Parse one YAML document safely; raise InputError naming file, line and column."""
    marks = Marks(file=file)
    try:
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                raise file_error(file, 1, 1, "empty-file", "the file is empty: expected a shot mapping")
            _walk(node, (), marks, file, set())
            data = loader.construct_document(node)
        finally:
            loader.dispose()
    except RecursionError:
        raise file_error(file, 1, 1, "yaml-syntax", "invalid YAML: nested too deeply to read (a shot needs a few "
                         "levels)") from None
    except yaml.reader.ReaderError as exc:
        # A character YAML forbids: PyYAML gives only an offset into the text.
        pos = max(0, min(exc.position, len(text)))
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise file_error(file, line, col, "yaml-syntax", f"invalid YAML: {exc.reason} character {exc.character!r} "
                         "(YAML allows only printable characters)") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = exc.problem or exc.context or "invalid YAML"
        if isinstance(exc, yaml.constructor.ConstructorError):
            what = f"{what} (YAML tags that build objects are not allowed)"
        raise file_error(file, line, col, "yaml-syntax", f"invalid YAML: {what}") from None
    except yaml.YAMLError as exc:
        raise file_error(file, 1, 1, "yaml-syntax", f"invalid YAML: {exc}") from None
    return data, marks


def _walk(node, path: Path, marks: Marks, file: str, seen_nodes: set) -> None:
    marks.values[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    # An alias is the node it names: marking it again under every path that refers to it would take
    # exponential time for nested aliases ("billion laughs"); messages inside it use the alias's mark.
    if id(node) in seen_nodes:
        return
    seen_nodes.add(id(node))
    if isinstance(node, yaml.MappingNode):
        seen: dict = {}
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node.value)
            if key in seen:
                # Reported by the validator, which knows the keyframes' names for the key path.
                marks.duplicates.append((path + (key,), seen[key],
                                         (key_node.start_mark.line + 1, key_node.start_mark.column + 1)))
            seen[key] = key_node.start_mark.line + 1
            marks.keys[path + (key,)] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            _walk(value_node, path + (key,), marks, file, seen_nodes)
    elif isinstance(node, yaml.SequenceNode):
        for i, child in enumerate(node.value):
            _walk(child, path + (i,), marks, file, seen_nodes)
    elif node.tag == _INT_TAG and len(node.value) > _MAX_INT_CHARS:
        # Python refuses to convert an integer of thousands of digits, and no shot needs one of a hundred:
        # read as 0, reported by the validator like a duplicate key.
        marks.oversized.append((path, len(node.value)))
        node.value = "0"

