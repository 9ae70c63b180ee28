"""The scenes ``vrr bench simulate`` scores at the real 0.5′ pitch, and their cached renders.

Each case is a scene, an eye (preset, pupil, focus; chromatic aberration off, since the
ray-traced truth and the geometric PSFs share one wavelength), a 512 × 384 frame at 0.5′ per
pixel and the overscan margin its largest blur needs. Its renders (the pinhole input with the
surface behind, the ray-traced ``vrr_eye`` truth at two seeds, the eye at a sweep of sample
counts) go through :mod:`vrr.bench.render_cache`, so a rerun does not re-render them.

``card`` is an occlusion edge: a textured card at 0.5 m over the left part of the frame, its
corner near the centre, in front of a textured wall at 1 m, both emissive (exact radiance,
no lighting noise), the eye focused on the wall.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from vrr.bench.render_cache import CachedRender, cached_render

__all__ = ["Case", "CASES", "CARD_XML", "scene_file", "input_render", "focus_m", "eye_render"]

WIDTH, HEIGHT = 512, 384

CARD_XML = """<?xml version="1.0" encoding="utf-8"?>
<!-- vrr bench simulate's occlusion edge: a card at 0.5 m in front of a wall at 1 m, both
     emissive checkerboards (about 12 px squares on the card, 16 px on the wall at 0.5'/px);
     world +x is the image's left, so the card covers the left of the frame up to the centre,
     its top edge 0.4 degrees above the centre -->
<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="1"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="5"/>
        <float name="near_clip" value="0.001"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="512"/><integer name="height" value="384"/>
            <string name="component_format" value="float32"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle" id="target:wall">
        <transform name="to_world">
            <scale value="0.2"/><rotate y="1" angle="180"/><translate z="1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="0.9, 0.25, 0.1"/>
                <rgb name="color1" value="0.1, 0.45, 0.9"/>
                <transform name="to_uv"><scale x="86" y="86"/></transform>
            </texture>
        </emitter>
    </shape>
    <shape type="rectangle" id="target:card">
        <transform name="to_world"><scale x="0.05" y="0.05"/><rotate y="1" angle="180"/>
            <translate x="0.05" y="-0.0465" z="0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="0.95, 0.95, 0.9"/>
                <rgb name="color1" value="0.25, 0.25, 0.2"/>
                <transform name="to_uv"><scale x="57" y="57"/></transform>
            </texture>
        </emitter>
    </shape>
</scene>
"""


@dataclass(frozen=True)
class Case:
    """One benchmark scene and eye."""

    name: str
    scene: str  #: bundled scene name, or "card" (:data:`CARD_XML`)
    eye: str  #: eye preset
    pupil_mm: float
    focus: str | float  #: a named target of the scene, or a distance in m
    margin_px: int  #: overscan of the input: at least the largest blur radius
    input_spp: int  #: samples of the pinhole input (its noise below the method's error)


CASES = {
    "cubes": Case("cubes", "cubes", "astigmatic", 5.0, 0.2, 112, 2048),
    "road": Case("road", "road", "emmetrope", 4.0, "20/160", 100, 1024),
    # emissive planes: no lighting noise, the input needs fewer samples
    "card": Case("card", "card", "astigmatic", 5.0, "wall", 48, 1024),
}


def scene_file(case: Case, cache_dir: str | Path) -> str:
    """The scene to render: a bundled name, or the card's XML written into the cache folder."""
    if case.scene != "card":
        return case.scene
    path = Path(cache_dir) / "card.xml"
    if not path.is_file() or path.read_text(encoding="utf-8") != CARD_XML:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(CARD_XML, encoding="utf-8")
    return str(path)


def _frame(variant: str) -> dict:
    return dict(width=WIDTH, height=HEIGHT, pitch_arcmin=0.5, variant=variant)


def input_render(case: Case, cache_dir, *, spp: int | None = None,
                 variant: str = "auto") -> CachedRender:
    """Pinhole colour + depth and the surface behind (2 peeled layers) with overscan."""
    spp = case.input_spp if spp is None else spp
    return cached_render(cache_dir, f"{case.name}-input-{spp}spp", scene_file(case, cache_dir),
                         spp=spp, layers=2, overscan_px=case.margin_px, **_frame(variant))


def focus_m(case: Case, targets: dict) -> float:
    """The case's focus distance, m."""
    return float(targets[case.focus]) if isinstance(case.focus, str) else float(case.focus)


def eye_render(case: Case, cache_dir, *, spp: int, seed: int, focus_distance_m: float,
               variant: str = "auto") -> CachedRender:
    """The ray-traced ``vrr_eye`` view (no overscan), chromatic aberration off."""
    return cached_render(
        cache_dir, f"{case.name}-eye-{spp}spp-seed{seed}", scene_file(case, cache_dir),
        spp=spp, seed=seed, eye=case.eye, pupil_diameter_mm=case.pupil_mm,
        focus_distance_m=focus_distance_m, chromatic=False, **_frame(variant))

