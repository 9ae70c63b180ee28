"""The README gallery: a few small images copied from the figures, with a manifest of their bytes.

``python -m vrr.figures.gallery`` (``make gallery``) makes the figures the gallery draws from
at the small size and seed 0, copies the chosen panels into ``assets/gallery/`` and writes
``MANIFEST.json`` (each file's SHA-256 and size, and what made it: vrr's version, the size, the
seed and Mitsuba's variant). ``--check`` makes them again in a scratch folder and compares the
bytes with the committed ones.

Same seed, same bytes — on the same Mitsuba variant: ``llvm_ad_rgb`` and ``scalar_rgb`` draw
different random samples, and a different Pillow/zlib may compress the same pixels into other
bytes. The manifest says which variant made the committed files, so a mismatch can be told
apart from a change in vrr.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from vrr.io.atomic import atomic_path

__all__ = ["GalleryImage", "GALLERY", "MAX_BYTES", "write_gallery", "check_gallery", "main"]

#: Largest gallery file, bytes (the README's images stay small).
MAX_BYTES = 200_000


@dataclass(frozen=True)
class GalleryImage:
    """One gallery file: its name, the figure and panel it is copied from."""

    name: str
    figure: str
    panel: str


GALLERY = (
    GalleryImage("road_emmetrope_20-640.png", "road", "road/emmetrope_3mm_20-640.png"),
    GalleryImage("road_lasik-night_20-640.png", "road", "road/lasik-night_7mm_20-640.png"),
    GalleryImage("cubes_astigmatic_green.png", "cubes", "cubes/astigmatic_5mm_green.png"),
    GalleryImage("myope_uncorrected_20-40.png", "before-after", "before-after/uncorrected.png"),
)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_gallery(
    folder: str | Path,
    *,
    size: str = "small",
    seed: int = 0,
    work: str | Path | None = None,
    images: tuple[GalleryImage, ...] = GALLERY,
    stream="stderr",
) -> list[Path]:
    """Make the gallery's figures (in ``work``, default ``out/gallery``) and copy its images.

    ``images`` picks a subset (the tests check determinism on one).

    Raises
    ------
    ValueError
        If an image is larger than :data:`MAX_BYTES` (nothing is copied then).
    """
    from vrr import __version__
    from vrr.figures.registry import make_figures
    from vrr.io.exr import read_exr_attributes

    target = Path(folder)
    scratch = Path(work) if work is not None else Path("out") / "gallery"
    figures = list(dict.fromkeys(image.figure for image in images))
    make_figures(figures, scratch, size=size, seed=seed, stream=stream)
    sources = {image.name: scratch / image.panel for image in images}
    too_big = {name: p.stat().st_size for name, p in sources.items()
               if p.stat().st_size > MAX_BYTES}
    if too_big:
        raise ValueError(f"gallery images must be at most {MAX_BYTES} bytes; got {too_big}")
    target.mkdir(parents=True, exist_ok=True)
    written = []
    for name, source in sources.items():
        with atomic_path(target / name) as temp:
            shutil.copyfile(source, temp)
        written.append(target / name)
    renders = sorted((scratch / ".cache" / "renders").glob("road-*.exr"))
    variant = read_exr_attributes(renders[0]).get("vrr.variant", "?") if renders else "?"
    manifest = {
        "made_by": "python -m vrr.figures.gallery",
        "vrr": __version__, "size": size, "seed": seed, "mitsuba_variant": variant,
        "files": {p.name: {"sha256": _sha256(p), "bytes": p.stat().st_size} for p in written},
    }
    with atomic_path(target / "MANIFEST.json") as temp:
        temp.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return written


def check_gallery(folder: str | Path, *, stream="stderr") -> list[str]:
    """Regenerate the gallery at the manifest's size and seed; the names whose bytes differ."""
    target = Path(folder)
    manifest = json.loads((target / "MANIFEST.json").read_text())
    with tempfile.TemporaryDirectory(prefix="vrr-gallery-") as scratch:
        fresh = write_gallery(Path(scratch) / "gallery", size=manifest["size"],
                              seed=manifest["seed"], work=Path(scratch) / "work", stream=stream)
        return [p.name for p in fresh if p.read_bytes() != (target / p.name).read_bytes()]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vrr.figures.gallery",
                                     description="Regenerate (or --check) the README gallery.")
    parser.add_argument("--out", default="assets/gallery", help="gallery folder")
    parser.add_argument("--size", default="small", help="figure size (default small)")
    parser.add_argument("--work", default="out/gallery",
                        help="folder the figures are made in, with their cache (default "
                             "out/gallery; out/demo reuses make demo's renders and PSFs)")
    parser.add_argument("--check", action="store_true",
                        help="regenerate in a scratch folder and compare bytes")
    args = parser.parse_args(argv)
    if args.check:
        different = check_gallery(args.out)
        print("gallery: byte-identical" if not different else f"gallery differs: {different}")
        return 1 if different else 0
    for path in write_gallery(args.out, size=args.size, work=args.work):
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
