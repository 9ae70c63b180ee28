"""``vrr sweep --scheduler``: a cluster started with Dask's own ``dask scheduler`` / ``dask
worker``."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import vrr
from tests.sweeps.conftest import FRAMES
from vrr.cli import main

REPO = Path(__file__).resolve().parents[2]
#: Seconds to wait for the scheduler's address file and for the workers to register.
START_S = 90.0


def _start(args: list[str], log: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}  # the workers import this checkout's vrr
    env.pop("VRR_PSF_CACHE", None)
    with open(log, "wb") as handle:
        # a session of its own, so the whole process group can be checked and cleaned up
        return subprocess.Popen([sys.executable, "-m", "dask", *args], env=env,
                                stdout=handle, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(process: subprocess.Popen) -> None:
    process.terminate()
    try:
        process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)  # any straggler of the group (none expected)


def _group_is_gone(pgid: int) -> bool:
    for _ in range(50):
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


@pytest.fixture
def dask_cluster(tmp_path):
    """A scheduler on a random free port (``--port 0``) and two single-thread worker processes."""
    address_file = tmp_path / "scheduler.json"
    scheduler = _start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                        "--scheduler-file", str(address_file)], tmp_path / "scheduler.log")
    processes = [scheduler]
    try:
        deadline = time.monotonic() + START_S
        while not address_file.is_file() and time.monotonic() < deadline:
            assert scheduler.poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.2)
        address = json.loads(address_file.read_text())["address"]
        processes.append(_start(["worker", address, "--nworkers", "2", "--nthreads", "1",
                                 "--no-dashboard", "--host", "127.0.0.1"],
                                tmp_path / "worker.log"))
        from distributed import Client

        with Client(address, timeout=START_S) as client:
            client.wait_for_workers(2, timeout=START_S)
        yield address
    finally:
        for process in reversed(processes):
            _stop(process)
    assert all(_group_is_gone(p.pid) for p in processes), "a dask process outlived the test"


def test_a_sweep_against_a_dask_scheduler_address(dask_cluster, tiny_spec, tmp_path, capsys):
    assert dask_cluster.startswith("tcp://127.0.0.1:")
    out = tmp_path / "out"
    assert main(["sweep", str(tiny_spec), "-o", str(out), "--scheduler", dask_cluster]) == 0
    assert f"{FRAMES} frames: {FRAMES} made, 0 skipped" in capsys.readouterr().err
    with open(out / "metrics.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == FRAMES and {r["status"] for r in rows} == {"done"}
    for row in rows:
        assert vrr.read_exr(out / row["output"])[0].shape == (24, 32, 3)
    # and the rerun against the same cluster skips everything
    assert main(["sweep", str(tiny_spec), "-o", str(out), "--scheduler", dask_cluster]) == 0
    assert f"0 made, {FRAMES} skipped" in capsys.readouterr().err


def test_an_address_without_a_scheduler_is_a_one_line_error(tiny_spec, tmp_path, capsys):
    assert main(["sweep", str(tiny_spec), "-o", str(tmp_path / "out"),
                 "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vrr: error: could not connect to the Dask scheduler at") and \
        err.count("\n") == 1
