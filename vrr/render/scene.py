"""Rendering a scene at the eye's angular resolution: HDR colour + exact depth (+ layers).

:func:`render_scene` loads any Mitsuba scene (XML file or dict), takes the eye's pose from the
scene's first sensor (``to_world``) and builds its own sensor so the pixel pitch is exact at the
image centre: ``fov_x = 2 atan((W/2) tan p)`` for ``W`` columns (overscan included) and pitch
``p``. Pixels are uniform in the tangent plane (a rectilinear image), box-filtered, so a pixel
is the mean radiance over its square.

Depth is not the ``aov`` integrator's (which is measured from the near-clip plane, 0 on misses
and smeared by the film filter): it is one ``scene.ray_intersect`` per pixel centre from the eye
position, z-depth ``(p_hit - o) · forward`` along the optical axis, ``+inf`` on misses.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, non_negative, positive
from vrr.io.atomic import check_output
from vrr.io.exr import VIEW_SHIFT_ATTRIBUTE, format_targets, format_view_shift, write_exr
from vrr.optics.line_of_sight import view_shift_pair
from vrr.render import camera
from vrr.render.margin import DEFAULT_MAX_PUPIL_MM, auto_margin
from vrr.render.noise import NoiseEstimate, spp_for_noise
from vrr.resources import meshes_dir, scene_path

__all__ = ["render_scene", "RenderResult", "targets", "scene_defaults", "load_scene",
           "check_render_work", "scene_sampler", "SAMPLERS", "DEFAULT_SAMPLER", "DEFAULT_NOISE_DB",
           "EYE_SAMPLER"]

TARGET_PREFIX = "target:"
#: Mitsuba's samplers vrr renders with, by plugin name (and the class names they load as).
SAMPLERS = {"independent": "IndependentSampler", "stratified": "StratifiedSampler",
            "multijitter": "MultijitterSampler", "orthogonal": "OrthogonalSampler",
            "ldsampler": "LowDiscrepancySampler", "sobol": None}
#: The sampler of a scene that sets none (``sampler="auto"``). Measured on the bundled scenes
#: at 512x384, 64 spp, Mitsuba's light set-up, two seeds' display PSNR (first run, before
#: passes took exact counts): independent 29.8 / 31.6 / 33.1 dB on cubes / chart / road,
#: multijitter 55.5 / 46.2 / 42.9, ldsampler 55.3 / 46.1 / 42.7, stratified 51.9 / 45.6 /
#: 41.1, orthogonal (64 rounded up to 121 spp) 52.9 / 53.9 / 47.2 at 3-12x the time. With the
#: bundled light set-up at 256x192, 128 spp, estimated noise: multijitter 70.3 / 58.2 /
#: 49.8 dB, ldsampler 70.5 / 58.6 / 49.8; through the ray-traced eye (road, keratoconus at
#: 20/80, 256x192, passes of exact counts) multijitter 33.3 / 40.7 dB at 64 / 256 spp,
#: ldsampler 32.5 / 40.3, independent (Mitsuba's light set-up) 29.7 / 35.7. multijitter and
#: ldsampler are equal; ldsampler's sample counts are simple (powers of 4, see
#: :func:`vrr.render.camera.exact_count`), multijitter rounds most counts up.
DEFAULT_SAMPLER = "ldsampler"
#: The sampler of a render through the ray-traced eye whose scene sets none: vrr's own
#: (:mod:`vrr.render.pixel_pupil`), an Owen-scrambled Sobol set per pixel jointly over pixel x
#: pupil, Mitsuba's ``ldsampler`` for the integrator's own dimensions. Measured in
#: docs/guide/render-noise.md ("The ray-traced eye's truths").
EYE_SAMPLER = "sobol"
#: The noise target of a render given neither ``spp`` nor ``noise_db`` (dB PSNR against
#: converged, as displayed): 1 dB above the 48 dB at which two renders agree to 45 dB, for
#: the estimate's spread and the planning's.
DEFAULT_NOISE_DB = 49.0
#: Samples per pixel of the first pass of a render to a noise target (``noise_db``).
NOISE_PILOT_SPP = 32
#: Passes after the first that a noise target may take (each plans from the last estimate).
NOISE_ROUNDS = 3
#: Planned a little beyond the target so the estimate's own spread rarely costs another pass.
NOISE_MARGIN_DB = 0.3


@dataclass
class RenderResult:
    """What :func:`render_scene` produced.

    ``layers[k] = (rgb float32 (H, W, 3), depth_m float32 (H, W))``, front to back, over the
    whole rendered area (frame plus ``overscan_px`` on every side).
    """

    layers: list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]]
    overscan_px: int
    pitch_arcmin: float
    targets: dict[str, float]
    variant: str
    attributes: dict[str, str] = field(default_factory=dict)
    path: Path | None = None
    #: The first layer's colour noise over the frame (:mod:`vrr.render.noise`); ``None`` at 1 spp.
    noise: NoiseEstimate | None = None

    @property
    def rgb(self) -> npt.NDArray[np.float32]:
        return self.layers[0][0]

    @property
    def depth_m(self) -> npt.NDArray[np.float32]:
        return self.layers[0][1]

    def __repr__(self) -> str:
        height, width = self.rgb.shape[:2]
        return (f"RenderResult({width}x{height} px incl. overscan_px={self.overscan_px}, "
                f"{len(self.layers)} layer(s), pitch_arcmin={self.pitch_arcmin:g}, "
                f"variant={self.variant!r}, targets={list(self.targets)!r}, "
                f"path={None if self.path is None else str(self.path)!r})")


# --------------------------------------------------------------------------- scene loading
def scene_defaults(path: str | os.PathLike[str]) -> dict[str, str]:
    """The ``<default name=... value=...>`` parameters a scene XML declares."""
    try:
        root = ElementTree.parse(str(path)).getroot()
    except ElementTree.ParseError as exc:
        raise ValueError(f"scene {str(path)!r} is not valid XML: {exc}") from None
    return {el.get("name"): el.get("value") for el in root.iter("default") if el.get("name")}


def load_scene(scene: str | os.PathLike[str] | Mapping, **scene_params: Any):
    """Load a Mitsuba scene (current variant) with parameters.

    ``scene`` is an XML path, a bundled scene's name (``"road"``, ``"cubes"``, ``"chart"``;
    :func:`vrr.resources.scene_path`) or a scene dict for ``mi.load_dict``.
    """
    import mitsuba as mi

    if isinstance(scene, Mapping):
        if scene_params:
            raise ValueError("scene parameters apply to XML scenes only, not to a dict scene")
        return mi.load_dict(dict(scene), optimize=False)
    path = scene_path(scene)
    _search_bundled_meshes(mi)
    declared = scene_defaults(path)
    unknown = sorted(set(scene_params) - set(declared))
    if unknown:
        raise ValueError(
            f"scene {path.name} has no parameter {', '.join(map(repr, unknown))}; it declares "
            f"{', '.join(sorted(declared)) or 'none'}"
        )
    params = {k: (repr(float(v)) if isinstance(v, float) else str(v))
              for k, v in scene_params.items()}
    try:
        # optimize=False: Mitsuba would merge meshes that share a BSDF into one shape, and
        # shapes are the unit of depth peeling and of named targets
        return mi.load_file(str(path), optimize=False, **params)
    except RuntimeError as exc:
        raise ValueError(f"Mitsuba cannot load {str(path)!r}: {exc}") from None


def _search_bundled_meshes(mi) -> None:
    """Put vrr's meshes folder on Mitsuba's file search path (once), after the scene's own folder.

    A scene of your own, anywhere, can then name a letter mesh by its file name alone
    (``<string name="filename" value="letter_E.ply"/>``); plain ``mitsuba`` finds it with
    ``-a`` and the folder ``vrr render --list`` prints.
    """
    resolver = mi.file_resolver()
    folder = str(meshes_dir())
    if folder not in [str(entry) for entry in resolver]:
        resolver.append(folder)


def _targets_of(scene, pose: np.ndarray) -> dict[str, float]:
    """``{NAME: z-distance_m}`` of the shapes with id ``target:NAME``, farthest first.

    The distance is the z-depth (along the eye's optical axis) of the nearest corner of the
    shape's bounding box: for a face-on sign, card or cube, its front face.
    """
    origin, forward = pose[:3, 3], pose[:3, 2] / np.linalg.norm(pose[:3, 2])
    found = {}
    for shape in scene.shapes():
        name = shape.id()
        if not name.startswith(TARGET_PREFIX):
            continue
        box = shape.bbox()
        low = np.array(box.min, dtype=np.float64).ravel()
        high = np.array(box.max, dtype=np.float64).ravel()
        corners = np.array([[(low, high)[(k >> a) & 1][a] for a in range(3)] for k in range(8)])
        # bounding boxes are float32: keep the 7 significant digits that are real
        distance = float(f"{float(np.min((corners - origin) @ forward)):.7g}")
        if distance > 0.0:
            found[name[len(TARGET_PREFIX):]] = distance
    return dict(sorted(found.items(), key=lambda item: -item[1]))


def targets(scene: str | os.PathLike[str], *, variant: str = "auto", **scene_params: Any
            ) -> dict[str, float]:
    """Named focus targets of a scene: ``{name: z-distance_m}``, farthest first.

    A target is a shape whose id is ``target:NAME`` (e.g. ``id="target:20/160"``); its distance
    is the z-depth of its bounding-box centre from the eye (the scene's first sensor). Sets the
    Mitsuba variant like :func:`render_scene`.
    """
    from vrr.render.variant import use_variant

    use_variant(variant)
    loaded = load_scene(scene, **scene_params)
    return _targets_of(loaded, camera.pose(loaded)[0])


# --------------------------------------------------------------------------- sensors
def _sets_sampler(scene: str | os.PathLike[str] | Mapping) -> bool:
    """Whether the scene's description gives its first sensor a sampler."""
    if isinstance(scene, Mapping):
        return any(isinstance(value, Mapping) and "sampler" in value for value in scene.values())
    root = ElementTree.parse(str(scene_path(scene))).getroot()
    sensor = next(root.iter("sensor"), None)
    return sensor is not None and sensor.find("sampler") is not None


def scene_sampler(scene: str | os.PathLike[str] | Mapping, loaded, sampler: str = "auto", *,
                  eye: bool = False) -> str:
    """The sampler to render ``scene`` with: ``sampler``, or for ``"auto"`` the scene's own.

    ``"auto"`` keeps the sampler a scene's XML (or dict) sets on its first sensor and gives
    one that sets none :data:`DEFAULT_SAMPLER`. Through the ray-traced eye (``eye=True``) a
    scene that sets none or ``ldsampler`` gets :data:`EYE_SAMPLER`. ``loaded`` is the scene
    as Mitsuba loaded it. ``"sobol"`` is vrr's own (:mod:`vrr.render.pixel_pupil`); the others
    are Mitsuba's.

    Raises
    ------
    ValueError
        For a sampler that is not ``"auto"`` or one of :data:`SAMPLERS`.
    """
    if sampler != "auto":
        if sampler not in SAMPLERS:
            raise ValueError(f"sampler must be 'auto' or one of {', '.join(SAMPLERS)}, "
                             f"got {sampler!r}")
        return sampler
    default = EYE_SAMPLER if eye else DEFAULT_SAMPLER
    sensors = loaded.sensors()
    if not sensors or not _sets_sampler(scene):
        return default
    kind = str(sensors[0].sampler()).split("[")[0].strip()
    by_class = {name: plugin for plugin, name in SAMPLERS.items() if name}
    found = by_class.get(kind, default)
    # the bundled scenes set ldsampler (for plain mitsuba); "sobol" uses it and does more
    return EYE_SAMPLER if eye and found == DEFAULT_SAMPLER else found


# --------------------------------------------------------------------------- rendering
def _eye_options(eye, pupil_diameter_mm, focus_distance_m, stiles_crawford_rho, chromatic,
                 layers, scatter=None) -> dict[str, Any] | None:
    """Validated ``vrr_eye`` properties, or ``None`` for the pinhole.

    ``eye`` is an :class:`~vrr.optics.eye.Eye`, a preset name or an eye file; an ``Eye`` is
    kept as it is (:func:`_eye_sensor` hands it to the sensor as a temporary eye file).
    """
    from vrr.optics.eye import Eye

    wanted = (eye, pupil_diameter_mm, focus_distance_m, stiles_crawford_rho, chromatic)
    if all(value is None for value in wanted):
        return None
    if focus_distance_m is None:
        raise ValueError("focus_distance_m is needed to render through the eye (metres or inf)")
    if layers > 1:
        raise ValueError("layers > 1 needs the pinhole sensor; drop eye/focus_distance_m")
    options: dict[str, Any] = {
        "focus_distance_m": positive(focus_distance_m, "focus_distance_m", allow_inf=True)
    }
    if isinstance(eye, Eye):
        options["eye"] = eye
    elif eye is not None:
        from vrr.optics.eyefile import load_eye

        if not isinstance(eye, (str, os.PathLike)):
            raise ValueError(f"eye must be a vrr.Eye, a preset name or an eye file, got "
                             f"{type(eye).__name__}")
        load_eye(str(eye))  # a bad name or file fails here with a clear ValueError
        options["eye"] = str(eye)
    if pupil_diameter_mm is not None:
        options["pupil_diameter_mm"] = positive(pupil_diameter_mm, "pupil_diameter_mm")
    if stiles_crawford_rho is not None:
        options["stiles_crawford_rho"] = non_negative(stiles_crawford_rho, "stiles_crawford_rho")
    if chromatic is not None:
        from vrr.optics.eye import chromatic_mode

        mode = chromatic_mode(chromatic, "chromatic")
        if mode != "none" and eye is None:
            raise ValueError(f"chromatic={mode!r} needs an eye (its chromatic aberration)")
        options["chromatic"] = mode
    if scatter is not None:
        from vrr.layered.scatter import eye_glare

        loaded_eye = options.get("eye")
        if isinstance(loaded_eye, (str, os.PathLike)):
            from vrr.optics.eyefile import load_eye

            loaded_eye = load_eye(str(loaded_eye))
        eye_glare(loaded_eye, scatter)  # a bad value, or True for an eye without, fails here
        options["scatter"] = bool(scatter)
    return options


def _scene_eye(loaded) -> dict[str, Any]:
    """The eye settings of a scene whose first sensor is ``vrr_eye`` (else ``{}``).

    vrr always builds its own sensor (for the exact pitch); a scene written with the
    ``vrr_eye`` sensor keeps its eye, focus, pupil, rho and chromatic setting that way.
    """
    from vrr.render.plugins import plugin_class

    sensors = loaded.sensors()
    if not sensors or not isinstance(sensors[0], plugin_class("vrr_eye")):
        return {}
    sensor = sensors[0]
    found = {"focus_distance_m": sensor.focus_distance_m,
             "pupil_diameter_mm": sensor.pupil_diameter_mm,
             "stiles_crawford_rho": sensor.stiles_crawford_rho, "chromatic": sensor.chromatic,
             "scatter": sensor.scatter_fraction > 0.0}
    if sensor.eye is not None:
        found["eye"] = sensor.eye
    return found


def _eye_sensor(description: dict[str, Any]):
    """Load a ``vrr_eye`` sensor dict; an ``Eye`` object goes in as a temporary eye file."""
    from vrr.optics.eye import Eye

    eye = description.get("eye")
    if not isinstance(eye, Eye):
        return camera.load_quietly(description)
    import tempfile

    from vrr.optics.eyefile import write_eye_file

    with tempfile.TemporaryDirectory(prefix="vrr-eye-") as folder:
        path = write_eye_file(eye, Path(folder) / "eye.toml")
        return camera.load_quietly({**description, "eye": str(path)})


def _sensor_text(options: dict[str, Any] | None) -> str:
    if options is None:
        return "pinhole"
    shown = {k: (getattr(v, "name", None) or "<Eye>") if k == "eye" and not isinstance(v, str)
             else v for k, v in options.items()}
    return "vrr_eye " + " ".join(f"{k}={v}" for k, v in shown.items())


def check_render_work(width: int, height: int, overscan_px: int, layers: int, spp: int, *,
                      noise_target: bool = False) -> None:
    """Refuse a render that Mitsuba cannot take or that exceeds the memory budget.

    The estimate is :func:`vrr.render.camera.estimate_render_bytes` (pixels x layers), and
    the samples of one render call (pixels x spp per call) must fit Dr.Jit; checked before
    Mitsuba allocates anything, because a render too big for memory ends the whole Python
    process (SIGSEGV), not in an exception.

    Raises
    ------
    ValueError
        Naming width, height, overscan_px, layers and spp, with the estimate and the limit
        (:class:`vrr.memory.MemoryBudgetError` for memory).
    """
    from vrr.memory import require

    full_w, full_h = width + 2 * overscan_px, height + 2 * overscan_px
    what = (f"rendering {full_w}x{full_h} px (width={width}, height={height}, "
            f"overscan_px={overscan_px}) x {layers} layer(s) at spp={spp}"
            + (" (the noise target's max_spp)" if noise_target else ""))
    samples = camera.samples_per_call(full_w, full_h, spp)
    if samples > camera.MAX_SAMPLES_PER_CALL:
        raise ValueError(f"{what} needs {samples:.3g} samples in one Mitsuba call, more than "
                         f"its limit of 2^32; use a smaller width, height or overscan_px")
    require(camera.estimate_render_bytes(full_w, full_h, layers), what,
            "use a smaller width, height, overscan_px or layers")


def _render_to_noise(halves, noise_db: float, max_spp: int, frame, render_more) -> None:
    """Add passes (``render_more(spp)``) until the frame's noise reaches ``noise_db`` dB.

    Each pass is planned from the last estimate (:func:`vrr.render.noise.spp_for_noise`, aimed
    :data:`NOISE_MARGIN_DB` beyond the target), at most :data:`NOISE_ROUNDS` of them and
    ``max_spp`` in all; warns when the target is not reached.
    """
    for _ in range(NOISE_ROUNDS):
        estimate = halves.estimate(frame)
        if estimate.psnr_db >= noise_db or halves.spp >= max_spp:
            break
        wanted = min(max_spp, spp_for_noise(estimate, noise_db + NOISE_MARGIN_DB))
        render_more(wanted - halves.spp)
    estimate = halves.estimate(frame)
    if estimate.psnr_db < noise_db:
        warnings.warn(f"noise target {noise_db:g} dB not reached: {estimate.psnr_db:.1f} dB at "
                      f"{halves.spp} spp (max_spp={max_spp}); raise max_spp, or see "
                      f"docs/guide/render-noise.md for the scene's lights", stacklevel=3)


def render_scene(
    scene: str | os.PathLike[str] | Mapping,
    out: str | os.PathLike[str] | None = None,
    *,
    width: int | None = None,
    height: int | None = None,
    pitch_arcmin: float = 0.5,
    spp: int | None = None,
    variant: str = "auto",
    layers: int = 1,
    overscan_px: int | str = 0,
    max_pupil_diameter_mm: float = DEFAULT_MAX_PUPIL_MM,
    eye: Any = None,
    pupil_diameter_mm: float | None = None,
    focus_distance_m: float | None = None,
    stiles_crawford_rho: float | None = None,
    chromatic: str | bool | None = None,
    seed: int = 0,
    progress: bool | None = None,
    sampler: str = "auto",
    noise_db: float | None = None,
    max_spp: int = 1024,
    scatter: bool | None = None,
    denoise: bool = False,
    view_shift_arcmin: tuple[float, float] | None = None,
    **scene_params: Any,
) -> RenderResult:
    """Render colour + exact depth (+ peeled layers) of a Mitsuba scene and write one EXR.

    Parameters
    ----------
    scene : path, name or dict
        Mitsuba XML file, a bundled scene's name (``"road"``, ``"cubes"``, ``"chart"``), or a
        scene dict for ``mi.load_dict``.
    out : path, optional
        EXR to write (see :mod:`vrr.io.exr` for the layout); ``None`` writes nothing.
    width, height : int, optional
        Frame size in pixels; default the scene's first sensor's film.
    pitch_arcmin : float, default 0.5
        Angular size of a pixel at the image centre, arcmin (0.5′ = 120 px/degree).
    spp : int, optional
        Samples per pixel. Default: as many as the noise target :data:`DEFAULT_NOISE_DB` needs
        (see ``noise_db``); with ``noise_db``, the first pass's (default
        :data:`NOISE_PILOT_SPP`).
    variant : {"auto", "llvm_ad_rgb", "scalar_rgb"}
        Mitsuba variant (:func:`vrr.render.use_variant`).
    layers : int, default 1
        Depth-peeled layers to render (2 adds the surface behind the first object seen).
    overscan_px : int or "auto", default 0
        Margin rendered beyond the frame on every side (EXR data window > display window).
        ``"auto"``: the margin the largest blur the scene can need requires
        (:func:`vrr.render.margin.auto_margin`; 0 through the ray-traced eye, which sees
        beyond the frame itself), recorded in the ``vrr.overscan`` attribute.
    max_pupil_diameter_mm : float, default 8
        Largest pupil ``overscan_px="auto"`` sizes the margin for, mm.
    eye, pupil_diameter_mm, focus_distance_m, stiles_crawford_rho, chromatic : optional
        Render through the ray-traced eye (``vrr_eye`` sensor) instead of a pinhole: give
        ``focus_distance_m`` (and optionally an ``eye``: a :class:`vrr.Eye`, a preset name or
        an eye file; pupil, ρ, and whether to model chromatic aberration: default the eye's
        setting). Depth stays the pinhole's pixel-centre depth. With none of these, a scene
        whose first sensor is ``vrr_eye`` renders through the eye its sensor describes.
    seed : int, default 0
        Sampler seed.
    progress : bool, optional
        Show a progress bar (default: when stderr is a terminal).
    sampler : str, default "auto"
        Mitsuba sampler (one of :data:`SAMPLERS`); ``"auto"``: the one the scene's sensor
        sets, else :data:`DEFAULT_SAMPLER` (:func:`scene_sampler`).
    noise_db : float, optional
        Noise target: render until the estimated noise (:mod:`vrr.render.noise`) is at least
        this PSNR against converged, dB as displayed (48 is invisible; two such renders agree
        to 45 dB), planning the samples from the first pass's estimate, up to ``max_spp``
        (a warning says when that is not enough). Default :data:`DEFAULT_NOISE_DB` when
        ``spp`` is not given either; with ``spp`` alone, exactly ``spp`` samples.
    max_spp : int, default 1024
        Most samples per pixel a noise target may take.
    scatter : bool, optional
        Through the ray-traced eye: sample the eye's intraocular scatter (CIE 146 glare
        spread, :mod:`vrr.render.eye_sensor`), as :func:`vrr.simulate` applies it. Default:
        on for an eye that states an age or a straylight value; ``False`` turns it off,
        ``True`` for an eye without one is an error.
    denoise : bool, default False
        Denoise the colour with Intel Open Image Denoise (:mod:`vrr.render.denoise`; needs
        ``pyoidn``), for figures: a pinhole render of one layer only, never depth or a render
        through the eye (a truth). Recorded in the ``vrr.denoised`` attribute; ``noise`` stays
        the estimate before denoising.
    view_shift_arcmin : (right, down), optional
        Turn a pinhole render's view so that its image moves this far to the patient's right
        and down, arcmin: an eye's line of sight (``vrr.line_of_sight_arcmin(eye)``), which
        :func:`vrr.simulate` then takes back out of the eye's PSFs
        (:mod:`vrr.optics.line_of_sight`). Recorded in the ``vrr.view_shift_arcmin``
        attribute. Not through the ray-traced eye, which has its line of sight already.
    **scene_params
        Values for the scene's ``<default>`` parameters (e.g. ``distance_m=2``).

    Returns
    -------
    RenderResult
        The layers as arrays, targets, the colour's estimated noise (``noise``, also in the
        ``vrr.noise_psnr_db`` attribute) and the written path.

    Raises
    ------
    ValueError
        For bad sizes, pitch, spp, layers, overscan, unknown scene parameters, layers
        combined with the eye sensor, an output that is not ``.exr``, or work beyond the
        machine (:func:`check_render_work`: refused before Mitsuba allocates anything).
    """
    from vrr.render.variant import use_variant

    if out is not None:
        check_output(out, (".exr",))
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    view_shift = None if view_shift_arcmin is None else view_shift_pair(view_shift_arcmin)
    if spp is None and noise_db is None:
        noise_db = DEFAULT_NOISE_DB
    if noise_db is not None:
        noise_db = positive(noise_db, "noise_db")
        max_spp = integer(max_spp, "max_spp", minimum=2)
        spp = integer(NOISE_PILOT_SPP if spp is None else spp, "spp", minimum=2)
        if spp > max_spp:
            raise ValueError(f"spp ({spp}) must be <= max_spp ({max_spp}) with noise_db")
    else:
        spp = integer(spp, "spp", minimum=1)
    most_spp = spp if noise_db is None else max_spp
    layers = integer(layers, "layers", minimum=1)
    auto_overscan = isinstance(overscan_px, str)
    if auto_overscan:
        if overscan_px != "auto":
            raise ValueError(f"overscan_px must be an integer >= 0 or 'auto', got {overscan_px!r}")
        max_pupil = positive(max_pupil_diameter_mm, "max_pupil_diameter_mm")
    else:
        overscan_px = integer(overscan_px, "overscan_px", minimum=0)
        if width is not None and height is not None:  # refuse before loading anything
            check_render_work(integer(width, "width", minimum=1),
                              integer(height, "height", minimum=1), overscan_px, layers, most_spp,
                              noise_target=noise_db is not None)
    variant_name = use_variant(variant)
    import mitsuba as mi

    loaded = load_scene(scene, **scene_params)
    given = dict(eye=eye, pupil_diameter_mm=pupil_diameter_mm, focus_distance_m=focus_distance_m,
                 stiles_crawford_rho=stiles_crawford_rho, chromatic=chromatic)
    if all(value is None for value in given.values()):
        given.update(_scene_eye(loaded))
        if given["focus_distance_m"] is not None and layers > 1:
            raise ValueError("the scene's sensor is vrr_eye, and layers > 1 needs the pinhole "
                             "sensor: give the scene a perspective sensor to peel layers")
        if scatter is not None and "scatter" in given:
            given["scatter"] = scatter
    else:
        given["scatter"] = scatter
    eye_options = _eye_options(**given, layers=layers)
    if scatter and eye_options is None:
        raise ValueError("scatter=True needs the ray-traced eye: give focus_distance_m and an eye "
                         "with age_years or straylight_log_s")
    from vrr.render.denoise import denoise_note

    denoiser = denoise_note(denoise, through_eye=eye_options is not None, layers=layers)
    pose, (film_w, film_h), near_clip = camera.pose(loaded)
    if view_shift is not None:
        if eye_options is not None:
            raise ValueError("view_shift_arcmin is for a pinhole render; the ray-traced eye "
                             "has its own line of sight")
        pose = camera.shifted_view_pose(pose, view_shift)
    frame_w = integer(film_w if width is None else width, "width", minimum=1)
    frame_h = integer(film_h if height is None else height, "height", minimum=1)
    margin_note = None
    if auto_overscan and eye_options is not None:
        overscan_px, margin_note = 0, "auto: 0 px (the ray-traced eye sees beyond the frame)"
    elif auto_overscan:
        plan = auto_margin(loaded, pose, frame_w, frame_h, pitch, near_clip,
                           max_pupil_diameter_mm=max_pupil, stacklevel=2)
        overscan_px, margin_note = plan.overscan_px, plan.describe()
    check_render_work(frame_w, frame_h, overscan_px, layers, most_spp,
                      noise_target=noise_db is not None)
    full_w, full_h = frame_w + 2 * overscan_px, frame_h + 2 * overscan_px
    fov_x = camera.fov_x_for_pitch_deg(full_w, pitch)
    if fov_x >= 179.0:
        raise ValueError(
            f"width {full_w} px at pitch_arcmin {pitch:g} needs a {fov_x:.0f}° field; at most 179°"
        )
    pinhole = mi.load_dict(camera.sensor_dict(pose, full_w, full_h, fov_x, near_clip, spp, None))
    sampler_name = scene_sampler(scene, loaded, sampler, eye=eye_options is not None)
    # "sobol" draws pixel x pupil itself; the sensor's ldsampler serves the integrator
    mitsuba_sampler = DEFAULT_SAMPLER if SAMPLERS[sampler_name] is None else sampler_name
    sensor = _eye_sensor(camera.sensor_dict(pose, full_w, full_h, fov_x, near_clip, spp,
                                            eye_options, mitsuba_sampler))
    if SAMPLERS[sampler_name] is None:
        from vrr.render.pixel_pupil import render_colour_sobol as render_colour
    else:
        render_colour = camera.render_colour
    base = loaded.integrator() or mi.load_dict({"type": "path"})
    from vrr.render.plugins import plugin_class

    peel_class = plugin_class("vrr_peel")

    frame = (slice(overscan_px, overscan_px + frame_h), slice(overscan_px, overscan_px + frame_w))
    halves = render_colour(loaded, sensor, base, spp, seed, progress)
    if noise_db is not None:
        _render_to_noise(halves, noise_db, max_spp, frame,
                         lambda more: render_colour(loaded, sensor, base, more, seed, progress,
                                                    halves))
    spp, noise = halves.spp, halves.estimate(frame)
    colours = [halves.mean()]
    if denoiser is not None:
        from vrr.render.denoise import denoise_colour, render_aovs

        colours[0] = denoise_colour(colours[0], *render_aovs(loaded, sensor, seed))
    for k in range(1, layers):
        integrator = camera.load_quietly({"type": "vrr_peel", "skip": k, "inner": base})
        colours.append(render_colour(loaded, sensor, integrator, spp, seed + 7919 * k,
                                     progress).mean())
    depths = camera.depth_layers(loaded, pinhole, pose, full_w, full_h, layers, peel_class)
    found = _targets_of(loaded, pose)
    sensor_text = _sensor_text(eye_options)
    attributes = {
        "vrr.targets": format_targets(found),
        "vrr.pitch_arcmin": repr(pitch),
        "vrr.variant": variant_name,
        "vrr.spp": str(spp),
        "vrr.sampler": sampler_name,
        "vrr.sensor": sensor_text,
        "vrr.scene": str(scene) if not isinstance(scene, Mapping) else "<dict>",
    }
    if margin_note is not None:
        attributes["vrr.overscan"] = margin_note
    if view_shift is not None:
        attributes[VIEW_SHIFT_ATTRIBUTE] = format_view_shift(view_shift)
    if denoiser is not None:
        attributes["vrr.denoised"] = denoiser
    glare = getattr(sensor, "glare", None)  # the ray-traced eye's sampled scatter
    if eye_options is not None:
        attributes["vrr.scatter"] = "none" if glare is None else (
            f"CIE 146 glare spread, log s {glare.straylight_log_s:.2f}, scattered fraction "
            f"{glare.scattered_fraction:.3f} (sampled by the ray-traced eye)")
    if not isinstance(scene, Mapping):  # a scene in physical units says so (night-road)
        units = {**scene_defaults(scene_path(scene)), **scene_params}.get("units")
        if units:
            attributes["vrr.units"] = str(units)
    if noise is not None:
        attributes["vrr.noise_psnr_db"] = f"{noise.psnr_db:.2f}"
        attributes["vrr.noise_rms"] = f"{noise.rms:.4g}"
    result = RenderResult(
        layers=list(zip(colours, depths, strict=True)), overscan_px=int(overscan_px),
        pitch_arcmin=pitch,
        targets=found, variant=variant_name, attributes=attributes, noise=noise,
    )
    if out is not None:
        result.path = write_exr(out, colours[0], depths[0], layers=result.layers[1:],
                                overscan_px=overscan_px, attributes=attributes)
    return result
