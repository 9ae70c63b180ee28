"""Sweeps: many inputs × eyes × pupils × focus distances, on Dask (one machine or a cluster).

:func:`sweep` (also ``vrr.sweep`` and ``vrr sweep SPEC.toml -o DIR``) reads a TOML spec
(:mod:`~vrr.sweeps.spec`), plans one task per frame with a content key
(:mod:`~vrr.sweeps.tasks`), runs the tasks on Dask workers (:mod:`~vrr.sweeps.runner`: an
embedded local cluster of processes, or an existing cluster's scheduler), each worker making
one frame (:mod:`~vrr.sweeps.frame`), and the client writes frames, per-frame records and
``metrics.csv`` atomically (:mod:`~vrr.sweeps.records`). A rerun skips what is done.

The package is ``sweeps`` so that ``vrr.sweep`` can be the function (no name is both a
module and a function).
"""

from vrr.sweeps.runner import SweepResult, local_cluster, sweep
from vrr.sweeps.spec import SweepSpec, read_spec
from vrr.sweeps.tasks import FrameTask, SweepPlan, plan_sweep

__all__ = ["sweep", "SweepResult", "SweepSpec", "read_spec", "plan_sweep", "SweepPlan",
           "FrameTask", "local_cluster"]
