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


MASSES_MODEL = """
[model]
name = "masses2"
title = "Two unit masses under a constant load"
form = "closed"

[[joints]]
name = "q1"
range = ["{low}", "{high}"]

[[joints]]
name = "q2"
range = ["{low}", "{high}"]

[parameters]
g0 = {{ value = {load}, unit = "N m" }}

[closed_form]
M = [["1", "0"], ["0", "1"]]
C = [["0", "0"], ["0", "0"]]
G = ["g0", "g0"]
"""

MASSES_CASE = """
[case]
name = "{name}"
model = "masses2.toml"
theorems = ["doilc"]

[gains]
sigma = 2
K_v = 10
K_p = 20
eta = [{eta}, {eta}]

[trajectory]
T = 2
q_d = ["sin(t)", "sin(t)"]

[envelope]
velocity_margin = 1.0

[initial]
policy = "resetting"

[simulation]
iterations = {trials}
dt = {dt}
"""


@pytest.fixture
def masses(tmp_path):
    """Function returning DO-ILC on two unit masses under a constant load g0 (N m).

    The law (13) is the exact computed-torque law of this plant, so each joint's
    error obeys ``eddot + K_v edot + K_p e = g0 - S_k`` from e = 0: with no load
    it stays exactly zero, trial after trial, and V_k = 0.  eta = 400 breaks
    condition 2 (k_v - sigma = 8 < eta / 2), so the learning amplifies the error
    from one trial to the next.
    """

    def build(load: float, eta: float, trials: int, dt: float = 1e-3, box: float = 10.0):
        (tmp_path / "masses2.toml").write_text(MASSES_MODEL.format(low=-box, high=box, load=load))
        name = f"masses-{len(list(tmp_path.glob('*.toml')))}"
        path = tmp_path / f"{name}.toml"
        path.write_text(MASSES_CASE.format(name=name, eta=eta, trials=trials, dt=dt))
        return load_case(path)

    return build
