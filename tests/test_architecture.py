"""The package's folders are its architecture (docs/architecture.md): each subpackage sits on a layer
and imports only from its own layer's package or lower ones, and no module imports itself round a
circle. Every import counts, those inside functions too: a circle closed in a function is still one."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from tests.conftest import ROOT

PACKAGE = ROOT / "wyfiwyg_cli"

# Lowest first. Packages on one layer are independent of each other.
LAYERS = [
    {"base"},
    {"terrain"},
    {"shotfile"},
    {"optimiser"},
    {"mission"},
    {"preview", "export"},
    {"recordings"},
    {"mavlink"},
    {"watch"},
    {"commands", "cli", "__main__", "__init__", "shot", "planner", "timing"},
]
DEPRECATED = {"shot", "planner", "timing"}  # 0.2.0's paths, kept one release; nothing of ours imports them


def modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports(path: Path, known: dict[str, Path]) -> set[str]:
    """The package's modules that a file imports (a `from package import module` names the module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("wyfiwyg_cli.")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "wyfiwyg_cli":
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                found.add(sub if sub in known else node.module)
    return found


def top(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def layer(module: str) -> int:
    name = top(module)
    return next(i for i, group in enumerate(LAYERS) if name in group)


def graph() -> dict[str, set[str]]:
    known = modules()
    return {m: {i for i in imports(p, known) if i in known and i != m} for m, p in known.items()}


def test_every_package_has_a_layer_and_a_docstring():
    known = modules()
    tops = {top(m) for m in known}
    placed = set().union(*LAYERS)
    assert tops <= placed, f"not on a layer in tests/test_architecture.py: {sorted(tops - placed)}"
    for m, path in known.items():
        if path.name == "__init__.py":
            assert ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))), f"{m} says nothing of what it owns"


def test_no_import_runs_up_a_layer_or_across_one():
    upward = []
    for m, targets in graph().items():
        for t in targets:
            if top(t) in DEPRECATED and top(m) not in DEPRECATED:
                upward.append(f"{m} -> {t} (deprecated path)")
            elif layer(t) > layer(m) or (layer(t) == layer(m) and top(t) != top(m) and layer(m) < len(LAYERS) - 1):
                upward.append(f"{m} (layer {layer(m)}) -> {t} (layer {layer(t)})")
    assert not upward, "\n".join(sorted(upward))


def circles(g: dict[str, set[str]]) -> list[list[str]]:
    """The import graph's circles: its strongly connected components of more than one module (Tarjan)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return found


def test_no_import_circles():
    found = circles(graph())
    assert not found, "\n".join(" <-> ".join(c) for c in found)


def test_the_checks_see_an_upward_import_and_a_circle(tmp_path):
    """The test above must be able to fail: an import up a layer inside a function is seen."""
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from wyfiwyg_cli.mavlink.link import connect\n", encoding="utf-8")
    known = modules()
    assert imports(probe, known) == {"wyfiwyg_cli.mavlink.link"}
    assert layer("wyfiwyg_cli.mavlink.link") > layer("wyfiwyg_cli.shotfile.scene")
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_architecture_page_names_every_package():
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    packages = {top(m) for m in modules()} - {"__init__", "__main__"} - DEPRECATED
    missing = [p for p in sorted(packages) if not re.search(rf"`{re.escape(p)}(/|\.py)?`", text)]
    assert not missing, f"docs/architecture.md has no line for {missing}"
