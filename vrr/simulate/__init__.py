"""Layered vision-realistic simulation: stratify by vergence, blur each plane, composite.

``vrr.simulate(rgb, depth_m, eye, focus_distance_m=...)`` is the entry point
(:func:`vrr.simulate.core.simulate`); :mod:`.stratify` chooses the dioptric planes,
:mod:`.convolve` blurs them, :mod:`.composite` puts them together (RAYS sum or
occlusion-aware "over"), and :mod:`.fill` invents the background hidden behind foreground
edges; :mod:`.reference` holds the independent checks (disk PSFs, a ray-gather eye).

This package module is itself callable, ``vrr.simulate(...) == vrr.simulate.simulate(...)``:
importing any submodule binds the package as ``vrr.simulate``, so the short public name has to
work whichever of the two a user reaches first.
"""

import sys
import types

from vrr.simulate.core import planes_for, sharp_vergence_dpt, simulate
from vrr.simulate.stratify import jnd_step_dpt

__all__ = ["simulate", "planes_for", "sharp_vergence_dpt", "jnd_step_dpt"]


class _CallableModule(types.ModuleType):
    # a static method adds no stack frame, so simulate's warnings still point at the caller
    __call__ = staticmethod(simulate)


sys.modules[__name__].__class__ = _CallableModule
