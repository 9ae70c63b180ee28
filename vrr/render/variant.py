"""Choosing Mitsuba's variant: ``llvm_ad_rgb`` when it works here, else ``scalar_rgb``.

Why a subprocess probe
----------------------
Dr.Jit's LLVM backend loads the newest ``libLLVM*.so*`` it finds (or ``DRJIT_LIBLLVM_PATH``).
With LLVM 15 or 16 the first kernel aborts the *whole process* ("Cannot select: fminimum"),
which no ``try`` can catch. So :func:`probe_llvm` renders a tiny scene in a child process and
only its exit status is trusted. The answer is cached in a small JSON file under the user cache
folder (``$VRR_CACHE_DIR`` or ``$XDG_CACHE_HOME/vrr`` or ``~/.cache/vrr``), keyed by the
Mitsuba version and the libLLVM that would be loaded, so the probe runs once per setup.

``VRR_FORCE_PROBE_FAIL=1`` makes the probe fail (for testing the fallback); it is not cached.
"""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys
import warnings
from importlib import metadata
from pathlib import Path

__all__ = ["use_variant", "probe_llvm", "preferred_variant", "VARIANTS", "PREFERRED", "FALLBACK"]

PREFERRED = "llvm_ad_rgb"
FALLBACK = "scalar_rgb"
#: Variants vrr's plugins are written for (RGB; the eye sensor needs no spectral sampling).
VARIANTS = (PREFERRED, FALLBACK)

_LIB_DIRS = (
    "/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib",
    "/usr/local/lib", "/opt/homebrew/lib",
)

# The child renders one small kernel through the LLVM backend: enough to reach code generation,
# which is where a bad libLLVM aborts.
_PROBE_CODE = """
import mitsuba as mi
mi.set_variant("llvm_ad_rgb")
scene = mi.load_dict({"type": "scene", "sphere": {"type": "sphere"}, "integrator": {"type": "path"},
    "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 4, "height": 4}}})
image = mi.render(scene, spp=1)
import drjit as dr
dr.eval(dr.minimum(image.array, 1.0))
print("ok", float(dr.sum(image.array)[0]) >= 0)
"""


def _cache_file() -> Path:
    root = os.environ.get("VRR_CACHE_DIR")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        root = str(Path(xdg) / "vrr")
    return Path(root) / "mitsuba_variant.json"


def _libllvm() -> str:
    """The libLLVM Dr.Jit would load (its own rule: the env var, else the newest found)."""
    explicit = os.environ.get("DRJIT_LIBLLVM_PATH")
    if explicit:
        return explicit
    found = []
    for folder in _LIB_DIRS:
        found += glob.glob(os.path.join(folder, "libLLVM*.so*"))
    found += glob.glob("/opt/homebrew/opt/llvm/lib/libLLVM.dylib")
    return max(found, key=_version_key) if found else ""


def _version_key(path: str) -> tuple[int, ...]:
    digits = "".join(ch if ch.isdigit() else " " for ch in os.path.basename(path))
    return tuple(int(part) for part in digits.split()) or (0,)


def _cache_key() -> str:
    try:
        version = metadata.version("mitsuba")
    except metadata.PackageNotFoundError:  # pragma: no cover - mitsuba is a dependency
        version = "unknown"
    return f"mitsuba={version};libllvm={_libllvm()}"


def probe_llvm(*, use_cache: bool = True, timeout_s: float = 120.0) -> bool:
    """Whether ``llvm_ad_rgb`` renders in this environment, tested in a child process.

    The result is cached (see the module notes); ``use_cache=False`` re-probes.
    ``VRR_FORCE_PROBE_FAIL=1`` forces ``False`` without touching the cache.
    """
    if os.environ.get("VRR_FORCE_PROBE_FAIL", "") not in ("", "0"):
        return False
    key = _cache_key()
    cache = _cache_file()
    if use_cache:
        try:
            stored = json.loads(cache.read_text())
            if stored.get("key") == key:
                return bool(stored["llvm_ok"])
        except (OSError, ValueError, KeyError, AttributeError):
            pass
    try:
        result = subprocess.run(
            [sys.executable, "-c", _PROBE_CODE],
            capture_output=True, text=True, timeout=timeout_s, check=False,
        )
        ok = result.returncode == 0 and "ok True" in result.stdout
    except (OSError, subprocess.TimeoutExpired):
        ok = False
    try:
        cache.parent.mkdir(parents=True, exist_ok=True)
        temp = cache.with_suffix(f".{os.getpid()}.tmp")
        temp.write_text(json.dumps({"key": key, "llvm_ok": ok}))
        os.replace(temp, cache)
    except OSError:
        pass  # an unwritable cache only costs a re-probe next time
    return ok


def preferred_variant() -> str:
    """``llvm_ad_rgb`` if the probe passes, else ``scalar_rgb`` (with a warning)."""
    if probe_llvm():
        return PREFERRED
    warnings.warn(
        f"Mitsuba variant {PREFERRED!r} does not work here (libLLVM {_libllvm() or 'not found'}); "
        f"falling back to {FALLBACK!r}, which renders 2.5-4x slower. Install libLLVM >= 17 or "
        "point DRJIT_LIBLLVM_PATH at one.",
        RuntimeWarning,
        stacklevel=3,
    )
    return FALLBACK


def use_variant(name: str = "auto") -> str:
    """Set Mitsuba's variant, register vrr's plugins, and return the variant's name.

    Parameters
    ----------
    name : {"auto", "llvm_ad_rgb", "scalar_rgb"}
        ``"auto"`` probes once (cached) and prefers ``llvm_ad_rgb``.

    Raises
    ------
    ValueError
        For any other name.
    """
    if name == "auto":
        name = preferred_variant()
    if name not in VARIANTS:
        raise ValueError(f"variant must be 'auto' or one of {VARIANTS}, got {name!r}")
    import mitsuba as mi

    if mi.variant() != name:
        mi.set_variant(name)
    from vrr.render import plugins

    plugins.register()
    return name
