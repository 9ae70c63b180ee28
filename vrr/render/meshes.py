"""Meshes for vrr's scenes, built with trimesh into ``vrr/data/meshes/`` by one command.

    python -m vrr.render.meshes            # or: vrr render --make-assets

Letters are unions of boxes (no font or polygon library needed), on a 5 x 5 stroke grid
(stroke = 1/5 of the letter height, the Snellen/Sloan proportion), unit height, centred on
the origin in x and y, facing the viewer: the front face is the plane ``z = 0`` and the letter
extends to ``z = +DEPTH`` (away from a viewer at the origin looking along +z). The letters are
drawn as seen by that viewer, whose image right is world −x (Mitsuba shows camera +x on the
image's left), so glyph coordinates ``(u right, v up)`` become world ``(x = −u, y = v)``.

No textures are needed: the road's dashed lane marks use Mitsuba's procedural
``checkerboard`` texture.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from vrr.resources import meshes_dir

__all__ = ["GLYPHS", "letter_mesh", "make_assets", "DEPTH"]

#: Letter thickness in units of its height.
DEPTH = 0.04

# Glyphs as boxes on the 5 x 5 stroke grid: (u0, v0, u1, v1) in strokes, u to the right,
# v up, origin at the glyph's lower-left. Boxes touch but do not overlap.
GLYPHS: dict[str, list[tuple[int, int, int, int]]] = {
    # tumbling / Snellen E, opening to the right
    "E": [(0, 0, 1, 5), (1, 4, 5, 5), (1, 2, 5, 3), (1, 0, 5, 1)],
    # Sloan-style block letters (rectilinear approximations on the same grid)
    "H": [(0, 0, 1, 5), (4, 0, 5, 5), (1, 2, 4, 3)],
    "Z": [(0, 4, 5, 5), (0, 0, 5, 1), (3, 3, 4, 4), (2, 2, 3, 3), (1, 1, 2, 2)],
    "N": [(0, 0, 1, 5), (4, 0, 5, 5), (1, 3, 2, 4), (2, 2, 3, 3), (3, 1, 4, 2)],
    "O": [(0, 0, 1, 5), (4, 0, 5, 5), (1, 4, 4, 5), (1, 0, 4, 1)],
    "C": [(0, 0, 1, 5), (1, 4, 5, 5), (1, 0, 5, 1)],
    "D": [(0, 0, 1, 5), (1, 4, 4, 5), (1, 0, 4, 1), (4, 1, 5, 4)],
    "K": [(0, 0, 1, 5), (1, 2, 2, 3), (2, 3, 3, 4), (3, 4, 5, 5), (2, 1, 3, 2), (3, 0, 5, 1)],
    "R": [(0, 0, 1, 5), (1, 4, 4, 5), (4, 3, 5, 4), (1, 2, 4, 3), (2, 1, 3, 2), (3, 0, 5, 1)],
    "S": [(0, 4, 5, 5), (0, 3, 1, 4), (0, 2, 5, 3), (4, 1, 5, 2), (0, 0, 5, 1)],
    "V": [(0, 2, 1, 5), (4, 2, 5, 5), (1, 1, 2, 2), (3, 1, 4, 2), (2, 0, 3, 1)],
}


def letter_mesh(letter: str):
    """A ``trimesh.Trimesh`` of one glyph from :data:`GLYPHS` (unit height, see module notes)."""
    import trimesh

    if letter not in GLYPHS:
        raise ValueError(f"letter must be one of {sorted(GLYPHS)}, got {letter!r}")
    parts = []
    for u0, v0, u1, v1 in GLYPHS[letter]:
        # strokes -> unit height centred on the origin; u -> world x = -u
        x0, x1 = sorted((-(u0 / 5.0 - 0.5), -(u1 / 5.0 - 0.5)))
        y0, y1 = v0 / 5.0 - 0.5, v1 / 5.0 - 0.5
        parts.append(trimesh.creation.box(bounds=np.array([[x0, y0, 0.0], [x1, y1, DEPTH]])))
    mesh = trimesh.util.concatenate(parts)
    mesh.fix_normals()
    return mesh


def make_assets(folder: str | Path | None = None, *, letters: str = "".join(GLYPHS)) -> list[Path]:
    """Write ``letter_<X>.ply`` for each letter into ``folder`` (default the package's meshes)."""
    from vrr.io.atomic import atomic_path

    out = Path(folder) if folder is not None else meshes_dir()
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for letter in letters:
        target = out / f"letter_{letter}.ply"
        with atomic_path(target) as temp:
            letter_mesh(letter).export(str(temp), file_type="ply", encoding="binary")
        written.append(target)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m vrr.render.meshes", description="Build vrr's scene meshes with trimesh."
    )
    parser.add_argument("--out", type=Path, default=None,
                        help="folder (default the package's vrr/data/meshes)")
    args = parser.parse_args(argv)
    for path in make_assets(args.out):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
