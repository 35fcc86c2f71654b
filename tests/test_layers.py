"""The layers of grasptool (docs/architecture.md): every import between two of its packages or
top-level modules goes down, never up or sideways, whether at a module's top or inside a function.

A new package or top-level module has to be given its layer here, which is the point: where it
sits is decided once, and then kept."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "grasptool"

# lowest first; a unit may import only units of lower layers
LAYERS = [
    ("errors", "__version__", "geometry"),
    ("config", "strict_model", "cloud", "memory", "isolation", "cache"),
    ("scene", "robots", "grasp_types"),
    ("io",),
    ("executor", "perception"),
    ("batch", "grasping", "planning", "corpus"),
    ("sim", "pictures"),
    ("commands",),
    ("reports", "cli"),
    ("__main__",),
]
RANK = {unit: rank for rank, units in enumerate(LAYERS) for unit in units}


def _module_name(path: Path) -> tuple[str, str]:
    """(dotted module name, the package its relative imports start from)."""
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
        return ".".join(parts), ".".join(parts)
    return ".".join(parts), ".".join(parts[:-1])


def _imported(path: Path, package: str | None = None) -> set[str]:
    """Every grasptool module or package `path` imports, as dotted names (`package`: where its
    relative imports start; by default the file's own package)."""
    package = package or _module_name(path)[1]
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            # `from grasptool import io, sim` imports the packages it names
            names |= {f"{module}.{a.name}" for a in node.names} if module == "grasptool" else {module}
    return {n for n in names if n.startswith("grasptool.")}


def _unit(dotted: str) -> str:
    return dotted.split(".")[1]


def _edges() -> list[tuple[str, str, str]]:
    edges = []
    for path in sorted(PACKAGE.rglob("*.py")):
        name, _ = _module_name(path)
        if name == "grasptool":
            continue
        for target in sorted(_imported(path)):
            if _unit(target) != _unit(name):
                edges.append((name, target, path.relative_to(PACKAGE.parent).as_posix()))
    return edges


def test_every_unit_has_a_layer():
    units = {p.stem if p.suffix == ".py" else p.name for p in PACKAGE.iterdir()
             if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").exists()}
    assert units - set(RANK) == set(), "give each new package or module its layer in LAYERS"


def test_no_import_goes_up_or_sideways():
    edges = _edges()
    assert len(edges) > 100  # the walk found the package's imports
    bad = [f"{where}: {name} imports {target}" for name, target, where in edges
           if RANK[_unit(target)] >= RANK[_unit(name)]]
    assert bad == []


def test_the_check_sees_an_upward_import(tmp_path):
    """Relative imports and `from grasptool import x` are resolved, so an upward import written
    any way is found (the test above can fail)."""
    assert "grasptool.grasp_types" in _imported(PACKAGE / "io" / "grasps.py")
    probe = tmp_path / "probe.py"
    probe.write_text("from grasptool import sim\nfrom ..commands import show\n\n\n"
                     "def f():\n    import grasptool.reports.pictures\n")
    found = _imported(probe, package="grasptool.io")
    assert found == {"grasptool.sim", "grasptool.commands", "grasptool.reports.pictures"}
    assert all(RANK[_unit(n)] > RANK["io"] for n in found)
