"""vrr: vision-realistic rendering.

Shows what one particular person sees: their eye's optics (aberrometer Zernike coefficients,
Hartmann-Shack spots or an eyeglass prescription) turn into depth-dependent point-spread
functions that blur a rendered HDR colour + depth image layer by layer.

The pipeline, one package per step: :mod:`vrr.optics` (Zernike, wavefronts, eyes, eye files)
→ :mod:`vrr.pointspread` (the PSF engine) → :mod:`vrr.render` (Mitsuba scenes to colour +
depth) → :mod:`vrr.layered` (planes, convolution, occlusion-aware compositing); with
:mod:`vrr.shack_hartmann` (aberrometer input), :mod:`vrr.io` (files), :mod:`vrr.sweeps` (many
frames on Dask), :mod:`vrr.cli` (the ``vrr`` command) and :mod:`vrr.bench` (speed against error).
Beside them: :mod:`vrr.checks` (validators), :mod:`vrr.memory` (the one memory guard),
:mod:`vrr.progress` (progress on stderr), :mod:`vrr.fuzz` (the readers' contract and their fuzzer).

The short public API is re-exported here. Importing :mod:`vrr` never imports Mitsuba; the
names below other than ``Eye``, ``Wavefront`` and ``load_eye`` load their module on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from vrr import _moved
from vrr.optics.eye import Eye
from vrr.optics.eyefile import load_eye
from vrr.optics.wavefront import Wavefront

__version__ = "0.2.0"

# name -> (module, attribute; None for the module itself), imported on first attribute access
# so that `import vrr` stays fast and free of mitsuba/drjit.
_LAZY = {
    "psf": ("vrr.pointspread", "psf"),
    "psf_rgb": ("vrr.pointspread", "psf_rgb"),
    "PSFRequest": ("vrr.pointspread", "PSFRequest"),
    "render_scene": ("vrr.render", "render_scene"),
    "read_exr": ("vrr.io", "read_exr"),
    "read_layers": ("vrr.io", "read_layers"),
    "write_exr": ("vrr.io", "write_exr"),
    "simulate": ("vrr.layered", "simulate"),
    "line_of_sight_arcmin": ("vrr.optics.line_of_sight", "line_of_sight_arcmin"),
    "sweep": ("vrr.sweeps", "sweep"),
    "zernike": ("vrr.optics.zernike", None),
    "optics": ("vrr.optics", None),
    "pointspread": ("vrr.pointspread", None),
    "layered": ("vrr.layered", None),
    "render": ("vrr.render", None),
    "shack_hartmann": ("vrr.shack_hartmann", None),
    "io": ("vrr.io", None),
    "sweeps": ("vrr.sweeps", None),
}

__all__ = ["Eye", "Wavefront", "load_eye", "__version__", *_LAZY]

_moved.install()  # an import of a vrr 0.1 module path names its new home


def __getattr__(name: str) -> Any:
    try:
        module_name, attribute = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'vrr' has no attribute {name!r}") from None
    module = importlib.import_module(module_name)
    value = module if attribute is None else getattr(module, attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
