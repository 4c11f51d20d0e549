"""Executors of the branch and bound's batches: ``map(fn, items)`` in item order.

The frontier is cut into fixed-size batches in a fixed order and the results
are merged in that order (:mod:`verify.bounds.branch`), so any executor that
returns ``[fn(x) for x in items]`` gives the same bracket, whatever runs the
calls and in what order they finish.  ``fn`` is a top-level function (or a
``functools.partial`` of one) and the items are plain arrays, so both pickle.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, Protocol

__all__ = ["Executor", "SerialExecutor"]


class Executor(Protocol):
    """Anything that maps a picklable function over items, results in item order."""

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """``[fn(x) for x in items]``, however the calls are run."""
        ...


class SerialExecutor:
    """Runs the calls one after the other in this process (the default)."""

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """``[fn(x) for x in items]``."""
        return [fn(x) for x in items]
