"""Dask (dask.distributed) as the execution backend of langboot's parallel work.

Corpus builds, staged learning and sweeps hand independent tasks to
:class:`joblib.Parallel` (:mod:`langboot._parallel`). Inside :func:`execution_backend`
those tasks go to a Dask cluster instead of local worker processes, through joblib's
``"dask"`` backend: a running scheduler (``scheduler="tcp://host:8786"``, started with
``dask scheduler`` / ``dask worker`` or dask-jobqueue) or a :class:`LocalCluster` of
``dask_workers`` workers started for the block. Without either it runs locally on
joblib. Every task seeds itself from its own parameters, so the results are identical
whichever backend runs them.

Workers import langboot, so it must be installed where they run; the inputs travel with
the tasks, but file outputs (a corpus build's cache and transforms) are written by the
workers: on a cluster, give a folder every worker sees (a shared file system).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from langboot.errors import ExternalToolError

DASK_INSTALL = "pip install 'langboot[dask]'"


def _distributed() -> Any:
    try:
        import dask.distributed as dd
    except ImportError:
        raise ExternalToolError(f"Dask is not installed; install it with `{DASK_INSTALL}`") from None
    return dd


@contextlib.contextmanager
def execution_backend(
    *,
    scheduler: str | None = None,
    dask_workers: int | None = None,
    processes: bool = True,
    threads_per_worker: int = 1,
) -> Iterator[Any]:
    """Run the parallel work of the block on Dask, or locally when neither is given.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``).
    dask_workers : int, optional
        Start a :class:`dask.distributed.LocalCluster` with this many workers.
    processes : bool
        LocalCluster workers as processes (True) or threads of this process.
    threads_per_worker : int
        Threads per LocalCluster worker (1: one task per worker at a time, like the
        local worker processes).

    Yields
    ------
    The :class:`dask.distributed.Client`, or None when running locally. Give the
    langboot functions ``n_jobs=-1`` inside the block: joblib's Dask backend then uses
    every worker of the cluster.

    Raises
    ------
    ValueError
        If both ``scheduler`` and ``dask_workers`` are given, or ``dask_workers < 1``.
    ExternalToolError
        If Dask is not installed, or the scheduler cannot be reached.
    """
    if scheduler is not None and dask_workers is not None:
        raise ValueError("give either a Dask scheduler address or a number of local Dask workers, not both")
    if scheduler is None and dask_workers is None:
        yield None
        return
    if dask_workers is not None and (isinstance(dask_workers, bool) or dask_workers < 1):
        raise ValueError(f"the parameter dask_workers must be >= 1; got {dask_workers!r}")
    dd = _distributed()
    import joblib

    cluster = None
    try:
        if dask_workers is not None:
            cluster = dd.LocalCluster(
                n_workers=dask_workers, threads_per_worker=threads_per_worker, processes=processes,
                dashboard_address=None,
            )
            client = dd.Client(cluster)
        else:
            try:
                client = dd.Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise ExternalToolError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from None
        try:
            with joblib.parallel_config(backend="dask"):
                yield client
        finally:
            client.close()
    finally:
        if cluster is not None:
            # Library code does not print: a slow worker shutdown on a busy machine is
            # not worth a warning on stderr.
            with _quiet("distributed"):
                cluster.close()


@contextlib.contextmanager
def _quiet(logger: str) -> Iterator[None]:
    import logging

    log = logging.getLogger(logger)
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)
