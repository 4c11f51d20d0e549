"""Where the independent pieces of a bound are computed: here, or on a Dask cluster.

The bounds engine hands out work as a list of items and one pure,
picklable function (a batch of boxes of the frontier, or one constant of a
model) and takes the results back *in item order*.  Nothing it computes may
depend on which worker ran an item or when it finished, so an executor's
only contract is :meth:`Executor.map`: ``[fn(x) for x in items]``, in that
order.  Results are gathered by position, never by completion
(``as_completed``), and the items are fixed before any is submitted; so the
same inputs give byte-identical bounds serially, on two local workers and on
a cluster (timings aside).

Executors
---------
:class:`SerialExecutor`
    The default: a loop in this process.  Nothing of Dask is imported.
:class:`DaskExecutor`
    A ``dask.distributed`` :class:`~distributed.Client`: ``client.map`` then
    ``client.gather`` of the futures in submission order.
:func:`open_executor`
    A context manager for the command line's ``--workers N`` (a
    ``LocalCluster`` of N single-threaded worker processes, closed on exit)
    and ``--scheduler ADDRESS`` (an existing cluster, only the client is
    closed on exit).

Why Dask
--------
Dask's distributed scheduler is a maintained engine that runs the same
function on a laptop's cores and on a cluster behind one address, with
workers that are separate processes (the interval arithmetic is NumPy code
holding the GIL, so threads would not help).  It is an optional extra,
``pip install 'verify[dask]'``: a plain install computes serially.

Worker processes are single-threaded (``threads_per_worker=1``) so that two
workers on two cores do not oversubscribe them, and the cluster listens on
127.0.0.1 only (its HTTP endpoint on any free port).
"""

from __future__ import annotations

import contextlib
import functools
import logging
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from verify.errors import InputError

if TYPE_CHECKING:
    from distributed import Client

__all__ = [
    "WORKER_BYTES",
    "DaskExecutor",
    "Executor",
    "SerialExecutor",
    "open_executor",
    "versions",
]

T = TypeVar("T")
R = TypeVar("R")

WORKER_BYTES = 256 * 1024 * 1024
"""Memory planned per local worker process: a Dask worker with verify's bounds (NumPy,
SymPy, CasADi) imported holds 155 MiB resident (measured on the reference machine),
and a model and its tapes come on top; ``--workers`` is refused past the memory
limit (``--max-memory``) at this rate."""

_INSTALL = "needs Dask, an optional extra: pip install 'verify[dask]'"


class Executor(Protocol):
    """Runs a pure function over items; results in item order."""

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``[fn(x) for x in items]``, in the order of ``items``.

        ``fn`` must be picklable (a module-level function, or a
        :func:`functools.partial` of one) and pure: its result may depend on
        its argument only.
        """
        ...


class SerialExecutor:
    """The executor of a plain run: a loop in this process."""

    workers = 1

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``[fn(x) for x in items]``."""
        return [fn(x) for x in items]


class DaskExecutor:
    """An executor on a ``dask.distributed`` client.

    Parameters
    ----------
    client : distributed.Client
        Connected to a local or remote scheduler; not closed by this object.
    """

    #: boxes per batch of the branch and bound: two workers share a step of 1024 boxes (the
    #: brackets do not depend on it; the figures are in verify.bounds.branch)
    batch_boxes = 512

    def __init__(self, client: Client) -> None:
        self.client = client
        # id -> (object, its future on every worker): the objective of a branch and bound is
        # the same object at every step, so its tapes travel to the workers once, not per step
        self._shared: dict[int, tuple[Any, Any]] = {}

    def _share(self, head: Any) -> Any:
        entry = self._shared.get(id(head))
        if entry is None or entry[0] is not head:  # the object is held, so its id is not reused
            entry = (head, self.client.scatter(head, broadcast=True, hash=False))
            self._shared[id(head)] = entry
        return entry[1]

    @property
    def workers(self) -> int:
        """Workers the scheduler knows now (for reports; results never depend on it)."""
        return len(self.client.scheduler_info(n_workers=-1)["workers"])

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``[fn(x) for x in items]``, computed on the cluster, gathered in item order.

        Raises
        ------
        Exception
            The exception of the first failing item in item order, re-raised
            here once every item has finished (Dask's own gather would raise
            whichever failure it met first).
        """
        items = list(items)
        if not items:
            return []
        # pure=False: keys are fresh, never tokenised from the items (which may be large and
        # need not tokenise deterministically); equal items are then computed twice, harmlessly
        if isinstance(fn, functools.partial) and len(fn.args) == 1 and not fn.keywords:
            # fn(x) = function(head, x): the head (an objective with its tapes) is scattered once
            head = self._share(fn.args[0])
            futures = self.client.map(_call, items, function=fn.func, head=head, pure=False)
        else:
            futures = self.client.map(fn, items, pure=False)
        try:
            # errors="skip" waits for every item; the failures are then raised in item order
            results = self.client.gather(futures, errors="skip")
            for future in futures:
                if future.status != "finished":
                    future.result()  # raises the item's exception (or CancelledError)
            return list(results)
        finally:
            for future in futures:
                future.release()


def _call(item: Any, function: Callable[..., Any], head: Any) -> Any:
    """``function(head, item)`` on a worker (top-level, so that it pickles by reference)."""
    return function(head, item)


def versions() -> dict[str, str]:
    """Versions of verify and of the libraries its numbers depend on, in this process."""
    from importlib.metadata import version

    import verify

    found = {"verify": verify.__version__}
    for name in ("numpy", "scipy", "sympy", "casadi"):
        found[name] = version(name)
    return found


def _same_versions(client: Client, address: str) -> None:
    """Refuse a cluster whose workers would compute with other versions (other numbers)."""
    try:
        remote = client.run(versions)
    except Exception as exc:  # e.g. verify not importable there; Dask re-raises the worker's
        raise InputError(
            "<command line>", "--scheduler", f"workers of {address!r} cannot run verify: {exc}"
        ) from None
    mine = versions()
    for worker, theirs in sorted(remote.items()):
        if theirs != mine:
            differ = ", ".join(
                f"{k} {theirs.get(k)} (here {v})" for k, v in mine.items() if theirs.get(k) != v
            )
            raise InputError(
                "<command line>",
                "--scheduler",
                f"worker {worker} runs {differ}: its numbers could differ from this machine's",
            )


def _dask(option: str) -> Any:
    try:
        import distributed
    except ImportError:
        raise InputError("<command line>", option, _INSTALL) from None
    return distributed


@contextlib.contextmanager
def open_executor(workers: int | None = None, scheduler: str | None = None) -> Iterator[Executor]:
    """The executor of a run, closed (with any cluster it started) on exit.

    Parameters
    ----------
    workers : int, optional
        Start a ``LocalCluster`` of this many single-threaded worker processes.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) to use instead.

    Yields
    ------
    Executor
        :class:`SerialExecutor` when both are None (Dask is then not imported),
        else a :class:`DaskExecutor`.

    Raises
    ------
    InputError
        Naming ``--workers`` or ``--scheduler``: both given, a worker count
        below 1 or past the memory limit, Dask not installed, a scheduler
        that cannot be reached, or one whose workers run other versions of
        verify or of the libraries its numbers depend on (:func:`versions`).
    """
    if workers is None and scheduler is None:
        yield SerialExecutor()
        return
    if workers is not None and scheduler is not None:
        raise InputError("<command line>", "--workers", "give --workers or --scheduler, not both")
    if scheduler is not None:
        distributed = _dask("--scheduler")
        try:
            client = distributed.Client(scheduler, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(
                "<command line>", "--scheduler", f"cannot connect to {scheduler!r}: {exc}"
            ) from None
        with client:
            _same_versions(client, scheduler)
            yield DaskExecutor(client)
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("<command line>", "--workers", f"expected a positive count, got {workers}")
    from verify.resources import require

    require(float(workers) * WORKER_BYTES, "<command line>", "--workers", f"{workers} workers")
    distributed = _dask("--workers")
    cluster = distributed.LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",  # the scheduler and workers listen on this machine only
        dashboard_address=":0",  # any free port: a fixed one may be taken by another cluster
        # start-up and shutdown chatter is not the user's (a worker's heartbeat racing the
        # scheduler's close logs an ERROR with a traceback); a task's failure reaches the
        # caller as its exception
        silence_logs=logging.CRITICAL,
    )
    with cluster, distributed.Client(cluster, set_as_default=False) as client:
        yield DaskExecutor(client)
