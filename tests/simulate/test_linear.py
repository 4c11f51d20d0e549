"""DO-ILC on a linear one-joint plant, against its closed-form solution.

Plant ``m qddot + g0 = tau`` (M = m, C = 0, G = g0 constant) under
Bouakrif et al.'s law (13)-(14) with resetting at q_d(0): the error
e = q_d - q obeys, with zero initial conditions,

    eddot_k + k_v edot_k + k_p e_k = g0 / m - eta sum_{j<k} (edot_j + sigma e_j),

so in Laplace terms ``E_1 = g0 / (m s P(s))`` with ``P = s^2 + k_v s + k_p``
and ``E_{k+1} = R(s) E_k``, ``R = (s^2 + (k_v - eta) s + k_p - eta sigma) / P``:
the trial-to-trial error map.  Stacking the trials gives one linear ODE
``x' = A x`` (x = [e_1, edot_1, ..., e_K, edot_K, 1]) whose solution on the
grid is ``expm(A dt)^i x0`` and whose Lyapunov sequence
``V_k(T) = eta int_0^T z_k^2`` follows exactly from Van Loan's matrix
exponential for ``int_0^T x x^T``.

The simulation stores S_k = sum eta z_j on the grid and interpolates it
linearly, which the continuous law does not: the difference is
second order in the step, and that is what the test checks.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from verify.case import load_case
from verify.simulate import simulate

M, G0 = 2.0, 5.0
SIGMA, K_V, K_P, ETA = 2.0, 10.0, 20.0, 4.0
T, TRIALS = 2.0, 4

MODEL = f"""
[model]
name = "mass1"
title = "One joint with constant inertia and a constant load"
form = "closed"

[[joints]]
name = "q1"
range = ["-10", "10"]

[parameters]
m = {{ value = {M}, unit = "kg m^2" }}
g0 = {{ value = {G0}, unit = "N m" }}

[closed_form]
M = [["m"]]
C = [["0"]]
G = ["g0"]
"""

CASE = """
[case]
name = "linear-doilc-{tag}"
model = "mass1.toml"
theorems = ["doilc"]

[gains]
sigma = {sigma}
K_v = {k_v}
K_p = {k_p}
eta = {eta}

[trajectory]
T = {T}
q_d = ["sin(t)"]

[simulation]
iterations = {trials}
dt = {dt}
"""


def _case(tmp_path, dt: float):
    (tmp_path / "mass1.toml").write_text(MODEL)
    path = tmp_path / f"linear-{dt:g}.toml"
    path.write_text(
        CASE.format(
            tag=f"{dt:g}", sigma=SIGMA, k_v=K_V, k_p=K_P, eta=ETA, T=T, trials=TRIALS, dt=dt
        )
    )
    return load_case(path)


def _stacked() -> tuple[np.ndarray, np.ndarray]:
    """A of the stacked error ODE and x(0)."""
    size = 2 * TRIALS + 1
    A = np.zeros((size, size))
    for k in range(TRIALS):
        e, ed = 2 * k, 2 * k + 1
        A[e, ed] = 1.0
        A[ed, e], A[ed, ed] = -K_P, -K_V
        A[ed, -1] = G0 / M
        for j in range(k):
            A[ed, 2 * j] -= ETA * SIGMA
            A[ed, 2 * j + 1] -= ETA
    x0 = np.zeros(size)
    x0[-1] = 1.0
    return A, x0


def exact_errors(times: np.ndarray) -> np.ndarray:
    """e_k(t_i), shape (TRIALS, len(times)), from the exact flow on the uniform grid."""
    A, x0 = _stacked()
    flow = expm(A * (times[1] - times[0]))
    states = np.empty((len(times), len(x0)))
    states[0] = x0
    for i in range(1, len(times)):
        states[i] = flow @ states[i - 1]
    return states[:, : 2 * TRIALS : 2].T


def exact_lyapunov() -> np.ndarray:
    """V_k(T) = eta int_0^T z_k^2 exactly.

    Van Loan: ``int_0^T x x^T = E22^T E12`` with ``E = expm([[-A, Q], [0, A^T]] T)``
    and ``Q = x0 x0^T``.
    """
    A, x0 = _stacked()
    size = len(x0)
    block = np.block([[-A, np.outer(x0, x0)], [np.zeros((size, size)), A.T]])
    E = expm(block * T)
    gram = E[size:, size:].T @ E[:size, size:]
    values = []
    for k in range(TRIALS):
        c = np.zeros(size)
        c[2 * k], c[2 * k + 1] = SIGMA, 1.0
        values.append(ETA * c @ gram @ c)
    return np.array(values)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("linear")
    return {dt: simulate(_case(folder, dt)) for dt in (1e-3, 5e-4)}


def _errors(result) -> np.ndarray:
    return np.array([t.signals["q_d"][:, 0] - t.signals["q"][:, 0] for t in result.trials])


def test_errors_follow_the_trial_to_trial_map(runs):
    coarse, fine = runs[1e-3], runs[5e-4]
    assert coarse.finished and fine.finished
    exact = exact_errors(coarse.times)
    scale = np.abs(exact).max()
    e_coarse = _errors(coarse)
    e_fine = _errors(fine)[:, ::2]
    # The first trial has no learning input, so only RK4's error separates it.
    assert np.abs(e_coarse[0] - exact[0]).max() < 1e-10 * scale
    gap_coarse = np.abs(e_coarse - exact).max() / scale
    gap_fine = np.abs(e_fine - exact).max() / scale
    assert gap_coarse < 1e-5
    # Halving the step divides the gap by four: what separates the simulation
    # from the continuous law is the linear interpolation of the stored S_k,
    # a second-order effect; removing it by Richardson extrapolation leaves
    # agreement to RK4 and rounding level.
    assert 3.9 < gap_coarse / gap_fine < 4.1
    extrapolated = (4.0 * e_fine - e_coarse) / 3.0
    assert np.abs(extrapolated - exact).max() < 1e-3 * gap_coarse * scale


def test_lyapunov_sequence_is_the_closed_form_one(runs):
    exact = exact_lyapunov()
    # The theorem's conditions hold (psi = 0, k_v - sigma = 8 >= eta / 2 = 2),
    # and the exact sequence does decrease.
    assert np.all(np.diff(exact) < 0)
    for result in runs.values():
        np.testing.assert_allclose(result.lyapunov, exact, rtol=1e-5)
        assert result.verdict == "non-increasing", result.verdict_reason
        assert result.max_increase == 0.0
    # As for the errors, the remaining gap is the second-order interpolation of S_k.
    extrapolated = (4.0 * runs[5e-4].lyapunov - runs[1e-3].lyapunov) / 3.0
    np.testing.assert_allclose(extrapolated, exact, rtol=1e-8)
