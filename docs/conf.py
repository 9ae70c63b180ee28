"""Sphinx configuration of vrr's documentation (``make docs``).

The site is built offline with warnings as errors: no intersphinx, nothing fetched. Pages are
MyST markdown (``myst_parser``); the API reference comes from the numpydoc docstrings
(``napoleon``) through ``autodoc``/``autosummary``.
"""

from __future__ import annotations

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
