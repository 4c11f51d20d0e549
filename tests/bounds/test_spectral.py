"""Verified eigenvalue bounds of symmetric interval matrices.

No tolerance here is a guess: containment of the exact top eigenvalue of a
float matrix is checked in exact rational arithmetic (python-flint: ``mu I -
A`` positive definite by Sylvester's criterion), and tightness is the slack
of the proof itself, ``up(lam + n 2^-44 (||A||_F + 1e-300))`` with ``lam``
the eigenvalue the code verifies, so the tests pass on every OpenBLAS kernel.
"""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np
import pytest

from verify.bounds import interval as ia
from verify.bounds import spectral
from verify.linalg import eigh


def _exceeds_lambda_max(mu: float, a: np.ndarray) -> bool:
    """Exactly: mu > lambda_max(a) for the float matrix a (all minors of mu I - a positive)."""
    n = a.shape[0]
    exact = [
        [Fraction(float(mu) if i == j else 0.0) - Fraction(float(a[i, j])) for j in range(n)]
        for i in range(n)
    ]
    for k in range(1, n + 1):
        minor = flint.fmpq_mat(
            k, k, [flint.fmpq(x.numerator, x.denominator) for row in exact[:k] for x in row[:k]]
        )
        if not minor.det() > 0:
            return False
    return True


def _proof_slack(a: np.ndarray, top: np.ndarray) -> np.ndarray:
    """The verified shift the code constructs from ``top`` (spectral.max_eig_upper)."""
    n = a.shape[-1]
    frobenius = np.sqrt((a * a).sum(axis=(-2, -1)))
    return ia.up(top + n * spectral.SLACK * (frobenius + 1e-300))


def _random_interval_matrices(count: int, n: int, radius: float, seed: int):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((count, n, n))
    a = a + np.swapaxes(a, 1, 2)
    r = radius * rng.random((count, n, n))
    r = r + np.swapaxes(r, 1, 2)
    return a - r, a + r


def _symmetric_members(lo: np.ndarray, hi: np.ndarray, rng) -> np.ndarray:
    t = rng.random(lo.shape)
    t = np.triu(t) + np.swapaxes(np.triu(t, 1), -1, -2)
    return lo + t * (hi - lo)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_max_eig_upper_bounds_every_member_and_is_tight(n: int) -> None:
    lo, hi = _random_interval_matrices(300, n, 1e-3, n)
    bound = spectral.max_eig_upper((lo, hi))
    rng = np.random.default_rng(n)
    for _ in range(20):
        member = _symmetric_members(lo, hi, rng)
        assert np.all(np.linalg.eigvalsh(member)[:, -1] <= bound)
    # Point matrices: the bound exceeds the exact eigenvalue and is the proof's own shift
    # of the eigenvalue it verified (the closed form where reliable, else Jacobi's).
    centre = 0.5 * (lo + hi)
    tight = spectral.max_eig_upper((centre, centre))
    closed = _proof_slack(centre, spectral.top_eigenvalue(centre))
    jacobi = _proof_slack(centre, eigh(centre, vectors=False)[0][:, -1])
    assert np.all((tight == closed) | (tight == jacobi))
    assert all(_exceeds_lambda_max(tight[k], centre[k]) for k in range(0, 300, 10))


def test_closed_form_is_within_the_verification_slack_where_reliable() -> None:
    """Where the closed form is used, it is off LAPACK's value by less than the slack.

    The slack n 2^-44 ||A||_F (256 ulps per unit of n ||A||_F) is what lets the
    verification succeed; LAPACK's backward error is a few ulps of ||A||.
    """
    for n in (1, 2, 3):
        lo, _ = _random_interval_matrices(2000, n, 0.0, 10 + n)
        reliable = spectral.closed_form_is_reliable(lo)
        assert reliable.mean() > 0.99
        expected = np.linalg.eigvalsh(lo)[:, -1]
        slack = n * spectral.SLACK * np.sqrt((lo * lo).sum(axis=(1, 2)))
        error = np.abs(spectral.top_eigenvalue(lo) - expected)
        assert np.all(error[reliable] <= slack[reliable])


def test_nearly_double_top_eigenvalue_is_still_verified() -> None:
    """Where the closed form loses digits (lambda_1 ~ lambda_2), Jacobi's value is verified.

    On AVX-512 kernels the closed form overestimated by 1.2e-8 and its value
    passed the verification (sound, but 1e3 times the slack): the bound is now
    the proof's shift of Jacobi's eigenvalue, on every kernel.
    """
    q, _ = np.linalg.qr(np.random.default_rng(3).standard_normal((3, 3)))
    a = q @ np.diag([2.0, 2.0 - 1e-9, -1.0]) @ q.T
    a = 0.5 * (a + a.T)
    assert not spectral.closed_form_is_reliable(a[None])[0]
    bound = spectral.max_eig_upper((a[None], a[None]))[0]
    assert _exceeds_lambda_max(bound, a)
    assert bound == _proof_slack(a[None], eigh(a[None], vectors=False)[0][:, -1])[0]


def test_rayleigh_lower_bounds_lambda_max_of_every_member() -> None:
    lo, hi = _random_interval_matrices(300, 3, 1e-2, 4)
    centre = 0.5 * (lo + hi)
    vectors = np.linalg.eigh(centre)[1][:, :, -1]
    lower = spectral.rayleigh_lower((lo, hi), vectors)
    rng = np.random.default_rng(5)
    for _ in range(20):
        member = _symmetric_members(lo, hi, rng)
        assert np.all(lower <= np.linalg.eigvalsh(member)[:, -1])


def test_nonnegative_norm_bounds_every_dominated_matrix() -> None:
    rng = np.random.default_rng(6)
    p = rng.random((500, 3, 3))
    p = p + np.swapaxes(p, 1, 2)
    bound = spectral.nonnegative_norm_upper(p)
    for _ in range(20):
        signs = rng.choice([-1.0, 1.0], p.shape)
        signs = np.triu(signs) + np.swapaxes(np.triu(signs, 1), 1, 2)
        r = signs * p * rng.random(p.shape) ** 0.1
        r = np.triu(r) + np.swapaxes(np.triu(r, 1), 1, 2)
        assert np.all(np.abs(np.linalg.eigvalsh(r)).max(axis=1) <= bound)


def test_positive_definiteness_check() -> None:
    eye = np.eye(3)[None]
    assert spectral.is_positive_definite((eye - 0.1, eye + 0.1))[0]
    indefinite = np.diag([1.0, 1.0, -1e-9])[None]
    assert not spectral.is_positive_definite((indefinite, indefinite))[0]
    # [I - 0.6, I + 0.6] holds diag 0.4 with off-diagonal 0.6, of eigenvalue 0.4 - 0.6 < 0.
    assert not spectral.is_positive_definite((eye - 0.6, eye + 0.6))[0]


def test_gershgorin_is_an_upper_bound() -> None:
    lo, hi = _random_interval_matrices(300, 4, 0.1, 7)
    bound = spectral.gershgorin_upper((lo, hi))
    member = _symmetric_members(lo, hi, np.random.default_rng(8))
    assert np.all(np.linalg.eigvalsh(member)[:, -1] <= bound)
