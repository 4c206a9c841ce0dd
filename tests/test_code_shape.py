"""A house rule no linter checks: no function in `src/` is over 60 lines (docstring included)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
MAX_LINES = 60


def long_functions(root: Path) -> list[str]:
    """`path:line name (N lines)` for every function or method of `root` over MAX_LINES lines."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = (node.end_lineno or node.lineno) - node.lineno + 1
                if lines > MAX_LINES:
                    found.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({lines} lines)")
    return found


def test_no_function_in_src_is_over_60_lines():
    assert long_functions(SRC) == []


def test_the_check_finds_a_long_method_and_passes_a_short_one(tmp_path):
    body = "\n".join(f"        x{i} = {i}" for i in range(60))
    source = f"class A:\n    def long(self):\n{body}\n\n    def short(self):\n        pass\n"
    (tmp_path / "m.py").write_text(source)
    assert long_functions(tmp_path) == ["m.py:2 long (61 lines)"]
