"""Check that the built API reference documents every public name (run by ``make docs``).

Every name in the ``__all__`` of ``vrr`` and of each package documented in ``docs/api/`` must be
an object of the built site's inventory (``objects.inv``): a name left out of the reference, or a
package whose page lost its directive, fails the build.

Usage: ``python docs/check_api.py docs/_build/html``.
"""

from __future__ import annotations

import importlib
import inspect
import posixpath
import sys
from pathlib import Path

from sphinx.util.inventory import InventoryFile

#: the packages with a page of their own in docs/api/ (vrr's own names are documented there)
PACKAGES = ("optics", "optics.zernike", "pointspread", "layered", "render", "shack_hartmann",
            "io", "sweeps", "memory", "threads", "quality")


def missing_names(inventory: dict[str, dict]) -> list[str]:
    """Public names that no inventory entry documents."""
    documented = {name for entries in inventory.values() for name in entries}
    missing = []
    for package in PACKAGES:
        module = importlib.import_module(f"vrr.{package}")
        missing += [f"vrr.{package}.{name}" for name in module.__all__
                    if f"vrr.{package}.{name}" not in documented]
    vrr = importlib.import_module("vrr")
    for name in vrr.__all__:
        if name == "__version__":
            continue
        value = getattr(vrr, name)
        if inspect.ismodule(value):
            found = value.__name__ in documented
        else:  # documented under the package that re-exports it
            found = any(f"vrr.{package}.{name}" in documented for package in PACKAGES)
        if not found:
            missing.append(f"vrr.{name}")
    return missing


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python docs/check_api.py BUILD_DIR", file=sys.stderr)
        return 2
    path = Path(argv[0]) / "objects.inv"
    with open(path, "rb") as stream:
        inventory = InventoryFile.load(stream, "", posixpath.join)
    missing = missing_names(inventory)
    if missing:
        print(f"docs: {len(missing)} public name(s) missing from the API reference: "
              + ", ".join(missing), file=sys.stderr)
        return 1
    print(f"docs: every public name of vrr and its {len(PACKAGES)} packages is documented")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
