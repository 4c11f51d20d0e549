"""Shared fixtures of the simulation tests: bundled cases and sampled model constants."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from verify.case import load_case
from verify.disturbance import RandomSine
from verify.model.workspace import ModelData, sample_states

SAMPLES = 50_000


@functools.cache
def _case(name: str):
    return load_case(name)


@functools.cache
def _sampled_constants(name: str) -> dict[str, float]:
    """Model constants by dense seeded sampling, for the small two-link arms only.

    Not certified (the bounds stage does that): the largest sampled value of a
    smooth function over 50 000 seeded states of the joint box (and seeded
    unit vectors) is within a hair of its supremum, which is all the
    Lyapunov-like sequences need.  beta1, beta2: extreme eigenvalues of M;
    k_c: sup ||C(q, v)|| over |v| = 1; k_g: sup ||G||; beta = beta2 sup||qddot_d||
    + sup ||d_k|| (Tayebi's disturbance r_k a sin t with r_k <= 1).
    """
    case = _case(name)
    model = case.model
    data = ModelData(model)
    q, v = sample_states(model, SAMPLES, seed=7)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    eig = np.linalg.eigvalsh(data.M(q))
    times = np.linspace(0.0, case.trajectory.T, 20_001)
    acceleration = float(np.max(np.linalg.norm(case.trajectory.evaluate(times, 2), axis=1)))
    disturbance = 0.0
    if isinstance(case.disturbance, RandomSine):
        sine = float(np.max(np.abs(np.sin(times))))
        disturbance = abs(case.disturbance.amplitude) * math.sqrt(model.n) * sine
    beta2 = float(eig.max())
    return {
        "beta1": float(eig.min()),
        "beta2": beta2,
        "k_c": float(np.max(np.linalg.norm(data.C(q, v), ord=2, axis=(1, 2)))),
        "k_g": float(np.max(np.linalg.norm(data.G(q), axis=1))),
        "beta": beta2 * acceleration + disturbance,
    }


@pytest.fixture(scope="session")
def case():
    """Function returning a bundled case by name, loaded once."""
    return _case


@pytest.fixture(scope="session")
def sampled_constants():
    """Function returning the sampled model constants of a bundled case."""
    return _sampled_constants
