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

Every task runs under the limits of the code that handed it out
(:func:`langboot.limits.current`, taken when the tasks are handed to joblib), in any
worker process or thread, as scikit-learn's ``Parallel`` carries its configuration:
:func:`run_tasks` does so, and code that calls joblib itself uses this module's
:class:`Parallel` (``from langboot._parallel import Parallel, delayed``) or wraps its
tasks with :func:`with_current_limits`.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterable, Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from langboot.limits import Limits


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

    # Workers started from here exit when this process dies, even by SIGKILL: a killed
    # command must not leave workers running, still writing its outputs.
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
        yield from _parallel_class()(n_jobs=n_jobs, prefer=prefer, return_as="generator" if streams else "list")(tasks)


def with_current_limits(tasks: Iterable[Any]) -> Iterator[Any]:
    """``joblib.delayed`` tasks that each run under the limits in force now, wherever they run.

    The limits (:func:`langboot.limits.current`) are taken when this is called, in the
    caller's thread; a worker process or thread applies them around the task with
    :func:`langboot.limits.override`, so an override of the caller holds in its workers
    and in no one else's.
    """
    from langboot import limits

    snapshot = limits.current()
    return ((_WithLimits(f, snapshot), args, kwargs) for f, args, kwargs in tasks)


class _WithLimits:
    """A task function that runs under given limits."""

    def __init__(self, fn: Any, snapshot: Limits) -> None:
        self.fn = fn
        self.limits = snapshot

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from langboot import limits

        with limits.override(self.limits):
            return self.fn(*args, **kwargs)


@functools.cache
def _parallel_class() -> type:
    import joblib

    class Parallel(joblib.Parallel):  # type: ignore[misc]
        """:class:`joblib.Parallel` whose tasks run under the caller's limits (:func:`with_current_limits`)."""

        def __call__(self, iterable: Iterable[Any]) -> Any:
            return super().__call__(with_current_limits(iterable))

    Parallel.__module__ = __name__
    Parallel.__qualname__ = "Parallel"
    return Parallel


def __getattr__(name: str) -> Any:
    # Parallel and delayed import joblib when first asked for, not with this module.
    if name == "Parallel":
        return _parallel_class()
    if name == "delayed":
        import joblib

        return joblib.delayed
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _DieWithParent:
    """A task function that first makes its worker process die with its parent."""

    def __init__(self, fn: Any) -> None:
        self.fn = fn

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from langboot._process import die_with_parent

        die_with_parent()
        return self.fn(*args, **kwargs)
