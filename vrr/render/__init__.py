"""Scenes and rendering with Mitsuba 3: HDR colour + exact depth, depth peeling, the ray-traced eye.

The only part of vrr that imports ``mitsuba``/``drjit`` (on first use, not at import). Plugins:
``vrr_eye`` (sensor, :mod:`vrr.render.eye_sensor`) and ``vrr_peel`` (integrator,
:mod:`vrr.render.peel`), registered by :func:`use_variant`.
"""

from vrr.render.scene import RenderResult, load_scene, render_scene, scene_defaults, targets
from vrr.render.variant import probe_llvm, use_variant

__all__ = [
    "render_scene",
    "RenderResult",
    "targets",
    "use_variant",
    "probe_llvm",
    "load_scene",
    "scene_defaults",
]
