"""Running a sweep on Dask: :func:`sweep`, on an embedded local cluster or an existing one.

How the work is shared (the choice for a cluster of several machines): the client reads each
input EXR once and sends it to every worker once (:meth:`distributed.Client.scatter` with
``broadcast=True``); each task carries only its eye and focus; the worker returns the encoded
frame and its metrics (:mod:`vrr.sweeps.frame`), and the *client* writes frames, records and
``metrics.csv`` atomically (:mod:`vrr.sweeps.records`). So the workers need vrr (the same
version; checked) but neither the inputs nor the output folder: no shared filesystem is
required. A shared ``VRR_PSF_CACHE`` folder on the workers lets them share PSFs on disk.

Robustness: a worker that dies has its running tasks rerun elsewhere by the scheduler (Dask
gives up on a task after ``distributed.scheduler.allowed-failures`` deaths, default 3: that
frame's row says so); nothing half-written can appear because only the client writes, each
file through a temporary name. If the scattered input is lost with every worker that held it,
it is sent again and the tasks resubmitted. A rerun skips every frame already made with the
same content (:mod:`vrr.sweeps.tasks`), and starts no cluster when nothing is left to do.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import CancelledError
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vrr.checks import integer
from vrr.sweeps.frame import render_frame
from vrr.sweeps.records import (
    remove_stale_temporaries,
    row_of,
    store_copy,
    store_frame,
    write_metrics,
)
from vrr.sweeps.spec import SweepSpec, read_spec
from vrr.sweeps.tasks import FrameTask, SweepPlan, plan_sweep

__all__ = ["SweepResult", "sweep", "local_cluster", "WORKER_WAIT_S"]

#: How long to wait for a first worker on an existing cluster, s.
WORKER_WAIT_S = 60.0
#: How many times a lost scattered input is sent again before its frames are marked failed.
_RESCATTERS = 3


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did (``rows`` are metrics.csv's, in plan order)."""

    out_dir: Path
    metrics: Path | None  #: the written metrics.csv (None for a dry run)
    rows: list[dict]
    planned: int  #: frames in the spec
    computed: int  #: made by this run
    skipped: int  #: already made with the same content
    copied: int  #: same content under another name, copied
    failed: int

    @property
    def ok(self) -> bool:
        return self.failed == 0 and self.computed + self.skipped + self.copied == self.planned


def sweep(
    spec: SweepSpec | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    client: Any = None,
    *,
    workers: int | None = None,
    progress: bool | None = None,
    dry_run: bool = False,
    on_frame: Callable[[dict], None] | None = None,
) -> SweepResult:
    """Make every frame of a sweep spec (:mod:`vrr.sweeps.spec`) under ``out_dir``.

    Parameters
    ----------
    spec : SweepSpec or path
        The spec, or its TOML file.
    out_dir : path
        Output folder (created if missing): ``frames/``, ``records/`` and ``metrics.csv``.
    client : distributed.Client or str, optional
        A client of an existing cluster, or its scheduler address (``tcp://host:8786``).
        Default: an embedded local cluster of worker processes, closed at the end.
    workers : int, optional
        Worker processes of the embedded cluster (default one per CPU core).
    progress : bool, optional
        Progress bar on stderr (default: only on a terminal).
    dry_run : bool, default False
        Plan only: rows say ``pending`` or ``skipped``; nothing is computed or written.
    on_frame : callable, optional
        Called on the client with each frame's row as it is stored.

    Returns
    -------
    SweepResult

    Raises
    ------
    ValueError, FileNotFoundError
        For a bad spec, input or eye (before any work), ``workers`` with a ``client``, a
        cluster without workers, or workers running another vrr version.
    """
    if workers is not None:
        workers = integer(workers, "workers", minimum=1)
        if client is not None:
            raise ValueError("workers applies only to the embedded cluster; the cluster at "
                             "the scheduler has the workers it was started with")
    if not isinstance(spec, SweepSpec):
        spec = read_spec(spec)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {str(out)!r} is a file, not a folder")
    plan = plan_sweep(spec, out)
    rows = {i: {**row, "status": "skipped"} for i, row in plan.done.items()}
    if dry_run:
        for task in plan.tasks:
            if task.index not in rows:
                state = "copy" if task.index in plan.same_content else "pending"
                rows[task.index] = row_of(task, None, state)
        return _result(plan, rows, None)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out, plan.tasks)
    for index, (source, row) in plan.same_content.items():
        rows[index] = store_copy(out, plan.tasks[index], source, row)
    pending = plan.pending
    try:
        if pending:
            with _connected(client, workers) as connection:
                _run(connection, plan, pending, rows, progress, on_frame)
    finally:
        for task in plan.tasks:
            rows.setdefault(task.index, row_of(task, None, "not run (interrupted)"))
        metrics = write_metrics(out, [rows[i] for i in sorted(rows)])
    return _result(plan, rows, metrics)


def _result(plan: SweepPlan, rows: dict[int, dict], metrics: Path | None) -> SweepResult:
    statuses = [row["status"] for row in rows.values()]
    return SweepResult(
        plan.out_dir, metrics, [rows[i] for i in sorted(rows)], len(plan.tasks),
        computed=statuses.count("done"), skipped=statuses.count("skipped"),
        copied=statuses.count("copied"),
        failed=sum(s.startswith("failed") for s in statuses),
    )


# ------------------------------------------------------------------------------ the cluster
@contextlib.contextmanager
def local_cluster(workers: int | None = None) -> Iterator[Any]:
    """A client of an embedded cluster of ``workers`` single-threaded worker processes.

    One thread per process: vrr's FFTs and PSFs are numpy work that holds the GIL in parts, so
    processes, not threads, use the cores (and ``VRR_THREADS=1`` in each worker keeps vrr's own
    threads, :mod:`vrr.threads`, from contending with them). Each worker's memory budget
    (:mod:`vrr.memory`, ``VRR_MEMORY_GB`` in its environment) is this process's budget divided
    by ``workers``, so frames running side by side never plan more than the machine has. The
    scheduler's HTTP server (the dashboard, where bokeh is installed) listens on a free port of
    127.0.0.1.
    Dask's own log lines below ERROR are silenced; the cluster is closed when the block ends.
    The workers ignore Ctrl-C; an interrupt of this process closes them and silences Dask's
    reports of what it dropped, so the command says one line.
    """
    import dask
    from distributed import Client, LocalCluster

    from vrr.memory import ENV_BUDGET_GB, budget_bytes
    from vrr.threads import ENV_THREADS

    count = integer(workers if workers is not None else (os.cpu_count() or 1), "workers",
                    minimum=1)
    share_gib = budget_bytes() / count / float(1 << 30)
    # Dask sets MALLOC_TRIM_THRESHOLD_=65536 in each worker to return memory to the system
    # sooner; setting it at all turns off glibc's adaptive mmap threshold, and vrr's many large
    # temporary arrays then cost about 30 % more CPU (measured: 3.1 s against 2.4 s for the
    # same 8 frames in one process). None leaves glibc's default.
    with contextlib.ExitStack() as stack:
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
            # (the nannies read it once, when they start; a restarted worker reuses theirs)
            # the scheduler's HTTP routes on a free local port: with dashboard_address=None
            # Dask still binds them to 8787, and warns when another cluster holds that port
            # the worker processes ignore Ctrl-C (an ignored signal stays ignored in the
            # processes they start): the terminal sends it to the whole process group, and
            # each worker would print its traceback; this process stops them in order instead
            with _sigint_ignored():
                cluster = stack.enter_context(LocalCluster(
                    n_workers=count, threads_per_worker=1, processes=True,
                    dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR,
                    env={ENV_BUDGET_GB: f"{share_gib:.6g}", ENV_THREADS: "1"},
                ))
        client = stack.enter_context(Client(cluster))
        try:
            yield client
        except KeyboardInterrupt:
            # closing a cluster mid-task makes Dask log the tasks and connections it drops;
            # the user asked for it, so only "vrr: interrupted" is said
            for name in ("distributed", "tornado", "asyncio"):
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
            raise


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored within the block (in the main thread only, where signals are handled)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _connected(client: Any, workers: int | None) -> Iterator[Any]:
    if client is None:
        with local_cluster(workers) as embedded:
            yield embedded
        return
    if isinstance(client, (str, os.PathLike)):
        from distributed import Client

        address = str(client)
        _reachable(address)
        try:
            connection = Client(address, timeout=WORKER_WAIT_S)
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"could not connect to the Dask scheduler at {address!r}: {exc}") \
                from None
        with connection:
            yield connection
        return
    yield client


def _reachable(address: str) -> None:
    """Fail at once, not after Dask's connect timeout, where nothing listens at ``address``."""
    import socket

    from distributed.comm import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        host, port = parse_host_port(location)
    except ValueError as exc:
        raise ValueError(f"--scheduler must be an address like tcp://HOST:8786, got "
                         f"{address!r}: {exc}") from None
    if scheme not in ("tcp", "tls"):
        return  # other transports (inproc, ucx) are left to Dask
    try:
        socket.create_connection((host, port), timeout=10).close()
    except OSError as exc:
        raise ValueError(f"could not connect to the Dask scheduler at {address!r}: {exc}") \
            from None


def _vrr_version() -> str:
    import vrr

    return vrr.__version__


def _check_workers(client: Any) -> None:
    from vrr import __version__

    try:
        client.wait_for_workers(1, timeout=WORKER_WAIT_S)
    except TimeoutError:
        raise ValueError(f"the Dask cluster has no workers after {WORKER_WAIT_S:g} s; start "
                         "some with 'dask worker ADDRESS'") from None
    versions = client.run(_vrr_version)
    other = {address: v for address, v in versions.items() if v != __version__}
    if other:
        address, version = next(iter(other.items()))
        raise ValueError(f"worker {address} runs vrr {version}, this client vrr {__version__}: "
                         "install the same vrr on every worker")


# ------------------------------------------------------------------------------ the loop
def _run(client: Any, plan: SweepPlan, pending: list[FrameTask], rows: dict[int, dict],
         progress: bool | None, on_frame: Callable[[dict], None] | None) -> None:
    from distributed import as_completed
    from tqdm import tqdm

    _check_workers(client)
    scenes: dict[int, Any] = {}

    def scene_future(index: int, fresh: bool = False) -> Any:
        if fresh or index not in scenes:
            scenes[index] = client.scatter(plan.scenes[index], broadcast=True, hash=False)
        return scenes[index]

    def submit(task: FrameTask, fresh: bool = False) -> Any:
        return client.submit(render_frame, scene_future(task.input_index, fresh), task,
                             pure=False)

    futures = {submit(task): task for task in pending}
    resent = dict.fromkeys(scenes, 0)
    bar = tqdm(total=len(pending), desc="sweep", unit="frame", disable=_disabled(progress))
    try:
        queue = as_completed(list(futures))
        for future in queue:
            task = futures.pop(future)
            if future.status == "finished":
                row = store_frame(plan.out_dir, task, future.result())
            else:
                # a task whose scattered input was lost is cancelled, without an exception
                error = future.exception() if future.status == "error" else None
                lost = (future.status != "error" or isinstance(error, CancelledError)
                        or scenes[task.input_index].status != "finished")
                if lost and resent[task.input_index] < _RESCATTERS:
                    # the scattered input died with every worker holding it: send it again
                    fresh = scenes[task.input_index].status != "finished"
                    resent[task.input_index] += int(fresh)
                    retry = submit(task, fresh)
                    futures[retry] = task
                    queue.add(retry)
                    future.release()
                    continue
                reason = (f"{type(error).__name__}: {error}" if error is not None else
                          f"its input was lost {_RESCATTERS + 1} times with the workers holding it")
                row = row_of(task, None, f"failed: {reason}")
            future.release()
            rows[task.index] = row
            bar.update()
            if on_frame is not None:
                on_frame(row)
    finally:
        bar.close()
        for future in futures:
            future.cancel()
        for future in scenes.values():
            future.release()


def _disabled(progress: bool | None) -> bool | None:
    return None if progress is None else not progress
