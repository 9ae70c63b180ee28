"""PSF cache: an in-memory LRU plus an optional on-disk store, keyed by the request.

The key is :attr:`PSFRequest.key <vrr.pointspread.request.PSFRequest.key>`: every field of the
request (the final wavefront, ρ, pitch, field, method, tolerance, rays, sampling options), vrr's
version and the engine's source, so two calls that would compute the same PSF share one entry,
and nothing else does. Entries are returned as copies, so a caller editing its PSF never
corrupts the cache.

On disk each entry is one ``.npz`` file named by the key. The folder is ``cache_dir=``, else
``$VRR_PSF_CACHE``, else the user's cache folder (``$XDG_CACHE_HOME/vrr/psf``, by default
``~/.cache/vrr/psf``); ``VRR_PSF_CACHE=off`` (or empty) turns the disk cache off. It is safe for
several processes at once: an entry is written to a temporary file and renamed into place
(atomic on POSIX and Windows), so a reader sees a whole entry or none; an entry that vanishes
or cannot be read is recomputed. The folder is kept under ``$VRR_PSF_CACHE_MB`` megabytes
(default :data:`DEFAULT_LIMIT_MB`) by least-recently-used eviction: a read touches the entry's
modification time, and after writing a few percent of the limit the writer deletes the oldest
entries until the folder is under 90 % of it. ``vrr cache info`` and ``vrr cache clear``
show and empty it (:func:`disk_usage`, :func:`clear_disk`).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "ENV_CACHE_DIR",
    "ENV_LIMIT_MB",
    "DEFAULT_LIMIT_MB",
    "CacheStats",
    "DiskUsage",
    "PSFCache",
    "resolve_cache_dir",
    "cache_folder",
    "default_cache_dir",
    "user_cache_root",
    "limit_bytes",
    "disk_usage",
    "clear_disk",
    "evict",
]

#: Environment variable naming a folder for the on-disk cache (``off`` or empty: no disk cache).
ENV_CACHE_DIR = "VRR_PSF_CACHE"
#: Environment variable bounding the on-disk cache, megabytes.
ENV_LIMIT_MB = "VRR_PSF_CACHE_MB"
#: Default bound of the on-disk cache, megabytes.
DEFAULT_LIMIT_MB = 2048
#: Cache entries are named by a SHA-256 key; nothing else in the folder is touched.
_ENTRY = re.compile(r"^[0-9a-f]{64}\.npz$")
#: A temporary file older than this (s) is a crashed writer's and may be removed.
_STALE_TEMP_S = 3600.0


@dataclass
class CacheStats:
    """Counters of one cache."""

    hits: int = 0
    disk_hits: int = 0
    misses: int = 0
    entries: int = 0
    bytes: int = 0


class PSFCache:
    """LRU of ``key -> (psf array, info dict)``, bounded by entry count and bytes."""

    def __init__(self, max_entries: int = 2048, max_bytes: int = 1 << 30) -> None:
        self.max_entries = max_entries
        self.max_bytes = max_bytes
        self._items: OrderedDict[str, tuple[np.ndarray, dict[str, Any]]] = OrderedDict()
        self._bytes = 0
        self._written: int | None = None  # None: the first disk write checks the folder
        self._lock = threading.Lock()
        self.stats = CacheStats()

    def get(self, key: str, cache_dir: Path | None) -> tuple[np.ndarray, dict[str, Any]] | None:
        with self._lock:
            item = self._items.get(key)
            if item is not None:
                self._items.move_to_end(key)
                self.stats.hits += 1
                return item[0].copy(), dict(item[1])
        if cache_dir is not None:
            path = cache_dir / f"{key}.npz"
            array = None
            try:
                with np.load(path, allow_pickle=False) as data:
                    array = np.array(data["psf"], dtype=np.float64)
                    info = json.loads(str(data["info"]))
                with contextlib.suppress(OSError):
                    os.utime(path)  # least recently used = oldest modification time
            except (OSError, ValueError, KeyError, EOFError):
                array = None  # missing, evicted meanwhile or unreadable: recompute it
            if array is not None:
                self._store(key, array, info)
                with self._lock:
                    self.stats.disk_hits += 1
                return array.copy(), dict(info)
        with self._lock:
            self.stats.misses += 1
        return None

    def put(
        self, key: str, array: np.ndarray, info: dict[str, Any], cache_dir: Path | None
    ) -> None:
        self._store(key, array.copy(), dict(info))
        if cache_dir is not None:
            from vrr.io.atomic import atomic_path

            try:
                cache_dir.mkdir(parents=True, exist_ok=True)
                with atomic_path(cache_dir / f"{key}.npz") as temp, open(temp, "wb") as handle:
                    np.savez(handle, psf=array, info=np.array(json.dumps(info)))
            except OSError as exc:  # a full or read-only disk costs speed, never a result
                import logging

                logging.getLogger("vrr.psf").warning(
                    "psf cache: cannot write %s: %s", cache_dir, exc)
                return
            limit = limit_bytes()
            with self._lock:
                written = (self._written or 0) + array.nbytes
                due = self._written is None or written >= 0.05 * limit
                self._written = 0 if due else written
            if due:
                evict(cache_dir, limit)

    def _store(self, key: str, array: np.ndarray, info: dict[str, Any]) -> None:
        array.flags.writeable = False
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self._bytes -= old[0].nbytes
            self._items[key] = (array, info)
            self._bytes += array.nbytes
            while self._items and (
                len(self._items) > self.max_entries or self._bytes > self.max_bytes
            ):
                _, (dropped, _) = self._items.popitem(last=False)
                self._bytes -= dropped.nbytes
            self.stats.entries = len(self._items)
            self.stats.bytes = self._bytes

    def clear(self) -> None:
        """Empty the in-memory cache and reset the counters (disk files are left alone)."""
        with self._lock:
            self._items.clear()
            self._bytes = 0
            self.stats = CacheStats()


def user_cache_root() -> Path:
    """vrr's folder in the user's cache: ``$XDG_CACHE_HOME/vrr`` (``~/.cache/vrr``)."""
    base = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(base) if base else Path.home() / ".cache") / "vrr"


def default_cache_dir() -> Path:
    """The user's PSF cache folder: ``$XDG_CACHE_HOME/vrr/psf`` (``~/.cache/vrr/psf``)."""
    return user_cache_root() / "psf"


def resolve_cache_dir(cache_dir: str | os.PathLike[str] | None) -> Path | None:
    """The on-disk cache folder: the argument, else ``$VRR_PSF_CACHE``, else the default.

    ``None`` when ``$VRR_PSF_CACHE`` is ``off`` or empty (no disk cache).
    """
    if cache_dir is not None:
        return Path(cache_dir)
    env = os.environ.get(ENV_CACHE_DIR)
    if env is None:
        return default_cache_dir()
    env = env.strip()
    return None if env.lower() in ("", "off") else Path(env)


@contextlib.contextmanager
def cache_folder(folder: str | os.PathLike[str]):
    """Within the block, ``$VRR_PSF_CACHE`` names ``folder`` (child processes inherit it); the
    variable is restored, or removed, after."""
    before = os.environ.get(ENV_CACHE_DIR)
    os.environ[ENV_CACHE_DIR] = str(folder)
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(ENV_CACHE_DIR, None)
        else:
            os.environ[ENV_CACHE_DIR] = before


def limit_bytes() -> int:
    """The on-disk cache's bound: ``$VRR_PSF_CACHE_MB`` megabytes, else the default."""
    text = os.environ.get(ENV_LIMIT_MB, "").strip()
    if not text:
        return DEFAULT_LIMIT_MB << 20
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0.0:
        raise ValueError(f"{ENV_LIMIT_MB} must be a number of megabytes > 0, got {text!r}")
    return int(value * (1 << 20))


@dataclass(frozen=True)
class DiskUsage:
    """What the on-disk cache folder holds."""

    folder: Path
    entries: int
    bytes: int
    limit_bytes: int


def _entries(folder: Path) -> list[tuple[float, int, Path]]:
    """``(mtime, size, path)`` of every cache entry in ``folder`` (none if it does not exist)."""
    found = []
    try:
        scan = list(os.scandir(folder))
    except FileNotFoundError:
        return []
    now = time.time()
    for entry in scan:
        try:
            stat = entry.stat()
        except FileNotFoundError:
            continue  # removed by another process meanwhile
        if _ENTRY.match(entry.name):
            found.append((stat.st_mtime, stat.st_size, Path(entry.path)))
        elif (
            entry.name.startswith(".") and ".tmp" in entry.name
            and now - stat.st_mtime > _STALE_TEMP_S  # a crashed writer's temporary file
        ):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
    return found


def evict(folder: Path, limit: int) -> int:
    """Delete the least recently used entries until ``folder`` is under 90 % of ``limit``.

    Returns the number of entries deleted. Safe against other processes deleting the same
    files at the same time.
    """
    entries = sorted(_entries(folder))
    total = sum(size for _, size, _ in entries)
    removed = 0
    for _, size, path in entries:
        if total <= 0.9 * limit:
            break
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
            removed += 1
        total -= size
    return removed


def disk_usage(cache_dir: str | os.PathLike[str] | None = None) -> DiskUsage | None:
    """Entries and bytes of the on-disk cache (``None`` when the disk cache is off)."""
    folder = resolve_cache_dir(cache_dir)
    if folder is None:
        return None
    entries = _entries(folder)
    return DiskUsage(folder, len(entries), sum(size for _, size, _ in entries), limit_bytes())


def clear_disk(cache_dir: str | os.PathLike[str] | None = None) -> int:
    """Delete every entry of the on-disk cache; the number deleted (0 when it is off)."""
    folder = resolve_cache_dir(cache_dir)
    if folder is None:
        return 0
    removed = 0
    for _, _, path in _entries(folder):
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
            removed += 1
    return removed
