"""Shared fixtures: bundled models are loaded once per test session."""

from __future__ import annotations

import functools

import pytest

from verify.model import load_model


@functools.cache
def _model(name: str):
    return load_model(name)


@pytest.fixture(scope="session")
def bundled():
    """Function returning a bundled model by name, loaded once."""
    return _model
