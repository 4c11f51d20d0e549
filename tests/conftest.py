"""Shared fixtures: bundled models are loaded once per test session.

Hypothesis draws the same examples on every run (the ``verify`` profile, derandomized).
The constants cache is off for the whole session (``VERIFY_NO_CACHE=1``,
inherited by the CLI subprocesses too): no test writes into the user's real
cache, and no test's numbers come from an entry another test left.  The
cache's own tests turn it on against a temporary folder.
"""

from __future__ import annotations

import functools
import os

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
