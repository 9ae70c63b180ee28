"""Rules of the code base that a reader relies on (checked from the source)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "vrr"


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_only_vrr_render_imports_mitsuba_and_drjit():
    offenders = [
        str(path.relative_to(PACKAGE))
        for path in PACKAGE.rglob("*.py")
        if "render" not in path.relative_to(PACKAGE).parts
        and imported_modules(path) & {"mitsuba", "drjit"}
    ]
    assert offenders == []


def test_packages_declare_all():
    for init in PACKAGE.rglob("__init__.py"):
        tree = ast.parse(init.read_text(encoding="utf-8"))
        exports = [n for n in tree.body if isinstance(n, ast.Assign)
                   and any(getattr(t, "id", None) == "__all__" for t in n.targets)]
        has_public = any(isinstance(n, (ast.ImportFrom, ast.FunctionDef, ast.ClassDef)) for n in tree.body)
        assert exports or not has_public, f"{init.relative_to(PACKAGE)} re-exports without __all__"
