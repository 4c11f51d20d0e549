"""Verified eigenvalue bounds of symmetric interval matrices."""

from __future__ import annotations

import numpy as np
import pytest

from verify.bounds import spectral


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
    # Point matrices: the verified bound is within a few 1e-13 of LAPACK.
    centre = 0.5 * (lo + hi)
    tight = spectral.max_eig_upper((centre, centre))
    top = np.linalg.eigvalsh(centre)[:, -1]
    scale = np.abs(centre).max(axis=(1, 2))
    assert np.all(tight >= top)
    assert np.all(tight - top <= 1e-11 * scale)


def test_closed_form_top_eigenvalue_matches_lapack() -> None:
    for n in (1, 2, 3):
        lo, _ = _random_interval_matrices(2000, n, 0.0, 10 + n)
        expected = np.linalg.eigvalsh(lo)[:, -1]
        assert np.allclose(spectral.top_eigenvalue(lo), expected, rtol=1e-10, atol=1e-10)


def test_nearly_double_top_eigenvalue_is_still_verified() -> None:
    """Where the closed form loses digits (lambda_1 ~ lambda_2), LAPACK's value is verified."""
    q, _ = np.linalg.qr(np.random.default_rng(3).standard_normal((3, 3)))
    a = q @ np.diag([2.0, 2.0 - 1e-9, -1.0]) @ q.T
    a = 0.5 * (a + a.T)
    bound = spectral.max_eig_upper((a[None], a[None]))[0]
    assert 2.0 - 1e-12 <= bound <= 2.0 + 1e-11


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
