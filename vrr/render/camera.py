"""vrr's own sensor for a scene: pose, exact-pitch field, pixel-centre depth, chunked colour.

Helpers of :func:`vrr.render.scene.render_scene` (and the thinlens comparison).
"""

from __future__ import annotations

import math

import numpy as np

from vrr.units import ARCMIN_RAD

__all__ = ["pose", "shifted_view_pose", "fov_x_for_pitch_deg", "pitch_arcmin_for_fov_x",
           "estimate_render_bytes",
           "samples_per_call", "MAX_SAMPLES_PER_CALL", "sensor_dict", "load_quietly", "pixel_rays",
           "depth_layers", "render_colour", "chunk_sizes", "exact_count", "SAMPLES_PER_CHUNK",
           "DEFAULT_NEAR_CLIP_M"]

#: Samples per render call when a render is split for the progress bar (about 2 s each in the
#: llvm variant on 2 cores). One call per chunk costs a kernel launch, not a recompile; at
#: this size the chunked road render (64 spp, 1024x768) took 6.1 s against 6.9-7.2 s in one
#: call (4M-sample chunks cost +23 %).
SAMPLES_PER_CHUNK = 1 << 24
#: Near clip of vrr's own sensor when the scene's sensor does not say (metres).
DEFAULT_NEAR_CLIP_M = 1e-3
#: Working memory of a render per pixel, bytes, and per pixel of each layer. Measured as
#: peak RSS on the 2-core machine (cubes, llvm_ad_rgb): 143 MiB at 256x192, 402 MiB at
#: 2048x1536 with one layer, 442 MiB with two, i.e. ~86 B/px and ~13 B/px per extra layer;
#: the same at 1 and 64 spp (Dr.Jit keeps the samples of a call inside one kernel, the film
#: accumulates them). Rounded up by half for other scenes and integrators. Since the colour is
#: kept as two halves (:mod:`vrr.render.noise`) a second float64 sum adds 24 B/px: ~110 B/px,
#: still within the rounding (not remeasured).
BYTES_PER_PIXEL = 128
BYTES_PER_PIXEL_LAYER = 24
#: Most samples Dr.Jit takes in one array (32-bit sizes).
MAX_SAMPLES_PER_CALL = (1 << 32) - 1


def pose(scene) -> tuple[np.ndarray, tuple[int, int], float]:
    """Eye pose (4x4 camera-to-world), film size and near clip of the scene's first sensor."""
    sensors = scene.sensors()
    if not sensors:
        return np.eye(4), (640, 480), DEFAULT_NEAR_CLIP_M
    sensor = sensors[0]
    matrix = np.array(sensor.world_transform().matrix, dtype=np.float64).reshape(4, 4)
    size = sensor.film().size()
    near = getattr(sensor, "near_clip", DEFAULT_NEAR_CLIP_M)
    # Mitsuba's sensors have a near_clip() method; a Python plugin (vrr_eye) a float attribute
    near = float(near() if callable(near) else near)
    return matrix, (int(size[0]), int(size[1])), min(near, DEFAULT_NEAR_CLIP_M)


def shifted_view_pose(matrix: np.ndarray, view_shift_arcmin: tuple[float, float]) -> np.ndarray:
    """The camera-to-world pose whose image is ``matrix``'s moved ``(right, down)`` arcmin.

    The content moves to the patient's right when the view turns to the left, which is the
    camera's +x (:mod:`vrr.render`: camera +x is the image's left), and down when it turns up
    (+y): a turn by ``right`` about the camera's y axis, then by ``down`` about its x axis
    (``R_y(a) ẑ = (sin a, 0, cos a)``, ``R_x(−b) ẑ = (0, sin b, cos b)``). A pixel at angle
    ``θ`` from the axis moves by ``shift · (1 + tan²θ)`` in ``tan``, that is by the shift to
    within ``tan²θ`` of it (3.5e-4 at the edge of a 256-px frame at 0.5′).
    """
    right, down = (value * ARCMIN_RAD for value in view_shift_arcmin)
    about_y = np.array([[math.cos(right), 0.0, math.sin(right)], [0.0, 1.0, 0.0],
                        [-math.sin(right), 0.0, math.cos(right)]])
    about_x = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(down), math.sin(down)],
                        [0.0, -math.sin(down), math.cos(down)]])
    turn = np.eye(4)
    turn[:3, :3] = about_y @ about_x
    return np.asarray(matrix, dtype=np.float64) @ turn


def fov_x_for_pitch_deg(width_px: int, pitch_arcmin: float) -> float:
    """Horizontal field (degrees) that makes a pixel exactly ``pitch_arcmin`` at the centre.

    A rectilinear image of ``W`` columns spans ``tan`` linearly, so the centre pixel subtends
    ``p`` when ``fov_x = 2 atan((W / 2) tan p)``.
    """
    return math.degrees(2.0 * math.atan(0.5 * width_px * math.tan(pitch_arcmin * ARCMIN_RAD)))


def pitch_arcmin_for_fov_x(width_px: int, fov_x_deg: float) -> float:
    """Centre pixel pitch (arcmin) of a rectilinear image ``width_px`` wide over ``fov_x_deg``.

    The inverse of :func:`fov_x_for_pitch_deg`: ``p = atan(tan(fov_x / 2) / (W / 2))``.
    """
    half = math.tan(math.radians(fov_x_deg) / 2.0)
    return math.atan(half / (0.5 * width_px)) / ARCMIN_RAD


def sensor_dict(pose, width, height, fov_x_deg, near_clip, spp, eye_options,
                sampler="independent"):
    import mitsuba as mi

    sensor = {
        "type": "perspective",
        "to_world": mi.ScalarTransform4f(pose.tolist()),
        "fov": fov_x_deg,
        "fov_axis": "x",
        "near_clip": near_clip,
        "film": {
            "type": "hdrfilm", "width": width, "height": height, "pixel_format": "rgb",
            "component_format": "float32", "rfilter": {"type": "box"},
        },
        "sampler": {"type": sampler, "sample_count": spp},
    }
    if eye_options is not None:
        sensor["type"] = "vrr_eye"
        sensor.update(eye_options)
    return sensor


def load_quietly(description: dict):
    """``mi.load_dict`` without Mitsuba's scalar-mode warning about Python plugins' speed.

    The variant fallback already warned that scalar mode is slower; repeating it per layer
    (and turning it into an error under ``-W error``) helps nobody.
    """
    import mitsuba as mi

    level = mi.log_level()
    mi.set_log_level(mi.LogLevel.Error)
    try:
        return mi.load_dict(description)
    finally:
        mi.set_log_level(level)


def pixel_rays(sensor, width: int, height: int):
    """Pixel-centre pinhole rays of a perspective sensor (one per pixel, row-major)."""
    import drjit as dr
    import mitsuba as mi

    ys, xs = np.mgrid[0:height, 0:width]
    pos = mi.Point2f(((xs.ravel() + 0.5) / width).astype(np.float32),
                     ((ys.ravel() + 0.5) / height).astype(np.float32))
    ray, _ = sensor.sample_ray(mi.Float(0.0) + dr.zeros(mi.Float, width * height),
                               mi.Float(0.5), pos, mi.Point2f(0.5, 0.5))
    return ray


def depth_layers(scene, sensor, pose, width, height, n_layers, peel_class):
    """z-depth (m) of the first ``n_layers`` peeled surfaces at each pixel centre."""
    import drjit as dr
    import mitsuba as mi

    origin = pose[:3, 3]
    forward = pose[:3, 2] / np.linalg.norm(pose[:3, 2])
    out = []
    if dr.is_jit_v(mi.Float):
        base = pixel_rays(sensor, width, height)
        direction = base.d
        start = mi.Ray3f(mi.Point3f(*[float(v) for v in origin]), direction)
        for k in range(n_layers):
            ray = peel_class.peel(scene, start, k, mi.Bool(True))
            si = scene.ray_intersect(ray)
            z = dr.dot(si.p - mi.Point3f(*[float(v) for v in origin]),
                       mi.Vector3f(*[float(v) for v in forward]))
            z = dr.select(si.is_valid(), z, dr.inf)
            out.append(np.array(z, dtype=np.float32).reshape(height, width))
        return out
    # scalar variant: one Python call per pixel (slow but only the fallback)
    depth = np.empty((n_layers, height, width), dtype=np.float32)
    for j in range(height):
        for i in range(width):
            ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f((i + 0.5) / width, (j + 0.5) / height),
                                       mi.Point2f(0.5, 0.5))
            start = mi.Ray3f(mi.Point3f(*origin), ray.d)
            for k in range(n_layers):
                si = scene.ray_intersect(peel_class.peel(scene, start, k, True))
                depth[k, j, i] = (np.dot(np.array(si.p) - origin, forward)
                                  if si.is_valid() else np.inf)
    return list(depth)


def samples_per_call(width: int, height: int, spp: int) -> int:
    """Samples in one pass of :func:`render_colour`: whole spp up to ``SAMPLES_PER_CHUNK``, >= 1."""
    pixels = width * height
    return pixels * min(spp, max(1, SAMPLES_PER_CHUNK // max(1, pixels)))


def estimate_render_bytes(width: int, height: int, layers: int) -> int:
    """Peak working memory (bytes) of rendering ``layers`` layers of a ``width x height`` image.

    ``pixels x (BYTES_PER_PIXEL + layers x BYTES_PER_PIXEL_LAYER)``; the samples per pixel
    do not add memory (measured, see :data:`BYTES_PER_PIXEL`), only time, and one call's
    sample count is bounded by :data:`MAX_SAMPLES_PER_CALL`.
    """
    return width * height * (BYTES_PER_PIXEL + layers * BYTES_PER_PIXEL_LAYER)


def chunk_sizes(spp: int, per_chunk: int) -> list[int]:
    """``spp`` split into the fewest passes of at most ``per_chunk``, as equal as they can be.

    Equal passes keep a stratified sampler's strata fine in each of them (64 spp in passes of
    at most 21 is 16 + 16 + 16 + 16, not 21 + 21 + 21 + 1).
    """
    count = -(-spp // max(1, per_chunk))
    return [spp // count + (1 if k < spp % count else 0) for k in range(count)]


def render_colour(scene, sensor, integrator, spp, seed, progress, halves=None):
    """Render ``spp`` more samples per pixel into two halves (:class:`vrr.render.noise.HalfSums`).

    The halves (:func:`vrr.render.noise.split_halves`) are rendered in passes of at most
    :data:`SAMPLES_PER_CHUNK` samples, each pass with its own seed (``seed * 65537 + pass``,
    counting the passes ``halves`` already holds), so the two halves are independent and their
    difference estimates the noise (:mod:`vrr.render.noise`).
    """
    import drjit as dr
    import mitsuba as mi

    from vrr.progress import progress_bar
    from vrr.render.noise import HalfSums, split_halves

    halves = HalfSums() if halves is None else halves
    size = sensor.film().crop_size()
    per_chunk = samples_per_call(int(size[0]), int(size[1]), spp) // (int(size[0]) * int(size[1]))
    with progress_bar(spp, "vrr render: samples", unit="spp", enabled=progress) as bar:
        for half, count in enumerate(split_halves(spp)):
            left = count
            while left > 0:
                planned = chunk_sizes(left, per_chunk)[0]
                n = exact_count(sensor, min(planned, left))
                image = mi.render(scene, sensor=sensor, integrator=integrator, spp=n,
                                  seed=halves.pass_seed(seed))
                dr.sync_thread()
                halves.add(half, np.array(image, dtype=np.float64)[..., :3], n)
                bar.update(n)
                left -= n
    return halves


def exact_count(sensor, spp: int) -> int:
    """The largest pass ``<= spp`` samples per pixel that the sensor's sampler takes exactly.

    Stratified samplers round a count up to one their strata allow (``multijitter`` 32 -> 35,
    ``ldsampler`` to a power of 4, ``orthogonal`` to a prime squared); a render of ``spp`` is
    then made of such passes (``ldsampler``: 150 = 64 + 64 + 16 + 4 + 1 + 1), each a complete
    stratified set, so every pass's weight is its true count and no sample is wasted.
    """
    import mitsuba as mi

    probe = sensor.sampler().fork()
    level = mi.log_level()
    mi.set_log_level(mi.LogLevel.Error)  # a rounded count is refused here, not an error
    try:
        for n in range(spp, 1, -1):
            probe.set_sample_count(n)
            if int(probe.sample_count()) == n:
                return n
    finally:
        mi.set_log_level(level)
    return 1
