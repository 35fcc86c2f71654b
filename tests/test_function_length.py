"""No function in grasptool/ is longer than 80 lines of code (a longer one does several jobs:
split it into named steps). Its docstring does not count: documentation is never a reason to split.

ALLOWED held the files whose long functions were being split (cshape's and concavity's); it is
empty now and must stay so. Were an entry ever needed again, one that no longer holds a long
function fails the second test, so it goes as soon as its split lands."""

from __future__ import annotations

import ast
from fnmatch import fnmatch
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MAX_LINES = 80
# path patterns (relative to the repository) still allowed longer functions
ALLOWED: tuple[str, ...] = ()


def _long_functions() -> list[tuple[str, str, int, int]]:
    """(path, function, first line, length) of every function longer than MAX_LINES, counted
    from its `def` (decorators excluded) to its last line, less its docstring's lines."""
    found = []
    for path in sorted((ROOT / "grasptool").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        for node in ast.walk(ast.parse(path.read_text(), rel)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                body = node.body[0] if node.body else None
                if isinstance(body, ast.Expr) and isinstance(getattr(body, "value", None), ast.Constant) \
                        and isinstance(body.value.value, str):
                    length -= body.end_lineno - body.lineno + 1
                if length > MAX_LINES:
                    found.append((rel, node.name, node.lineno, length))
    return found


def test_no_function_is_longer_than_80_lines():
    too_long = [f for f in _long_functions() if not any(fnmatch(f[0], pat) for pat in ALLOWED)]
    assert not too_long, "\n".join(f"{p}:{line} {name} has {n} lines (> {MAX_LINES})"
                                   for p, name, line, n in too_long)


def test_every_allowed_entry_still_needs_its_place():
    stale = [pat for pat in ALLOWED if not any(fnmatch(f[0], pat) for f in _long_functions())]
    assert not stale, f"no function over {MAX_LINES} lines is left in {stale}: remove them from ALLOWED"
