"""Shared fixtures: bundled models are loaded once per test session.

Hypothesis draws the same examples on every run (the ``verify`` profile, derandomized).
The constants cache is off for the whole session (``VERIFY_NO_CACHE=1``,
inherited by the CLI subprocesses too): no test writes into the user's real
cache, and no test's numbers come from an entry another test left.  The
cache's own tests turn it on against a temporary folder.

The one exception is :func:`shared_cache`: tests that only need a case's
certified constants (not a cold run, not the cache itself) switch the caches
on in one folder of this session, empty when it starts, so that constants
certified by one of them are read by the next instead of certified again (a
hit is byte for byte the cold run's result, ``tests/bounds/test_cached.py``).
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from hypothesis import settings

from verify.model import load_model

os.environ["VERIFY_NO_CACHE"] = "1"

# The same examples on every run and machine (the guide's "seed every generator"): a
# failure is the same failure in CI as here, and no example database is written.
settings.register_profile("verify", derandomize=True, database=None)
settings.load_profile("verify")


@functools.cache
def _model(name: str):
    return load_model(name)


@pytest.fixture(scope="session")
def bundled():
    """Function returning a bundled model by name, loaded once."""
    return _model


@pytest.fixture(scope="session")
def shared_cache(tmp_path_factory) -> Callable[[], contextlib.AbstractContextManager[Path]]:
    """Context manager switching the caches on in this session's shared folder (yielded).

    The folder starts empty with the session and is common to the test processes of
    one run (``pytest -n``: the workers' temporary folders share a parent), so a
    case's constants are certified once per run.  The switch is the environment's
    (``XDG_CACHE_HOME``, ``VERIFY_NO_CACHE``), so CLI subprocesses started inside
    the block use the folder too.  Usable from fixtures of any scope.
    """
    base = tmp_path_factory.getbasetemp()
    # a worker of pytest-xdist has its own temporary folder below the run's
    root = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "shared-cache"

    @contextlib.contextmanager
    def switched_on() -> Iterator[Path]:
        with pytest.MonkeyPatch.context() as patch:
            patch.setenv("XDG_CACHE_HOME", str(root))
            patch.delenv("VERIFY_NO_CACHE", raising=False)
            yield root

    return switched_on
