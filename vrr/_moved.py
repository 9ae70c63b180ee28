"""Where the modules of vrr 0.1 went: importing an old path says where to look now.

vrr 0.2 laid the package out along the pipeline (docs/guide/development.md, "Layout"). Rather
than shims that keep every old module alive under a second name, an old import fails at once
with its new home::

    >>> import vrr.optics.psf
    Traceback (most recent call last):
    ...
    ModuleNotFoundError: vrr.optics.psf moved in vrr 0.2: use vrr.pointspread
"""

from __future__ import annotations

import importlib.abc
import sys

__all__ = ["MOVED", "install"]

#: vrr 0.1 module -> where its contents live since 0.2.
MOVED = {
    "vrr.optics.psf": "vrr.pointspread",
    "vrr.optics.psf_engine": "vrr.pointspread.engine",
    "vrr.optics.psf_wave": "vrr.pointspread.wave",
    "vrr.optics.psf_geometric": "vrr.pointspread.geometric",
    "vrr.optics.psf_poly": "vrr.pointspread.polynomial",
    "vrr.optics.psf_cache": "vrr.pointspread.cache",
    "vrr.optics.psf_spectral": "vrr.pointspread.spectral",
    "vrr.optics.metrics": "vrr.optics.strehl",
    "vrr.optics.cli": "vrr.cli.eye",
    "vrr.render.cli": "vrr.cli.render",
    "vrr.render.pupil": "vrr.render.monomials and vrr.optics.pupil",
    "vrr.shack_hartmann.cli": "vrr.cli.hs",
    "vrr.shack_hartmann.slopes_csv": "vrr.shack_hartmann.slope_files",
    "vrr.bench.cli": "vrr.cli.bench",
    "vrr.demo": "vrr.cli.demo",
    # vrr.simulate is only the function now; its package is vrr.layered
    "vrr.simulate": "vrr.layered (vrr.simulate is the function)",
}


class _MovedFinder(importlib.abc.MetaPathFinder):
    """First on ``sys.meta_path``, but it answers only for the old paths, which no longer exist.

    Being first matters: a checkout updated from 0.1 keeps ``vrr/simulate/__pycache__`` (git
    leaves untracked files), which the path finder would import as a namespace package.
    """

    def find_spec(self, fullname, path=None, target=None):  # noqa: D102 (importlib protocol)
        new = MOVED.get(fullname)
        if new is not None:
            raise ModuleNotFoundError(f"{fullname} moved in vrr 0.2: use {new}", name=fullname)
        return None


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(finder, _MovedFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder())
