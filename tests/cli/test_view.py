"""The ``vrr view`` command: loopback by default, a warning for --host, errors before serving."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
import vrr.viewer.server
from vrr.cli import main


@pytest.fixture
def served(monkeypatch):
    """What ``vrr view`` would serve: host, port, whether it opens a browser (nothing served)."""
    calls = []

    def serve(app, host, port, *, open_browser=True, say=print):
        calls.append(dict(app=app, host=host, port=port, open_browser=open_browser))

    monkeypatch.setattr(vrr.viewer.server, "serve", serve)
    return calls


@pytest.fixture
def small_exr(tmp_path, rng):
    margin, h, w = 2, 20, 24
    rgb = rng.random((h + 2 * margin, w + 2 * margin, 3)).astype(np.float32)
    depth = np.full(rgb.shape[:2], 2.0, dtype=np.float32)
    path = tmp_path / "small.exr"
    vrr.write_exr(path, rgb, depth, overscan_px=margin, attributes={"vrr.pitch_arcmin": "1"})
    return path


def test_it_listens_on_loopback_unless_told(served, small_exr, capsys):
    assert main(["view", str(small_exr), "--no-browser", "--port", "0"]) == 0
    assert served[0]["host"] == "127.0.0.1" and served[0]["port"] == 0
    assert served[0]["open_browser"] is False
    err = capsys.readouterr().err
    assert "small.exr (24x20)" in err and "its 2 px overscan margin not used" in err
    assert "warning" not in err


def test_another_host_warns(served, small_exr, capsys):
    assert main(["view", str(small_exr), "--no-browser", "--host", "0.0.0.0"]) == 0
    assert served[0]["host"] == "0.0.0.0"
    assert "vrr: warning: --host 0.0.0.0: the page is reachable from other machines" in \
        capsys.readouterr().err


@pytest.mark.parametrize("args, words", [
    (["missing.exr"], "does not exist"),
    (["nowhere"], "neither an EXR file nor a bundled scene"),
    (["SMALL", "--eye", "nobody"], "unknown eye 'nobody'"),
    (["SMALL", "--compare", "missing.toml"], "does not exist"),
    (["SMALL", "--port", "70000"], "--port"),
])
def test_bad_input_is_one_line_before_anything_is_served(served, small_exr, capsys, args,
                                                         words):
    args = [str(small_exr) if a == "SMALL" else a for a in args]
    assert main(["view", *args, "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vrr: error: ") and words in err and err.count("\n") == 1
    assert served == []
