"""verify.linalg: Jacobi eigenvalues and singular values, the same floats on every processor."""

from __future__ import annotations

import mpmath
import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from verify.linalg import eigh, largest_singular


def _eigenvalues(a: np.ndarray) -> np.ndarray:
    """The eigenvalues of each symmetric matrix, ascending, rounded from 60 digits."""
    with mpmath.workdps(60):
        return np.array(
            [
                sorted(float(e) for e in mpmath.eigsy(mpmath.matrix(m.tolist()), eigvals_only=True))
                for m in a
            ]
        )


_ENTRIES = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, allow_subnormal=False)


def _lapack_misses() -> np.ndarray:
    """The matrix of the docstring, in the batch of three the strategy draws."""
    b = np.zeros((3, 8, 8))
    b[2, 1, 4], b[2, 4, 5] = 2.76595182e-157, 3.0
    return b


@settings(max_examples=200, deadline=None)
@example(b=_lapack_misses())
@given(st.integers(1, 8).flatmap(lambda n: hnp.arrays(np.float64, (3, n, n), elements=_ENTRIES)))
def test_jacobi_diagonalises_to_the_accuracy_of_a_backward_stable_method(b: np.ndarray) -> None:
    """A V = V diag(w), V^T V = I and the eigenvalues LAPACK's, to 64 n^2 eps ||A||.

    Jacobi is backward stable: a rotation errs by O(eps ||A||), a sweep by O(n eps ||A||),
    and it converges quadratically.  Measured on 15,000 random matrices of sizes 2 to 12 and
    scales e^-5 to e^5 (``||A|| <= n max |a_ij|``): at most 0.41 n^2 eps ||A|| for the
    residual, 0.89 n^2 eps for the orthogonality, 0.55 n^2 eps ||A|| from LAPACK's
    eigenvalues (Weyl: both are exact for matrices that close to A).  Degenerate inputs
    (zeros, equal entries, tiny and huge entries) come from hypothesis.

    The referee is mpmath at 60 digits, not LAPACK: hypothesis found a matrix (3 at (5, 6),
    2.8e-157 at (2, 5), zeros elsewhere) whose largest eigenvalue, exactly 3, numpy's
    eigvalsh gives as 3 - 1.9e-10, 3e5 eps off, while Jacobi gives 3 exactly."""
    a = np.triu(b) + np.swapaxes(np.triu(b, 1), 1, 2)
    n = a.shape[-1]
    w, v = eigh(a)
    norm = n * np.abs(a).max(axis=(1, 2))[:, None, None]  # >= ||A||_2; squares may underflow
    bound = 64 * n * n * 2.0**-52 * norm
    assert np.all(np.diff(w, axis=1) >= 0)
    assert np.all(np.abs(np.einsum("kij,kjl->kil", a, v) - v * w[:, None, :]) <= bound)
    assert np.all(np.abs(np.einsum("kji,kjl->kil", v, v) - np.eye(n)) <= 64 * n * n * 2.0**-52)
    assert np.all(np.abs(w - _eigenvalues(a)) <= bound[:, :, 0])
    # each matrix's floats depend on it alone, not on the rest of its batch
    for k in range(3):
        alone, vectors = eigh(a[k : k + 1])
        assert np.array_equal(alone[0], w[k]) and np.array_equal(vectors[0], v[k])
    assert np.array_equal(eigh(a, vectors=False)[0], w)


def test_jacobi_reads_the_upper_triangle_and_marks_non_finite_matrices() -> None:
    a = np.array(
        [[[2.0, 1.0], [99.0, 2.0]], [[1.0, np.inf], [0.0, 1.0]], [[np.nan, 0.0], [0.0, 1.0]]]
    )
    w, _ = eigh(a)
    assert np.all(np.abs(w[0] - [1.0, 3.0]) <= 4 * 2.0**-52 * 3.0)
    assert np.isnan(w[1:]).all()
    assert eigh(np.zeros((0, 4, 4)))[0].shape == (0, 4)


def test_largest_singular_value_and_vector_are_lapacks_to_rounding() -> None:
    """sqrt(lambda_max(A^T A)) by Jacobi: the largest singular value to 64 n^2 eps ||A||
    relative to it (squaring keeps the largest one's relative accuracy), and A x of that norm."""
    a = np.random.default_rng(4).standard_normal((500, 4, 3))
    value, x = largest_singular(a)
    expected = np.linalg.norm(a, ord=2, axis=(1, 2))
    assert np.all(np.abs(value - expected) <= 64 * 9 * 2.0**-52 * expected)
    image = np.linalg.norm(np.einsum("kij,kj->ki", a, x), axis=1)
    assert np.all(np.abs(image - expected) <= 64 * 9 * 2.0**-52 * expected)
    assert np.all(np.abs(np.linalg.norm(x, axis=1) - 1.0) <= 64 * 9 * 2.0**-52)
