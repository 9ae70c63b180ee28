"""Coverage-guided fuzzing of vrr's file readers, and the contract every reader keeps.

Readers (:data:`READERS`): ``exr`` (:func:`vrr.io.exr.read_layers`), ``eye-toml`` and
``eye-csv`` (:func:`vrr.optics.eyefile.read_eye_file`), ``slope-csv``
(:func:`vrr.shack_hartmann.slope_files.read_slopes_csv`), ``spot-image``
(:func:`vrr.shack_hartmann.images.read_spot_image`). The contract (:func:`check`): on any
bytes a reader returns finite-or-inf numbers without NaN, or raises one of the documented
errors (:data:`DOCUMENTED`, ``ValueError``, which includes vrr's memory refusal); anything
else (another exception, a crash, a hang) is a bug. The property tests (``tests/test_fuzz.py``,
hypothesis) and the fuzzer run the same :func:`check`.

Run (atheris is not a vrr dependency: ``pip install atheris``)::

    python -m vrr.fuzz exr -atheris_runs=100000

Any libFuzzer option may follow (``-max_len=65536``, ``-timeout=10``, a corpus folder); the
valid seed files of :func:`seeds` are the starting corpus. The memory budget is set to
:data:`FUZZ_MEMORY_GB` GiB (``VRR_MEMORY_GB``) so a mutated header that claims a huge image is
refused rather than allocated. At the end one line gives the inputs tried and the crashes
found (libFuzzer stops at the first crash and saves the input as ``crash-*``).
"""

from __future__ import annotations

import atexit
import functools
import os
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["READERS", "DOCUMENTED", "FUZZ_MEMORY_GB", "Reader", "check", "seeds", "main"]

#: The exceptions a reader may raise on bad bytes (vrr's MemoryBudgetError is a ValueError).
DOCUMENTED = (ValueError,)
#: Memory budget while fuzzing, GiB: far above any seed, far below a mutated header's claim.
FUZZ_MEMORY_GB = 0.25


@dataclass(frozen=True)
class Reader:
    """A file reader under test: the suffix its files carry and how to call it."""

    suffix: str
    read: Callable[[Path], object]


def _read_exr(path: Path):
    from vrr.io.exr import read_layers

    return read_layers(path, uncovered="fill", depth_scale=None, pitch_arcmin=0.5)


def _read_eye(path: Path):
    from vrr.optics.eyefile import read_eye_file

    eye = read_eye_file(path)
    return eye.wavefront.coefficients_um, eye.pupil_diameter_mm


def _read_slopes(path: Path):
    from vrr.shack_hartmann.slope_files import read_slopes_csv

    return [v for v in read_slopes_csv(path) if v is not None]


def _read_spots(path: Path):
    from vrr.shack_hartmann.images import read_spot_image

    return read_spot_image(path)


READERS = {
    "exr": Reader(".exr", _read_exr),
    "eye-toml": Reader(".toml", _read_eye),
    "eye-csv": Reader(".csv", _read_eye),
    "slope-csv": Reader(".csv", _read_slopes),
    "spot-image": Reader(".png", _read_spots),
}


def _numbers(value) -> list[np.ndarray]:
    if isinstance(value, (list, tuple)):
        return [a for item in value for a in _numbers(item)]
    if isinstance(value, (int, float, np.ndarray, np.generic)):
        return [np.asarray(value)]
    return []


def check(reader: str, data: bytes, folder: str | os.PathLike[str]) -> None:
    """Feed ``data`` to ``reader`` as a file in ``folder``; raise only on a broken contract.

    Raises
    ------
    AssertionError
        If the result holds NaN.
    Exception
        Whatever undocumented exception the reader raised (a bug).
    """
    spec = READERS[reader]
    path = Path(folder) / f"input{spec.suffix}"
    path.write_bytes(data)
    try:
        result = spec.read(path)
    except DOCUMENTED:
        return
    for array in _numbers(result):
        if array.dtype.kind in "fc" and np.isnan(array).any():
            raise AssertionError(f"{reader}: the result holds NaN")


@functools.cache
def seeds(reader: str) -> tuple[bytes, ...]:
    """Valid files for ``reader`` (the fuzzer's corpus, the property tests' starting points)."""
    with tempfile.TemporaryDirectory() as folder:
        return tuple(path.read_bytes() for path in _write_seeds(reader, Path(folder)))


def _write_seeds(reader: str, folder: Path) -> list[Path]:
    rng = np.random.default_rng(14)
    if reader == "exr":
        import OpenEXR

        from vrr.io.exr_write import write_exr

        rgb = rng.uniform(0, 4, (6, 8, 3)).astype(np.float32)
        depth = rng.uniform(0.2, 9, (6, 8)).astype(np.float32)
        depth[0, 0] = np.inf
        plain = write_exr(folder / "plain.exr", rgb, depth, layers=[(rgb, depth * 2)],
                          overscan_px=1, attributes={"vrr.pitch_arcmin": "0.5"})
        blender = folder / "blender.exr"
        channels = {f"ViewLayer.Combined.{c}": rgb[..., k].astype(np.float16)
                    for k, c in enumerate("RGB")}
        channels["ViewLayer.Combined.A"] = np.ones((6, 8), np.float16)
        channels["ViewLayer.Depth.Z"] = np.where(np.isinf(depth), 1e10, depth).astype(np.float32)
        header = {"compression": OpenEXR.RLE_COMPRESSION, "type": OpenEXR.scanlineimage}
        with OpenEXR.File(header, channels) as file:
            file.write(str(blender))
        return [plain, blender]
    if reader == "eye-toml":
        from vrr.resources import presets_dir

        return sorted(presets_dir().glob("*.toml"))[:3]
    if reader == "eye-csv":
        path = folder / "eye.csv"
        path.write_text("# pupil_diameter_mm = 6.0\n# wavelength_nm = 555\nj,coefficient_um\n"
                        "3,0.05\n4,-1.2\n5,0.3\n12,0.04\n", encoding="utf-8")
        return [path]
    if reader == "slope-csv":
        from vrr.shack_hartmann.slope_files import write_slopes_csv

        x, y = rng.uniform(-2, 2, (2, 5))
        path = folder / "slopes.csv"
        write_slopes_csv(path, x, y, 1e-3 * x, -2e-3 * y)
        return [path]
    if reader == "spot-image":
        from vrr.shack_hartmann.images import write_spot_image

        yy, xx = np.mgrid[0:16, 0:16]
        spots = np.exp(-((xx % 8 - 4) ** 2 + (yy % 8 - 4) ** 2) / 2.0)
        write_spot_image(folder / "spots16.png", spots, bits=16)
        write_spot_image(folder / "spots8.png", spots, bits=8)
        return [folder / "spots16.png", folder / "spots8.png"]
    raise ValueError(f"reader must be one of {', '.join(READERS)}, got {reader!r}")


def main(argv: list[str] | None = None) -> int:
    """``python -m vrr.fuzz READER [libFuzzer options]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in READERS:
        print(f"usage: python -m vrr.fuzz {{{','.join(READERS)}}} [libFuzzer options, e.g. "
              f"-atheris_runs=100000]", file=sys.stderr)
        return 2
    reader, options = argv[0], argv[1:]
    try:
        import atheris
    except ImportError:
        print("vrr: error: the fuzzer needs atheris: pip install atheris", file=sys.stderr)
        return 2
    os.environ["VRR_MEMORY_GB"] = str(FUZZ_MEMORY_GB)
    work = tempfile.mkdtemp(prefix=f"vrr-fuzz-{reader}-")
    corpus = Path(work) / "corpus"
    corpus.mkdir()
    for k, data in enumerate(seeds(reader)):
        (corpus / f"seed{k}").write_bytes(data)
    scratch = Path(work) / "scratch"
    scratch.mkdir()
    tried = [0]

    def one_input(data: bytes) -> None:
        tried[0] += 1
        check(reader, data, scratch)

    def summary() -> None:
        # libFuzzer exits through exit() on a crash too, so this line always comes
        print(f"vrr.fuzz {reader}: {tried[0]} inputs tried", file=sys.stderr)

    atexit.register(summary)
    if not any(not o.startswith("-") for o in options):
        options.append(str(corpus))
    if not any(o.startswith("-timeout=") for o in options):
        options.append("-timeout=20")
    seeds(reader)  # imports the reader's modules, so that they are instrumented below
    atheris.instrument_all()  # coverage of vrr's Python code guides the mutations
    atheris.Setup([sys.argv[0], *options], one_input)
    atheris.Fuzz()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

