"""The committed README gallery: small files, bytes as the manifest says, each in the README.

A regeneration is compared byte for byte by ``make gallery-check`` (minutes at the small size,
and only meaningful on the manifest's Mitsuba variant); ``tests/figures/test_figures.py`` checks
that a regeneration at the same seed gives the same bytes.
"""

from __future__ import annotations

import hashlib
import json

from vrr.figures.gallery import GALLERY, MAX_BYTES


def test_the_committed_gallery_matches_its_manifest(repo_root):
    folder = repo_root / "assets" / "gallery"
    manifest = json.loads((folder / "MANIFEST.json").read_text())
    assert sorted(manifest["files"]) == sorted(image.name for image in GALLERY)
    assert manifest["size"] == "small" and manifest["seed"] == 0
    for name, entry in manifest["files"].items():
        data = (folder / name).read_bytes()
        assert len(data) == entry["bytes"] <= MAX_BYTES, name
        assert hashlib.sha256(data).hexdigest() == entry["sha256"], name


def test_the_readme_shows_each_image_and_says_how_to_look(repo_root):
    readme = (repo_root / "README.md").read_text(encoding="utf-8")
    for image in GALLERY:
        assert f"(assets/gallery/{image.name})" in readme, image.name
    assert "not neural processing" in readme
    assert "6.7 picture widths" in readme and "0.5′ pixel subtends 0.5′" in readme
    assert "make gallery" in readme
