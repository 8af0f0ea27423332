"""The code's shape, read from its source: small functions, a thin command line."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pushlog"
MAX_FUNCTION_LINES = 60
MAX_CLI_MODULE_LINES = 300


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _compiled(node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Return whether a function is a numba kernel (``@njit``, ``@jit``, ``@njit(...)``)."""
    for d in node.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


def long_functions(source: str, limit: int = MAX_FUNCTION_LINES) -> list[tuple[str, int]]:
    """Return (name, lines) of each function over ``limit`` lines, ``def`` to its last line
    (signature and docstring included), numba kernels left out."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and not _compiled(node):
            lines = (node.end_lineno or node.lineno) - node.lineno + 1
            if lines > limit:
                out.append((node.name, lines))
    return out


def test_the_measure_counts_signature_docstring_and_body_but_not_kernels() -> None:
    body = "\n".join(f"    x{k} = {k}" for k in range(57))
    at_limit = f'def f(\n    a: int,\n) -> None:\n    """Doc."""\n{body}\n'  # 61 lines
    assert long_functions(at_limit) == [("f", 61)]
    assert long_functions(at_limit.replace("    x0 = 0\n", "")) == []  # 60 lines
    kernel = "@njit(cache=True)\n" + at_limit
    assert long_functions(kernel) == []
    assert long_functions("@numba.njit\n" + at_limit) == []


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_function_outside_numba_is_over_60_lines(path: Path) -> None:
    assert long_functions(path.read_text()) == [], f"split these in {path}"


def test_each_command_line_module_is_small() -> None:
    sizes = {p.name: len(p.read_text().splitlines()) for p in (PACKAGE / "cli").glob("*.py")}
    assert len(sizes) >= 10
    assert {n: k for n, k in sizes.items() if k > MAX_CLI_MODULE_LINES} == {}


def test_no_command_loads_or_saves_a_store_itself() -> None:
    """The commands call ``pushlog.api``; the stores' readers and writers are its business."""
    found = []
    for path in sorted((PACKAGE / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "pushlog.io.store"
            ):
                found += [
                    f"{path.name}: {node.module}.{alias.name}"
                    for alias in node.names
                    if alias.name.startswith(("load", "save", "read", "write", "open"))
                ]
    assert found == []
