"""Ctrl-C on ``vrr sweep --workers 2`` says one line, not Dask's and the workers' (issue 24: 8)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import vrr
from tests.helpers import texture, write_text

ROOT = Path(__file__).resolve().parents[2]
#: Frames enough that the sweep is still running when the first has arrived.
FOCUS = [round(0.3 + 0.05 * k, 2) for k in range(40)]
#: How long the test waits for the first frame, and for the command to stop, s.
START_TIMEOUT_S = 240
STOP_TIMEOUT_S = 60


def _default_sigint() -> None:
    # a terminal's foreground job gets Ctrl-C with its default action; a test run started in
    # the background of a non-interactive shell has SIGINT ignored, and the child would
    # inherit that and never see the interrupt
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_on_a_sweep_with_workers_is_one_line(tmp_path, rng):
    depth = np.where(np.arange(96)[None, :] < 48, 0.5, 2.0) * np.ones((72, 1))
    vrr.write_exr(tmp_path / "in.exr", texture(rng, (72, 96)), depth.astype(np.float32))
    spec = write_text(tmp_path, f'inputs = ["in.exr"]\neyes = ["emmetrope", "myope-2d"]\n'
                                f'focus = {FOCUS}\nformat = "exr"\n', "study.toml")
    path = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    out = tmp_path / "out"
    # its own process group, as a terminal's foreground job: Ctrl-C reaches every process in it
    process = subprocess.Popen([sys.executable, "-m", "vrr", "sweep", str(spec), "-o", str(out),
                                "--workers", "2"], env=dict(os.environ, PYTHONPATH=path),
                               cwd=tmp_path, text=True, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, start_new_session=True,
                               preexec_fn=_default_sigint)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not list(out.glob("frames/**/*.exr")):
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, "no frame arrived"
            time.sleep(0.2)
        os.killpg(process.pid, signal.SIGINT)
        _, err = process.communicate(timeout=STOP_TIMEOUT_S)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    lines = [line for line in err.splitlines() if not line.startswith("vrr sweep: frames:")]
    assert process.returncode == 130, err
    assert lines == ["vrr: interrupted"], err
    # what was made is kept, and the metrics say what was not run
    assert "not run (interrupted)" in (out / "metrics.csv").read_text(encoding="utf-8")
