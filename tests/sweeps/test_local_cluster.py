"""A sweep on an embedded local cluster of two worker processes: files, rows, a rerun that skips."""

from __future__ import annotations

import contextlib
import csv
import shutil
import socket

import numpy as np

import vrr
from tests.sweeps.conftest import FRAMES, TARGETS
from vrr.io.exr import format_targets
from vrr.memory import budget_bytes
from vrr.sweeps import local_cluster, sweep
from vrr.sweeps.records import COLUMNS

#: An address nothing listens on: a sweep that tried to use a cluster would fail on it.
NO_CLUSTER = "tcp://127.0.0.1:9"


def test_two_worker_processes_make_every_frame_and_a_rerun_skips_them(tiny_spec, tmp_path,
                                                                      monkeypatch):
    """The first run makes all; reruns (same or renamed content) compute nothing."""
    monkeypatch.setenv("VRR_MEMORY_GB", "6")
    out = tmp_path / "out"
    seen = []
    # Dask's default HTTP port taken (as by another cluster on the machine) must not matter:
    # with warnings as errors, Dask's "Port 8787 is already in use" would fail the start
    blocker = socket.socket()
    with contextlib.suppress(OSError):  # already held by someone else: the same situation
        blocker.bind(("127.0.0.1", 8787))
        blocker.listen()
    with blocker, local_cluster(2) as client:
        workers = client.scheduler_info()["workers"]
        assert len(workers) == 2 and {w["nthreads"] for w in workers.values()} == {1}
        pids = set(client.run(__import__("os").getpid).values())
        assert len(pids) == 2  # two processes, not threads
        # side by side, the two workers' memory budgets add up to this process's one
        budgets = list(client.run(budget_bytes).values())
        assert budgets == [budget_bytes() / 2] * 2
        held = []

        def look(row: dict) -> None:
            seen.append(row)
            if len(seen) == 1:
                held.append(client.has_what())

        first = sweep(tiny_spec, out, client, on_frame=look)
    # the input was scattered once to every worker (one key each), not sent with each task
    inputs = {w: [k for k in keys if str(k).startswith("SceneInput-")]
              for w, keys in held[0].items()}
    assert len(inputs) == 2 and all(len(k) == 1 for k in inputs.values())
    assert len({k[0] for k in inputs.values()}) == 1
    assert (first.planned, first.computed, first.skipped, first.failed) == (FRAMES, FRAMES, 0, 0)
    assert len(seen) == FRAMES
    frames = sorted(p.relative_to(out).as_posix() for p in (out / "frames").rglob("*.exr"))
    assert frames == sorted(f"frames/tiny/{eye}/3mm/{focus}.exr" for eye in ("emmetrope", "sa")
                            for focus in ("1m", "inf", "near"))
    with open(out / "metrics.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == COLUMNS and len(rows) == FRAMES
    assert {r["status"] for r in rows} == {"done"}
    assert [r["output"] for r in rows] == [r["output"] for r in first.rows]
    near = {r["eye"]: r for r in rows if r["focus"] == "near"}
    assert float(near["sa"]["focus_m"]) == TARGETS["near"]
    for row in rows:
        frame, _ = vrr.read_exr(out / row["output"])
        assert frame.shape == (24, 32, 3) and np.isfinite(frame).all()
        assert float(row["seconds"]) > 0 and 0 < float(row["ssim"]) < 1

    # the rerun finds every frame done by content and starts no cluster at all
    again = sweep(tiny_spec, out, NO_CLUSTER)
    assert (again.computed, again.skipped, again.copied) == (0, FRAMES, 0)
    assert [r["psnr_db"] for r in again.rows] == [r["psnr_db"] for r in first.rows]

    # the same content under a new name is copied, not recomputed (still no cluster)
    folder = tiny_spec.parent
    shutil.copyfile(folder / "tiny.exr", folder / "renamed.exr")
    renamed = folder / "renamed.toml"
    renamed.write_text(tiny_spec.read_text().replace("tiny.exr", "renamed.exr"), encoding="utf-8")
    copied = sweep(renamed, out, NO_CLUSTER)
    assert (copied.computed, copied.copied) == (0, FRAMES)
    for row in copied.rows:
        twin = (out / row["output"].replace("/renamed/", "/tiny/")).read_bytes()
        assert (out / row["output"]).read_bytes() == twin
    # the same name with other content is planned again (dry run: nothing computed)
    rgb, depth = vrr.read_exr(folder / "tiny.exr")
    vrr.write_exr(folder / "tiny.exr", rgb[::-1].copy(), depth,
                  attributes={"vrr.targets": format_targets(TARGETS)})
    plan = sweep(tiny_spec, out, dry_run=True)
    assert {r["status"] for r in plan.rows} == {"pending"}

