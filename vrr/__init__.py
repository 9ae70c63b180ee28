"""vrr: vision-realistic rendering.

Shows what one particular person sees: their eye's optics (aberrometer Zernike coefficients,
Hartmann-Shack spots or an eyeglass prescription) turn into depth-dependent point-spread
functions that blur a rendered HDR colour + depth image layer by layer.

The short public API is re-exported here. Importing :mod:`vrr` never imports Mitsuba; the
rendering names (``render_scene``) load it on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from vrr.optics.eye import Eye, load_eye
from vrr.optics.wavefront import Wavefront

__version__ = "0.1.0"

# name -> (module, attribute; None for the module itself), imported on first attribute access
# so that `import vrr` stays fast and free of mitsuba/drjit.
_LAZY = {
    "psf": ("vrr.optics.psf", "psf"),
    "psf_rgb": ("vrr.optics.psf", "psf_rgb"),
    "render_scene": ("vrr.render.scene", "render_scene"),
    "read_exr": ("vrr.io.exr", "read_exr"),
    "read_layers": ("vrr.io.exr", "read_layers"),
    "write_exr": ("vrr.io.exr", "write_exr"),
    "simulate": ("vrr.simulate", "simulate"),
    "shack_hartmann": ("vrr.shack_hartmann", None),
    "zernike": ("vrr.optics.zernike", None),
}

__all__ = ["Eye", "Wavefront", "load_eye", "__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    try:
        module_name, attribute = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'vrr' has no attribute {name!r}") from None
    module = importlib.import_module(module_name)
    value = module if attribute is None else getattr(module, attribute)
    globals()[name] = value
    return value
