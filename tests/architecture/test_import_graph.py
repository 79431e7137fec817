"""The package's import graph has no cycles, type-only and function-level imports included,
and no function is longer than 60 lines of code without a reason written beside it."""

from __future__ import annotations

import ast
import functools
from collections.abc import Iterator
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = "armrecruit"
MAX_FUNCTION_LINES = 60
#: A comment on the ``def`` line (or the line above) that says why a function is longer.
LONG_REASON = "# long:"


def _modules() -> dict[str, Path]:
    root = SRC / PACKAGE
    modules = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path
    return modules


@functools.cache
def _parsed() -> dict[str, tuple[Path, list[str], ast.Module]]:
    """Module -> (path, source lines, syntax tree): every module parsed once per process
    (parsing and walking the whole package took seconds, and four tests read it)."""
    parsed = {}
    for name, path in _modules().items():
        source = path.read_text(encoding="utf-8").splitlines()
        parsed[name] = (path, source, ast.parse("\n".join(source)))
    return parsed


def _imported(node: ast.AST, module: str, is_package: bool, known: set[str]) -> Iterator[str]:
    """The package's modules that one import statement names."""
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name.split(".")[0] == PACKAGE:
                yield alias.name
        return
    if not isinstance(node, ast.ImportFrom):
        return
    if node.level:  # relative import
        base = module.split(".") if is_package else module.split(".")[:-1]
        base = base[: len(base) - node.level + 1]
        target = ".".join([*base, node.module] if node.module else base)
    else:
        target = node.module or ""
    if target.split(".")[0] != PACKAGE:
        return
    for alias in node.names:
        child = f"{target}.{alias.name}"
        yield child if child in known else target


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports anywhere (module level, functions,
    ``if TYPE_CHECKING`` blocks), excluding itself."""
    parsed = _parsed()
    known = set(parsed)
    graph: dict[str, set[str]] = {}
    for name, (path, _, tree) in parsed.items():
        is_package = path.name == "__init__.py"
        edges = {
            target
            for node in ast.walk(tree)
            for target in _imported(node, name, is_package, known)
            if target in known and target != name
        }
        graph[name] = edges
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one module (the cycles)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0

    def visit(node: str) -> None:
        nonlocal counter
        index[node] = low[node] = counter
        counter += 1
        stack.append(node)
        on_stack.add(node)
        for nxt in graph.get(node, ()):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                item = stack.pop()
                on_stack.discard(item)
                component.append(item)
                if item == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_graph_is_read_from_every_module() -> None:
    graph = import_graph()
    assert "armrecruit.pipeline" in graph
    assert "armrecruit.solve" in graph["armrecruit.pipeline"]
    # a function-level import counts: the CLI imports the export layer inside functions
    assert "armrecruit.export" in graph["armrecruit.cli"]


def test_the_cycle_finder_finds_a_planted_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert strongly_connected(graph) == [["a", "b", "c"]]


def test_no_import_cycles() -> None:
    cycles = strongly_connected(import_graph())
    assert cycles == [], f"import cycles: {cycles}"


def test_the_numerical_core_never_imports_the_outer_layers() -> None:
    core = ("io", "kinematics", "model", "dynamics", "muscles", "optimization")
    outer = ("analysis", "report", "cli", "opensim_tools", "export", "study", "pipeline")
    graph = import_graph()
    bad = [
        (name, target)
        for name, targets in graph.items()
        if name.split(".")[1:2] and name.split(".")[1] in core
        for target in targets
        if target.split(".")[1:2] and target.split(".")[1] in outer
    ]
    assert bad == []


def _code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef, source: list[str]) -> int:
    """Lines of code of a function: its span less its docstring, blank and comment lines."""
    body = node.body
    start = node.lineno
    skip: set[int] = set()
    first = body[0] if body else None
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        skip = set(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    end = node.end_lineno or start
    return sum(
        1
        for number in range(start, end + 1)
        if number not in skip
        and source[number - 1].strip()
        and not source[number - 1].strip().startswith("#")
    )


def _long_functions() -> list[str]:
    long = []
    for name, (_, source, tree) in _parsed().items():
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            nested = [
                inner
                for inner in ast.walk(node)
                if inner is not node and isinstance(inner, ast.FunctionDef | ast.AsyncFunctionDef)
            ]
            lines = _code_lines(node, source) - sum(_code_lines(n, source) for n in nested)
            first = node.decorator_list[0].lineno if node.decorator_list else node.lineno
            context = " ".join(source[max(first - 2, 0) : node.lineno])
            if lines > MAX_FUNCTION_LINES and LONG_REASON not in context:
                long.append(f"{name}:{node.name} ({lines} lines)")
    return long


def test_no_function_is_over_60_lines_without_a_reason() -> None:
    assert _long_functions() == []


@pytest.mark.parametrize("lines", [61, 200])
def test_the_length_check_counts_code_lines(lines: int, tmp_path: Path) -> None:
    body = "\n".join(f"    x{i} = {i}" for i in range(lines))
    source = f'def f():\n    """Doc\n\n    more doc\n    """\n{body}\n'.splitlines()
    (node,) = ast.parse("\n".join(source)).body
    assert isinstance(node, ast.FunctionDef)
    assert _code_lines(node, source) == lines + 1  # the def line counts
