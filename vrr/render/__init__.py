"""Scenes and rendering with Mitsuba 3: HDR colour + exact depth, depth peeling, the ray-traced eye.

The only part of vrr that imports ``mitsuba``/``drjit`` (on first use, not at import).
:mod:`~vrr.render.scene` loads scenes (XML files, bundled scenes by name, dicts) and renders
them (:func:`render_scene`), :mod:`~vrr.render.camera` builds vrr's own exact-pitch sensor and
the pixel-centre depth, :mod:`~vrr.render.variant` picks Mitsuba's variant, and the plugins
``vrr_eye`` (sensor, :mod:`~vrr.render.eye_sensor`, with :mod:`~vrr.render.monomials`) and
``vrr_peel`` (integrator, :mod:`~vrr.render.peel`) are registered by :func:`use_variant`
(:mod:`~vrr.render.plugins`). :mod:`~vrr.render.margin` sizes the margin rendered beyond the frame
(``overscan_px="auto"``), :mod:`~vrr.render.noise` estimates a render's noise from its two
half renders (and plans the samples a noise target needs), :mod:`~vrr.render.pixel_pupil`
renders through the eye with one Owen-scrambled Sobol set per pixel over pixel × pupil
(:mod:`~vrr.render.sobol`), :mod:`~vrr.render.denoise` is the opt-in denoiser (Intel Open Image
Denoise, colour only), :mod:`~vrr.render.meshes` builds the letter meshes and
:mod:`~vrr.render.compare` benchmarks ``vrr_eye`` against Mitsuba's ``thinlens``.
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
