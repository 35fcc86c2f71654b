"""grasptool.geometry is the lowest layer: its modules import numpy and the libraries they name,
and from grasptool only each other (every import, at the top or inside a function)."""

from __future__ import annotations

import ast
from pathlib import Path

GEOMETRY = Path(__file__).resolve().parent.parent / "grasptool" / "geometry"


def _grasptool_imports(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.append(node.module)
    return [n for n in names if n == "grasptool" or n.startswith("grasptool.")]


def test_geometry_imports_nothing_above_it():
    modules = sorted(GEOMETRY.glob("*.py"))
    assert len(modules) > 2  # the package is there
    upward = {p.name: [n for n in _grasptool_imports(p) if not n.startswith("grasptool.geometry")]
              for p in modules}
    assert not any(upward.values()), {k: v for k, v in upward.items() if v}
