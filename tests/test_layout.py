"""Rules of the code base that a reader relies on (checked from the source)."""

from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

import vrr

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "vrr"
TESTS = REPO / "tests"


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def subpackages() -> list[str]:
    return ["vrr"] + [
        info.name for info in pkgutil.walk_packages(vrr.__path__, "vrr.") if info.ispkg
    ]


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
        has_public = any(isinstance(n, (ast.ImportFrom, ast.FunctionDef, ast.ClassDef))
                         for n in tree.body)
        assert exports or not has_public, f"{init.relative_to(PACKAGE)} re-exports without __all__"


def test_no_name_is_both_a_module_and_a_function():
    """A package never exports a function or class under the name of one of its modules."""
    clashes = []
    for name in subpackages():
        package = importlib.import_module(name)
        modules = {info.name for info in pkgutil.iter_modules(package.__path__)}
        for public in getattr(package, "__all__", ()):
            value = getattr(package, public)
            if public in modules and not isinstance(value, type(vrr)):
                clashes.append(f"{name}.{public}")
    assert clashes == []
    assert callable(vrr.simulate) and not isinstance(vrr.simulate, type(vrr))


def test_every_package_module_is_importable_and_listed_in_its_package():
    """No module is dead weight: each imports, and its package's docstring names it."""
    unnamed = []
    for name in subpackages():
        package = importlib.import_module(name)
        for info in pkgutil.iter_modules(package.__path__):
            if info.name.startswith("_"):
                continue
            importlib.import_module(f"{name}.{info.name}")
            if name != "vrr" and info.name not in (package.__doc__ or ""):
                unnamed.append(f"{name}.{info.name}")
    assert unnamed == []


def test_data_is_found_through_the_package_not_the_repository():
    """No module looks for files relative to its own source position (``__file__`` parents)."""
    offenders = [
        str(path.relative_to(PACKAGE))
        for path in PACKAGE.rglob("*.py")
        if "parents[" in path.read_text(encoding="utf-8")
    ]
    assert offenders == []


def test_top_level_scenes_and_assets_are_links_into_the_package_data():
    """One copy of every data file: the design card's folders point into ``vrr/data``."""
    for link, target in (("scenes", "vrr/data/scenes"), ("assets/eyes", "vrr/data/eyes"),
                         ("assets/meshes", "vrr/data/meshes")):
        path = REPO / link
        assert path.is_symlink(), link
        assert path.resolve() == (REPO / target).resolve(), link
        assert any(path.iterdir()), link


def test_tests_mirror_the_package():
    """``tests/X/`` exists for a package ``vrr/X/``, and never for anything else."""
    folders = {p.name for p in TESTS.iterdir() if p.is_dir() and p.name != "__pycache__"}
    packages = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert folders <= packages, folders - packages


def test_no_test_skips_on_an_import():
    """An import error in vrr or a missing dependency must fail, not skip."""
    offenders = [
        str(path.relative_to(TESTS))
        for path in TESTS.rglob("*.py")
        if "importorskip" in path.read_text(encoding="utf-8") and path.name != "test_layout.py"
    ]
    assert offenders == []
