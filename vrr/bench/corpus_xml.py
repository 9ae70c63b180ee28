"""Mitsuba XML and texture images of a corpus scene (:mod:`vrr.bench.corpus`).

Every surface is an area emitter over a black diffuse BSDF and the integrator is ``path`` with
``max_depth = 1``: what a ray hits first is its exact value. Checker textures are Mitsuba's
procedural ``checkerboard``; noise and text are PNG bitmaps written beside the XML (read
``raw``: their 8-bit values are the linear radiance). Letters are vrr's block-letter meshes
(found by file name, :func:`vrr.render.scene.load_scene`), in one colour (they have no uv).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vrr.io.atomic import atomic_path

__all__ = ["scene_xml", "write_textures", "object_centre_m", "texture_file"]

_TEXTURE_PX = 256


def _direction_m(x_arcmin: float, y_arcmin: float, z_m: float) -> tuple[float, float]:
    """World ``(x, y)`` at depth ``z_m`` of direction ``(x_arcmin right, y_arcmin up)``."""
    to_rad = math.pi / (180.0 * 60.0)
    return -z_m * math.tan(x_arcmin * to_rad), z_m * math.tan(y_arcmin * to_rad)


def _box_rotation(angle_deg: float) -> np.ndarray:
    """A box's turn: ``angle_deg`` about y, then ``angle_deg / 2`` about x (faces in view)."""
    a, b = math.radians(angle_deg), math.radians(angle_deg / 2.0)
    ry = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    rx = np.array([[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]])
    return rx @ ry


def object_centre_m(obj) -> tuple[float, float, float]:
    """World centre of ``obj`` such that its nearest point is at z-depth ``obj.depth_m``."""
    size = obj.size_m
    if obj.shape in ("card", "letter"):
        behind = 0.0
    elif obj.shape == "box":
        behind = 0.5 * size * float(np.sum(np.abs(_box_rotation(obj.angle_deg)[2])))
    else:  # sphere, cylinder (axis in the image plane): half the diameter
        behind = 0.5 * size
    z = obj.depth_m + behind
    x, y = _direction_m(obj.x_arcmin, obj.y_arcmin, obj.depth_m)
    # keep the direction of the centre: scale x, y with the centre's depth
    return x * z / obj.depth_m, y * z / obj.depth_m, z


def texture_file(scene, obj) -> str:
    return f"{scene.name}-{obj.name}.png"


def _f(value: float) -> str:
    return f"{value:.6g}"


def _rgb(colour) -> str:
    return ", ".join(_f(c) for c in colour)


def _radiance(scene, obj) -> str:
    tex = obj.texture
    if obj.shape == "letter":
        return f'<rgb name="radiance" value="{_rgb(tex.colour0)}"/>'
    uv = f'<transform name="to_uv"><scale x="{_f(tex.scale)}" y="{_f(tex.scale)}"/></transform>'
    if tex.kind == "checker":
        return (f'<texture type="checkerboard" name="radiance">'
                f'<rgb name="color0" value="{_rgb(tex.colour0)}"/>'
                f'<rgb name="color1" value="{_rgb(tex.colour1)}"/>{uv}</texture>')
    return (f'<texture type="bitmap" name="radiance">'
            f'<string name="filename" value="{texture_file(scene, obj)}"/>'
            f'<boolean name="raw" value="true"/>{uv}</texture>')


def _transform(obj) -> str:
    cx, cy, cz = object_centre_m(obj)
    size = obj.size_m
    at = f'<translate x="{_f(cx)}" y="{_f(cy)}" z="{_f(cz)}"/>'
    if obj.shape == "card":
        return (f'<scale x="{_f(size / 2)}" y="{_f(size * obj.aspect / 2)}"/>'
                f'<rotate z="1" angle="{_f(obj.angle_deg)}"/><rotate y="1" angle="180"/>{at}')
    if obj.shape == "letter":
        return f'<scale value="{_f(size)}"/><rotate z="1" angle="{_f(obj.angle_deg / 4)}"/>{at}'
    if obj.shape == "sphere":
        return f'<scale value="{_f(size / 2)}"/>{at}'
    if obj.shape == "box":
        matrix = _box_rotation(obj.angle_deg)
        values = " ".join(_f(v) for v in np.vstack([np.hstack([matrix, np.zeros((3, 1))]),
                                                     [0, 0, 0, 1]]).ravel())
        return f'<scale value="{_f(size / 2)}"/><matrix value="{values}"/>{at}'
    # cylinder: unit radius, z from 0 to 1 -> the length along the image-plane angle
    length = size * obj.aspect
    return (f'<scale x="{_f(size / 2)}" y="{_f(size / 2)}" z="{_f(length)}"/>'
            f'<translate z="{_f(-length / 2)}"/><rotate x="1" angle="90"/>'
            f'<rotate z="1" angle="{_f(obj.angle_deg)}"/>{at}')


_SHAPE_TYPE = {"card": "rectangle", "box": "cube", "sphere": "sphere", "cylinder": "cylinder",
               "letter": "ply"}


def _shape(scene, obj) -> str:
    mesh = (f'\n        <string name="filename" value="letter_{obj.letter}.ply"/>'
            if obj.shape == "letter" else "")
    return (f'    <!-- {obj.shape} front at {obj.depth_m:g} m, centre ({obj.x_arcmin:g}\', '
            f'{obj.y_arcmin:g}\'), {obj.size_arcmin:g}\' -->\n'
            f'    <shape type="{_SHAPE_TYPE[obj.shape]}" id="target:{obj.name}">{mesh}\n'
            f'        <transform name="to_world">{_transform(obj)}</transform>\n'
            f'        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>\n'
            f'        <emitter type="area">{_radiance(scene, obj)}</emitter>\n'
            f'    </shape>\n')


def scene_xml(scene) -> str:
    """The Mitsuba 3 XML of a :class:`~vrr.bench.corpus.CorpusScene`."""
    fov = 2.0 * math.degrees(math.atan(scene.width / 2 * math.tan(
        math.radians(scene.pitch_arcmin / 60.0))))
    shapes = "".join(_shape(scene, obj) for obj in (scene.backdrop, *scene.objects))
    return f"""<?xml version="1.0" encoding="utf-8"?>
<!-- vrr occlusion corpus scene {scene.name} (vrr.bench.corpus; generated, do not edit).
     {scene.describe()}
     Eye at the origin looking along +z, +y up; world +x is the image's left. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="1"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="{_f(fov)}"/>
        <string name="fov_axis" value="x"/>
        <float name="near_clip" value="0.001"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="{scene.width}"/>
            <integer name="height" value="{scene.height}"/>
            <string name="component_format" value="float32"/><rfilter type="box"/></film>
    </sensor>
{shapes}</scene>
"""


# ------------------------------------------------------------------------------ textures
def _noise_mask(seed: int) -> np.ndarray:
    """A smooth random field in [0, 1] that tiles (a sum of random periodic waves)."""
    rng = np.random.default_rng(seed)
    u = np.arange(_TEXTURE_PX) / _TEXTURE_PX
    field = np.zeros((_TEXTURE_PX, _TEXTURE_PX))
    for _ in range(24):
        fx, fy = rng.integers(-12, 13, 2)
        phase = rng.uniform(0, 2 * np.pi)
        weight = 1.0 / max(1.0, math.hypot(fx, fy))
        field += weight * np.cos(2 * np.pi * (fx * u[None, :] + fy * u[:, None]) + phase)
    low, high = field.min(), field.max()
    return (field - low) / max(high - low, 1e-12)


def _text_mask(text: str) -> np.ndarray:
    from PIL import Image, ImageDraw, ImageFont

    image = Image.new("L", (_TEXTURE_PX, _TEXTURE_PX), 0)
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=_TEXTURE_PX // 6)
    for row, word in enumerate(text.split()):
        draw.text((6, 8 + row * _TEXTURE_PX // 3), word, fill=255, font=font)
    # mirrored: a card faces the eye turned 180 degrees about y, which mirrors its uv
    return np.fliplr(np.asarray(image, dtype=np.float64) / 255.0)


def write_textures(scene, folder: Path) -> None:
    """The PNG bitmaps of a scene's noise and text surfaces (unchanged files are kept)."""
    from PIL import Image

    for obj in (scene.backdrop, *scene.objects):
        tex = obj.texture
        if obj.shape == "letter" or tex.kind == "checker":
            continue
        mask = _noise_mask(tex.seed) if tex.kind == "noise" else _text_mask(tex.text)
        rgb = (mask[..., None] * np.array(tex.colour0)
               + (1.0 - mask[..., None]) * np.array(tex.colour1))
        pixels = np.round(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.uint8)
        path = folder / texture_file(scene, obj)
        if path.is_file() and np.array_equal(np.asarray(Image.open(path)), pixels):
            continue
        with atomic_path(path) as temp:
            Image.fromarray(pixels, "RGB").save(temp, format="PNG")
