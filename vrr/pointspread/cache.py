"""PSF cache: an in-memory LRU plus an optional on-disk store, keyed by the request.

The key is :attr:`PSFRequest.key <vrr.pointspread.request.PSFRequest.key>`: every field of the
request (the final wavefront, ρ, pitch, field, method, tolerance, rays, sampling options), vrr's
version and the engine's source, so two calls that would compute the same PSF share one entry,
and nothing else does. Entries are returned as copies, so a caller editing its PSF never
corrupts the cache.

On disk (``cache_dir=`` or the environment variable ``VRR_PSF_CACHE``) each entry is one
``.npz`` file named by the key, written atomically.
"""

from __future__ import annotations

import json
import os
import threading
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ENV_CACHE_DIR", "CacheStats", "PSFCache", "resolve_cache_dir"]

#: Environment variable naming a folder for the on-disk cache.
ENV_CACHE_DIR = "VRR_PSF_CACHE"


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
            if path.is_file():
                try:
                    with np.load(path, allow_pickle=False) as data:
                        array = np.array(data["psf"], dtype=np.float64)
                        info = json.loads(str(data["info"]))
                except (OSError, ValueError, KeyError):
                    array = None  # unreadable entry: recompute and overwrite it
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

            cache_dir.mkdir(parents=True, exist_ok=True)
            with atomic_path(cache_dir / f"{key}.npz") as temp, open(temp, "wb") as handle:
                np.savez(handle, psf=array, info=np.array(json.dumps(info)))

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


def resolve_cache_dir(cache_dir: str | os.PathLike[str] | None) -> Path | None:
    """The on-disk cache folder: the argument, else ``$VRR_PSF_CACHE``, else none."""
    if cache_dir is None:
        env = os.environ.get(ENV_CACHE_DIR, "").strip()
        return Path(env) if env else None
    return Path(cache_dir)
