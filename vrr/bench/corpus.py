"""A seeded corpus of random occlusion scenes for ``vrr bench accuracy`` (issue 22).

Each scene is a textured backdrop and 3-5 objects (cards, boxes, spheres, cylinders and block
letters) at depths 0.25-10 m, placed so that every object overlaps a farther one in view, seen
by a random eye (a preset, a population eye or a synthetic one with astigmatism, coma and
spherical aberration, 3-7 mm pupil) focused on a near object, a far one or between.

Surfaces are emissive (an area emitter with a checker, noise or text texture over a black BSDF,
the integrator seeing emitters directly): a pixel's value is exact radiance, so the only noise of
a render is the sampling of the pixel's area and of the pupil, and no lighting noise counts as
method error. Chromatic aberration is off (the ray-traced truth and the geometric PSFs share one
wavelength).

Scene ``i`` of seed ``S`` is drawn from ``numpy.random.default_rng([S, i])``: it is the same
whatever the number of scenes asked for. Two seed sets are kept apart:

* :data:`DEVELOPMENT_SEED` for developing and tuning the method;
* :data:`REPORT_SEED` for the numbers that are reported, never tuned on.

Geometry: the eye at the origin looking along +z, +y up; world +x is the image's left (the
patient's view, as the bundled scenes). A direction ``(a, b)`` arcmin (``a`` to the image's right,
``b`` up) at depth ``z`` is the world point ``(-z tan a, z tan b, z)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vrr.checks import integer, positive

__all__ = [
    "DEVELOPMENT_SEED", "REPORT_SEED", "NEAREST_M", "FARTHEST_M", "PRESET_EYES", "SHAPES",
    "Texture", "CorpusObject", "EyeSpec", "CorpusScene", "corpus_scene", "corpus",
]

#: Seed of the development set (used to develop and tune the method).
DEVELOPMENT_SEED = 22
#: Seed of the report set: only for reported numbers, never tuned on.
REPORT_SEED = 2026
#: Depth range of the corpus, m.
NEAREST_M, FARTHEST_M = 0.25, 10.0
#: Eye presets the corpus draws from, with the largest pupil each allows (its measured one), mm.
PRESET_EYES = {"astigmatic": 5.0, "keratoconus": 6.0, "typical-6mm": 6.0, "lasik-night": 7.0,
               "presbyope-60": 6.0}
#: Object shapes.
SHAPES = ("card", "box", "sphere", "cylinder", "letter")
_LETTERS = "CDEHKNORSVZ"
_PUPIL_MM = (3.0, 7.0)


@dataclass(frozen=True)
class Texture:
    """An emissive surface's pattern: ``checker``, ``noise`` or ``text`` in two colours."""

    kind: str
    colour0: tuple[float, float, float]
    colour1: tuple[float, float, float]
    scale: float  #: checker squares (or text lines) per unit of the shape's uv
    seed: int  #: noise / text image seed
    text: str = ""


@dataclass(frozen=True)
class CorpusObject:
    """One object: ``shape`` centred at direction ``(x_arcmin, y_arcmin)``, front at ``depth_m``."""

    name: str
    shape: str
    depth_m: float  #: z-depth of its front (nearest point), m
    x_arcmin: float  #: direction of its centre, to the image's right
    y_arcmin: float  #: direction of its centre, up
    size_arcmin: float  #: angular size (width of a card/box/letter, diameter of a sphere/cylinder)
    aspect: float  #: height / width of a card, length / diameter of a cylinder
    angle_deg: float  #: rotation in the image plane (cards, cylinders); turn of a box
    texture: Texture
    letter: str = "E"

    @property
    def size_m(self) -> float:
        return 2.0 * self.depth_m * math.tan(math.radians(self.size_arcmin / 120.0))


@dataclass(frozen=True)
class EyeSpec:
    """A corpus eye: ``kind`` ``preset`` (``name``), ``population`` (Thibos 2002 eye
    ``index`` of ``seed``) or ``synthetic`` (``coefficients_um``, OSA/ANSI ``j``)."""

    kind: str
    pupil_diameter_mm: float
    name: str = ""
    seed: int = 0
    index: int = 0
    coefficients_um: tuple[tuple[int, float], ...] = ()

    def eye(self):
        """The :class:`vrr.Eye`: ideal focusing, chromatic aberration off."""
        import dataclasses

        from vrr.optics.eye import Eye
        from vrr.optics.eyefile import load_eye
        from vrr.optics.population import sample_population
        from vrr.optics.wavefront import Wavefront

        pupil = self.pupil_diameter_mm
        if self.kind == "preset":
            eye = load_eye(self.name, pupil_diameter_mm=pupil)
            return dataclasses.replace(eye, focusing="ideal", chromatic="none")
        if self.kind == "population":
            wavefront = sample_population(self.index + 1, seed=self.seed,
                                          pupil_diameter_mm=pupil)[self.index]
            name = f"thibos2002 seed {self.seed} eye {self.index}"
        else:
            wavefront = Wavefront(dict(self.coefficients_um), pupil)
            name = "synthetic"
        return Eye(wavefront, focusing="ideal", chromatic="none", name=name)

    def describe(self) -> str:
        if self.kind == "preset":
            return f"{self.name} {self.pupil_diameter_mm:.1f} mm"
        if self.kind == "population":
            return f"population #{self.index} {self.pupil_diameter_mm:.1f} mm"
        terms = " ".join(f"c{j}={c:+.2f}" for j, c in self.coefficients_um)
        return f"synthetic {self.pupil_diameter_mm:.1f} mm {terms}"


@dataclass(frozen=True)
class CorpusScene:
    """One corpus scene: objects, eye and focus; :meth:`write` makes its Mitsuba XML."""

    seed: int
    index: int
    width: int
    height: int
    pitch_arcmin: float
    backdrop: CorpusObject
    objects: tuple[CorpusObject, ...]
    eye_spec: EyeSpec
    focus: str  #: "near", "far" or "between"
    focus_distance_m: float

    @property
    def name(self) -> str:
        return f"s{self.seed}-{self.index:03d}"

    def describe(self) -> str:
        shapes = ",".join(f"{o.shape}@{o.depth_m:.2f}" for o in self.objects)
        return (f"{self.name}: {shapes} over backdrop@{self.backdrop.depth_m:.2f}; "
                f"eye {self.eye_spec.describe()}; focus {self.focus} {self.focus_distance_m:.3f} m")

    def write(self, folder: str | Path) -> Path:
        """Write ``<name>.xml`` and its texture images into ``folder``; returns the XML path."""
        from vrr.bench.corpus_xml import scene_xml, write_textures

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        write_textures(self, folder)
        path = folder / f"{self.name}.xml"
        text = scene_xml(self)
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
        return path


# ------------------------------------------------------------------------------ drawing
def _log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return float(math.exp(rng.uniform(math.log(low), math.log(high))))


def _colour(rng: np.random.Generator, bright: bool) -> tuple[float, float, float]:
    base = rng.uniform(0.55, 0.95) if bright else rng.uniform(0.04, 0.3)
    tint = rng.uniform(0.6, 1.0, 3)
    return tuple(round(float(base * t), 3) for t in tint)


def _texture(rng: np.random.Generator, seed: int, repeat: float = 1.0) -> Texture:
    kind = str(rng.choice(("checker", "noise", "text")))
    words = ("OCCLUSION", "VRR", "EDGE", "PUPIL", "BLUR", "READ", "NEAR", "FAR")
    text = " ".join(str(w) for w in rng.choice(words, 3))
    return Texture(kind, _colour(rng, True), _colour(rng, False),
                   scale=round(float(rng.uniform(4, 14)) * repeat, 2), seed=seed, text=text)


def _eye_spec(rng: np.random.Generator, seed: int) -> EyeSpec:
    kind = str(rng.choice(("preset", "population", "synthetic")))
    if kind == "preset":
        name = str(rng.choice(sorted(PRESET_EYES)))
        pupil = round(float(rng.uniform(_PUPIL_MM[0], PRESET_EYES[name])), 2)
        return EyeSpec("preset", pupil, name=name)
    if kind == "population":
        pupil = round(float(rng.uniform(_PUPIL_MM[0], 6.0)), 2)
        return EyeSpec("population", pupil, seed=seed, index=int(rng.integers(0, 200)))
    pupil = round(float(rng.uniform(*_PUPIL_MM)), 2)
    # RMS per term at this pupil, µm: astigmatism (j = 3, 5), coma (7, 8), spherical (12)
    scale = (pupil / 6.0) ** 2
    terms = {3: 0.3, 5: 0.3, 7: 0.25, 8: 0.25, 12: 0.15}
    coefficients = tuple((j, round(float(rng.normal(0.0, s * scale)), 4)) for j, s in terms.items())
    return EyeSpec("synthetic", pupil, coefficients_um=coefficients)


def _object(rng, k: int, depth: float, centre: tuple[float, float], seed: int) -> CorpusObject:
    shape = str(rng.choice(SHAPES))
    size = float(rng.uniform(18, 60))
    aspect = float(rng.uniform(0.5, 1.6)) if shape == "card" else float(rng.uniform(2.5, 6.0))
    if shape == "cylinder":
        size = float(rng.uniform(4, 14))  # thin rods: a few px to a few tens of px wide
    return CorpusObject(f"o{k}", shape, round(depth, 4), round(centre[0], 2), round(centre[1], 2),
                        round(size, 2), round(aspect, 3), round(float(rng.uniform(-40, 40)), 1),
                        _texture(rng, seed * 100 + k), letter=str(rng.choice(list(_LETTERS))))


def corpus_scene(seed: int, index: int, *, width: int = 256, height: int = 192,
                 pitch_arcmin: float = 0.5) -> CorpusScene:
    """Scene ``index`` of the corpus of ``seed`` (see the module notes)."""
    seed = integer(seed, "seed", minimum=0)
    index = integer(index, "index", minimum=0)
    width = integer(width, "width", minimum=256)
    height = integer(height, "height", minimum=192)
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    rng = np.random.default_rng([seed, index])
    half_w, half_h = width * pitch / 2.0, height * pitch / 2.0
    far = _log_uniform(rng, 2.0, FARTHEST_M)
    # the backdrop fills the frame and the largest blur beyond it
    backdrop = CorpusObject("backdrop", "card", round(far, 4), 0.0, 0.0, 12.0 * half_w, 1.0, 0.0,
                            _texture(rng, seed * 100 + 99, repeat=4.0))
    count = int(rng.integers(3, 6))
    # depths from far to near, log-uniform below the backdrop, the nearest reaching NEAREST_M
    near = _log_uniform(rng, NEAREST_M, 0.6)
    depths = sorted((_log_uniform(rng, near, far * 0.85) for _ in range(count - 1)),
                    reverse=True) + [near]
    objects: list[CorpusObject] = []
    for k, depth in enumerate(depths):
        if objects:
            # overlap a farther object: the centre within that one's half-size of its centre
            other = objects[int(rng.integers(0, len(objects)))]
            reach = 0.5 * other.size_arcmin
            centre = (other.x_arcmin + rng.uniform(-reach, reach),
                      other.y_arcmin + rng.uniform(-reach, reach))
        else:
            centre = (rng.uniform(-0.5, 0.5) * half_w, rng.uniform(-0.5, 0.5) * half_h)
        centre = (float(np.clip(centre[0], -0.8 * half_w, 0.8 * half_w)),
                  float(np.clip(centre[1], -0.8 * half_h, 0.8 * half_h)))
        objects.append(_object(rng, k, depth, centre, seed * 1000 + index))
    eye = _eye_spec(rng, seed)
    focus = str(rng.choice(("near", "far", "between")))
    if focus == "near":
        distance = near
    elif focus == "far":
        distance = far
    else:
        distance = _log_uniform(rng, near, far)
    return CorpusScene(seed, index, width, height, pitch, backdrop, tuple(objects), eye, focus,
                       round(distance, 4))


def corpus(count: int, *, seed: int, **frame) -> list[CorpusScene]:
    """Scenes ``0 … count − 1`` of ``seed``'s corpus."""
    count = integer(count, "count", minimum=1)
    return [corpus_scene(seed, i, **frame) for i in range(count)]
