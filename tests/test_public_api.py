"""The short public API on ``vrr``: discoverable, lazy, free of Mitsuba; old paths say where to
go."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import vrr
from vrr._moved import MOVED


def test_dir_lists_every_public_name_and_each_resolves():
    listed = dir(vrr)
    for name in vrr.__all__:
        assert name in listed, name
        assert getattr(vrr, name) is not None, name
    assert vrr.simulate is importlib.import_module("vrr.layered").simulate
    assert vrr.psf is importlib.import_module("vrr.pointspread").psf


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        vrr.simulat  # noqa: B018


def test_import_vrr_does_not_import_mitsuba_or_the_psf_engine():
    code = (
        "import sys, vrr; vrr.Wavefront({4: 0.1}, 6.0); vrr.load_eye('emmetrope'); "
        "print('mitsuba' in sys.modules, 'drjit' in sys.modules, 'scipy.fft' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.split() == ["False", "False", "False"]


def test_every_old_module_path_names_its_new_home():
    # a fresh interpreter, so nothing of this session's imports is in sys.modules
    code = (
        "import importlib, vrr\n"
        "from vrr._moved import MOVED\n"
        "for old in MOVED:\n"
        "    try:\n"
        "        importlib.import_module(old)\n"
        "    except ModuleNotFoundError as exc:\n"
        "        print(exc)\n"
        "print(callable(vrr.simulate))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    expected = [f"{old} moved in vrr 0.2: use {new}" for old, new in MOVED.items()] + ["True"]
    assert result.stdout.splitlines() == expected
    for new in MOVED.values():  # and each new home exists
        importlib.import_module(new.split()[0])


def test_a_stale_folder_of_an_old_package_does_not_shadow_the_message(tmp_path):
    """An updated 0.1 checkout keeps vrr/simulate/__pycache__: still the clear error, not a
    module."""
    (tmp_path / "vrr" / "simulate" / "__pycache__").mkdir(parents=True)
    code = (
        f"import vrr\nvrr.__path__.append({str(tmp_path / 'vrr')!r})\n"
        "try:\n    import vrr.simulate.core\nexcept ModuleNotFoundError as exc:\n    print(exc)\n"
        "print(callable(vrr.simulate))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.splitlines() == [
        "vrr.simulate moved in vrr 0.2: use vrr.layered (vrr.simulate is the function)", "True"]
