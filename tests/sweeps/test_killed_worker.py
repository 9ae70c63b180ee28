"""A worker killed mid-sweep: its tasks rerun elsewhere, every frame arrives, nothing
half-written."""

from __future__ import annotations

import os
import signal

import vrr
from tests.sweeps.conftest import FRAMES
from vrr.sweeps import local_cluster, sweep


def test_a_worker_killed_during_a_sweep_loses_no_frame(tiny_spec, tmp_path):
    out = tmp_path / "out"
    killed: dict[str, object] = {}

    with local_cluster(2) as client:
        def kill_a_busy_worker(row: dict) -> None:
            if killed:
                return
            busy = {address: keys for address, keys in client.processing().items() if keys}
            assert busy, "no worker was running a frame when the first one arrived"
            address = max(busy, key=lambda a: len(busy[a]))
            pid = client.run(os.getpid, workers=[address])[address]
            os.kill(pid, signal.SIGKILL)  # no clean-up at all, as a crash or the OOM killer
            killed.update(address=address, pid=pid, tasks=len(busy[address]))

        result = sweep(tiny_spec, out, client, on_frame=kill_a_busy_worker)
        survivors = client.run(os.getpid)
    # the kill happened while that worker was running a frame of this sweep
    assert killed["tasks"] >= 1
    assert killed["pid"] not in survivors.values()
    assert (result.computed, result.failed) == (FRAMES, 0)
    assert {row["status"] for row in result.rows} == {"done"}
    for row in result.rows:
        frame, _ = vrr.read_exr(out / row["output"])
        assert frame.shape == (24, 32, 3)
    leftovers = [p.name for p in out.rglob(".*")]
    assert leftovers == []  # only the client writes, through temporary names it renames


def test_the_input_is_sent_again_when_every_worker_holding_it_dies(tiny_spec, tmp_path):
    two_frames = tiny_spec.parent / "two.toml"
    two_frames.write_text('inputs = ["tiny.exr"]\neyes = ["emmetrope"]\nfocus = [1.0, "inf"]\n',
                          encoding="utf-8")
    out = tmp_path / "out"
    killed = []
    with local_cluster(1) as client:
        def kill_the_only_worker(row: dict) -> None:
            if not killed:
                pid = next(iter(client.run(os.getpid).values()))
                os.kill(pid, signal.SIGKILL)  # the scattered input dies with it
                killed.append(pid)

        result = sweep(two_frames, out, client, on_frame=kill_the_only_worker)
    assert killed
    assert (result.computed, result.failed) == (2, 0)
    assert all((out / row["output"]).is_file() for row in result.rows)
