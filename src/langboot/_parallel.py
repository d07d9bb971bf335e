"""Parallel work through :class:`joblib.Parallel`: one ``n_jobs`` convention for the package.

Every langboot function that can spread work over processes takes ``n_jobs`` with
joblib's meaning:

- a positive int: that many workers (``1`` runs everything in this process);
- ``-1``: all cores, ``-2``: all but one, ... (``cpu_count() + 1 + n_jobs``);
- ``None``: whatever the caller chose with :func:`joblib.parallel_config` (1 outside
  such a block).

Which backend runs the work is the caller's choice too: by default joblib's ``loky``
worker processes (kept alive between calls), and anything registered with joblib under
``joblib.parallel_config(backend=...)`` (threads, a Dask cluster, ...). The functions
here only hand joblib independent tasks whose results do not depend on who runs them,
so the numbers are the same for any backend and any number of workers.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np


def check_n_jobs(n_jobs: Any, owner: str) -> int | None:
    """Validate ``n_jobs`` (see the module docstring) and return it as an int or None.

    Raises
    ------
    ValueError
        If ``n_jobs`` is 0 or not an int (``True``/``False`` are refused too).
    """
    if n_jobs is None:
        return None
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int | np.integer) or n_jobs == 0:
        raise ValueError(
            f"the parameter n_jobs of {owner} must be a non-zero int (-1 = all cores) or None; "
            f"got {n_jobs!r} instead"
        )
    return int(n_jobs)


def effective_workers(n_jobs: int | None) -> int:
    """Workers joblib would use for ``n_jobs`` under the active backend (at least 1)."""
    import joblib

    return max(1, int(joblib.effective_n_jobs(n_jobs)))


def run_tasks(tasks: Iterable[Any], n_jobs: int | None, *, prefer: str | None = None) -> Iterator[Any]:
    """Run ``joblib.delayed`` tasks, yielding their results in task order as they come.

    Parameters
    ----------
    tasks : iterable of joblib.delayed(...) calls
    n_jobs : int or None
        See the module docstring.
    prefer : {"processes", "threads"}, optional
        A hint to joblib when the caller chose no backend (work that waits on
        subprocesses runs well in threads); a backend set with
        :func:`joblib.parallel_config` wins over it.

    Yields
    ------
    The result of each task, in the order of ``tasks``, as soon as it is known (with a
    backend that cannot stream results, such as ``"multiprocessing"``, all at the end).
    Closing the generator early (an exception in the consumer, e.g. a progress
    callback) cancels the tasks not yet started.
    """
    import os

    import joblib

    from langboot._process import PARENT_ENV

    # Workers started from here exit when this process dies, even by SIGKILL (issue 9).
    os.environ[PARENT_ENV] = str(os.getpid())
    tasks = ((_DieWithParent(f), args, kwargs) for f, args, kwargs in tasks)
    # Results as they come where the backend can (loky, threads, Dask); the
    # multiprocessing backend cannot, and then they come all at the end.
    from joblib.parallel import get_active_backend

    backend, _ = get_active_backend(prefer=prefer)
    streams = bool(getattr(backend, "supports_return_generator", False))
    from joblib._parallel_backends import LokyBackend

    from langboot._process import watch_parent_from_start

    config = contextlib.nullcontext()
    if type(backend) is LokyBackend and "initializer" not in backend.backend_kwargs:
        # Watch the parent from the moment a worker starts, not from its first task: a
        # worker spawned but still idle when the parent is SIGKILLed must not survive.
        config = joblib.parallel_config(backend="loky", initializer=watch_parent_from_start)
    with config:
        yield from joblib.Parallel(n_jobs=n_jobs, prefer=prefer, return_as="generator" if streams else "list")(tasks)


class _DieWithParent:
    """A task function that first makes its worker process die with its parent."""

    def __init__(self, fn: Any) -> None:
        self.fn = fn

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from langboot._process import die_with_parent

        die_with_parent()
        return self.fn(*args, **kwargs)
