"""The on-disk PSF cache: default folder, off switch, LRU bound, concurrent writers, vrr cache."""

from __future__ import annotations

import multiprocessing
import os

import numpy as np
import pytest

import vrr
from vrr.cli import main
from vrr.pointspread import cache as disk
from vrr.pointspread import cache_stats, clear_cache, psf, psf_rgb


@pytest.fixture(autouse=True)
def _fresh(monkeypatch: pytest.MonkeyPatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    clear_cache()
    yield
    clear_cache()


def test_on_by_default_in_the_xdg_cache_folder(monkeypatch, tmp_path) -> None:
    monkeypatch.delenv("VRR_PSF_CACHE")
    assert disk.resolve_cache_dir(None) == tmp_path / "xdg" / "vrr" / "psf"
    psf(vrr.Wavefront({12: 0.1}, 3.0), defocus_dpt=0.25)
    assert len(list((tmp_path / "xdg" / "vrr" / "psf").glob("*.npz"))) == 1
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert disk.default_cache_dir() == disk.Path.home() / ".cache" / "vrr" / "psf"


@pytest.mark.parametrize("value", ["off", "", "OFF "])
def test_env_turns_it_off(monkeypatch, value) -> None:
    monkeypatch.setenv("VRR_PSF_CACHE", value)
    assert disk.resolve_cache_dir(None) is None


def test_a_second_process_reads_the_set_from_disk(monkeypatch, tmp_path) -> None:
    monkeypatch.setenv("VRR_PSF_CACHE", str(tmp_path))
    eye = vrr.load_eye("emmetrope")
    first = psf_rgb(eye, defocus_dpt=0.5)
    clear_cache()  # as a new process: nothing in memory
    second, infos = psf_rgb(eye, defocus_dpt=0.5, return_info=True)
    assert np.array_equal(first, second)
    assert all(info.from_cache for channel in infos for info in channel)
    assert cache_stats().disk_hits == 1


def _fill(folder: str, n: int, seed: int) -> None:
    cache = disk.PSFCache()
    rng = np.random.default_rng(seed)
    for k in range(n):
        key = f"{k % 7:064x}"  # the writers share keys: same entry written concurrently
        cache.put(key, np.full((21, 21), float(k % 7)) + 0 * rng.random(), {"k": k % 7},
                  disk.Path(folder))


def test_eviction_keeps_the_folder_under_its_bound_least_recent_first(
    monkeypatch, tmp_path
) -> None:
    entry = 8 * 101 * 101
    monkeypatch.setenv("VRR_PSF_CACHE_MB", str(10.5 * entry / 2**20))  # room for ~10 entries
    cache = disk.PSFCache()
    keys = [f"{k:064x}" for k in range(30)]
    for k, key in enumerate(keys):
        cache.put(key, np.full((101, 101), float(k)), {}, tmp_path)
        os.utime(tmp_path / f"{key}.npz", (1e9 + k, 1e9 + k))  # strictly ordered ages
        if k == 3:
            cache.get(keys[0], None)  # memory only: does not refresh the disk entry
    usage = disk.disk_usage(tmp_path)
    assert usage.bytes <= disk.limit_bytes()
    names = {path.name for path in tmp_path.glob("*.npz")}
    assert f"{keys[-1]}.npz" in names and f"{keys[0]}.npz" not in names
    # a read refreshes an entry: it survives the next eviction, older ones go
    survivor = min(names)[:64]
    fresh = disk.PSFCache()
    assert fresh.get(survivor, tmp_path) is not None
    disk.evict(tmp_path, int(0.5 * disk.limit_bytes()))
    assert (tmp_path / f"{survivor}.npz").exists()


def test_bad_limit_names_the_variable(monkeypatch) -> None:
    monkeypatch.setenv("VRR_PSF_CACHE_MB", "lots")
    with pytest.raises(ValueError, match="VRR_PSF_CACHE_MB"):
        disk.limit_bytes()


def test_concurrent_writers_leave_only_whole_entries(tmp_path) -> None:
    context = multiprocessing.get_context("spawn")
    workers = [context.Process(target=_fill, args=(str(tmp_path), 40, s)) for s in range(3)]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join(120)
        assert worker.exitcode == 0
    files = sorted(tmp_path.glob("*.npz"))
    assert len(files) == 7 and not list(tmp_path.glob(".*"))  # no temporary file left over
    reader = disk.PSFCache()
    for path in files:
        array, info = reader.get(path.stem, tmp_path)
        assert np.all(array == info["k"])


def test_unreadable_entry_is_recomputed(monkeypatch, tmp_path) -> None:
    monkeypatch.setenv("VRR_PSF_CACHE", str(tmp_path))
    wf = vrr.Wavefront({12: 0.1}, 3.0)
    good = psf(wf)
    (path,) = tmp_path.glob("*.npz")
    path.write_bytes(b"truncated")
    clear_cache()
    assert np.array_equal(psf(wf), good)


def test_vrr_cache_info_and_clear(monkeypatch, tmp_path, capsys) -> None:
    monkeypatch.setenv("VRR_PSF_CACHE", str(tmp_path))
    psf(vrr.Wavefront({}, 3.0))
    (tmp_path / "notes.txt").write_text("not ours")
    assert main(["cache", "info"]) == 0
    out = capsys.readouterr().out
    assert str(tmp_path) in out and "entries: 1" in out
    assert main(["cache", "clear"]) == 0
    assert "removed 1" in capsys.readouterr().out
    assert not list(tmp_path.glob("*.npz")) and (tmp_path / "notes.txt").exists()
    monkeypatch.setenv("VRR_PSF_CACHE", "off")
    assert main(["cache", "info"]) == 0 and "off" in capsys.readouterr().out


def test_cache_folder_sets_the_variable_and_restores_it(tmp_path, monkeypatch) -> None:
    from vrr.pointspread.cache import ENV_CACHE_DIR, cache_folder, resolve_cache_dir

    monkeypatch.delenv(ENV_CACHE_DIR, raising=False)
    with cache_folder(tmp_path / "a"):
        assert resolve_cache_dir(None) == tmp_path / "a"
    assert ENV_CACHE_DIR not in os.environ
    monkeypatch.setenv(ENV_CACHE_DIR, "off")
    with cache_folder(tmp_path / "b"):
        assert resolve_cache_dir(None) == tmp_path / "b"
    assert resolve_cache_dir(None) is None
