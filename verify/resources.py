"""Memory estimates made before allocating, against a limit the user can raise; the cores.

Every allocation whose size grows with an input (grid points x states x
trials of a simulation, corners of a joint box) is estimated first and
passed to :func:`require`, which refuses it with an
:class:`~verify.errors.InputError` naming the field that drives it, the
estimate and the limit.  The limit is :func:`memory_limit`: the value set
with :func:`set_memory_limit` (``--max-memory`` on the command line), else
:data:`DEFAULT_FRACTION` of the machine's physical memory, and never more
than the process's own address-space limit (``ulimit -v``).

:func:`workers` counts the cores this process may run on, for the parts
that run side by side (a report's simulations, a simulation's checks, the
pool of ``verify report --all``): never the numbers, only how fast they come.
"""

from __future__ import annotations

import os
import re
import resource

from verify.errors import ArgumentError, InputError

__all__ = [
    "DEFAULT_FRACTION",
    "format_bytes",
    "memory_limit",
    "parse_bytes",
    "require",
    "set_memory_limit",
    "workers",
]

DEFAULT_FRACTION = 0.5
"""Share of the machine's physical memory one run may plan to use by default."""

_limit: int | None = None
_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def _physical() -> int:
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):
        return 4 << 30


def memory_limit() -> int:
    """Bytes a run may plan to allocate (see the module docstring)."""
    limit = _limit if _limit is not None else int(DEFAULT_FRACTION * _physical())
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        limit = min(limit, soft)
    return limit


def set_memory_limit(nbytes: int | None) -> None:
    """Set the limit of :func:`memory_limit` (None restores the default)."""
    global _limit
    if nbytes is not None and nbytes <= 0:
        raise ArgumentError("nbytes", f"memory limit must be positive, got {nbytes}")
    _limit = nbytes


def parse_bytes(text: str) -> int:
    """Bytes of a size such as ``512M``, ``4G``, ``1.5T`` or ``1000000`` (binary units).

    Raises
    ------
    ArgumentError
        For anything else, or a size that is not positive (parameter ``text``).
    """
    found = re.fullmatch(r"\s*(\d+(?:\.\d*)?)\s*([KMGT]?)(?:i?B)?\s*", text, re.IGNORECASE)
    if not found:
        raise ArgumentError("text", f"{text!r} is not a size (e.g. 512M, 4G)")
    value = float(found.group(1)) * _UNITS[found.group(2).upper()]
    if not 1 <= value < 1 << 62:
        raise ArgumentError("text", f"{text!r} is not a positive size below 4 EiB")
    return int(value)


def format_bytes(nbytes: float) -> str:
    """A size for humans, in binary units (``1.5 GiB``)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(nbytes) < 1024 or unit == "PiB":
            return f"{nbytes:.3g} {unit}" if unit != "B" else f"{int(nbytes)} B"
        nbytes /= 1024
    raise AssertionError("unreachable")


def require(nbytes: float, file: str, field: str, what: str) -> None:
    """Refuse an allocation of ``nbytes`` past :func:`memory_limit`.

    Parameters
    ----------
    nbytes : float
        The estimate (a float, so that an absurd input cannot overflow it).
    file, field : str
        Where the input that drives the allocation came from.
    what : str
        What would be allocated, e.g. ``"1e12 grid steps x 8 states"``.

    Raises
    ------
    InputError
        When the estimate exceeds the limit.
    """
    limit = memory_limit()
    if not nbytes <= limit:
        raise InputError(
            file,
            field,
            f"{what} would need about {format_bytes(nbytes)}, above the memory limit of "
            f"{format_bytes(limit)} (raise it with --max-memory)",
        )


def workers() -> int:
    """The cores this process may run on (``os.sched_getaffinity``, else ``os.cpu_count``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on every platform
        return max(1, os.cpu_count() or 1)
