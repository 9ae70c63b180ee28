"""Sphinx configuration of vrr's documentation (``make docs``).

The site is built offline with warnings as errors: no intersphinx, nothing fetched. Pages are
MyST markdown (``myst_parser``); the API reference comes from the numpydoc docstrings
(``napoleon``) through ``autodoc``/``autosummary``.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # document this checkout's vrr, not an installed one

import vrr  # noqa: E402  (after the path above)

project = "vrr"
author = "the vrr developers"
release = vrr.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]

# MyST: ::: fences, definition lists, headings as link targets
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# numpydoc-style docstrings, read by napoleon
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
# a dataclass's Attributes section as fields, not a second description of each attribute
napoleon_use_ivar = True

autodoc_default_options = {"members": True, "undoc-members": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autosummary_generate = False  # the API pages are written by hand, one directive per module

# bare words in numpydoc type fields ("path", "array") are cross-referenced by Sphinx; where
# two classes have an attribute of that name the reference is ambiguous, which is no defect
suppress_warnings = ["ref.python"]

html_theme = "alabaster"
html_title = f"vrr {release}"
html_static_path: list[str] = []


# --------------------------------------------------------------------------- re-exported data
# autodoc documents a package's classes and functions from its __all__, but not the constants it
# re-exports from its modules (it only sees data assigned in the module itself). Each API page
# (``api/NAME.md``, whose ``automodule`` names the module) therefore gets an ``autodata`` line
# for every such constant when it is read, so a constant added to a package's __all__ is
# documented without editing the page.


def _assigned_names(module) -> set[str]:
    """Names assigned at the top level of a module's own source."""
    tree = ast.parse(Path(inspect.getfile(module)).read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
        names |= {t.id for t in targets if isinstance(t, ast.Name)}
    return names


def reexported_data(module_name: str) -> list[str]:
    """The data names in a module's ``__all__`` that it imports rather than assigns."""
    module = importlib.import_module(module_name)
    own = _assigned_names(module)
    return [name for name in getattr(module, "__all__", ())
            if name not in own and not (inspect.isclass(value := getattr(module, name))
                                        or inspect.isroutine(value) or inspect.ismodule(value))]


def _add_reexported_data(app, docname: str, source: list[str]) -> None:
    found = re.search(r"^\.\. automodule:: (vrr\S*)$", source[0], re.M)
    if not docname.startswith("api/") or found is None:
        return
    module_name = found.group(1)
    names = reexported_data(module_name)
    if names:
        lines = "\n".join(f".. autodata:: {module_name}.{name}" for name in names)
        source[0] += f"\n## Constants\n\n```{{eval-rst}}\n{lines}\n```\n"


def setup(app) -> None:
    app.connect("source-read", _add_reexported_data)
