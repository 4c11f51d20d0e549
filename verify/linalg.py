"""Dense linear algebra that gives the same floats on every processor.

NumPy's ``linalg`` calls LAPACK, whose BLAS runs on OpenBLAS's kernels;
those differ in the last bits between processors
(``OPENBLAS_CORETYPE=Haswell`` against the default), and the bits moved
witnesses and the certified ends computed at them (bouakrif-puma560's
beta1, beta2, l_m) and the sampled eigenvalues of ``verify properties``.
Here every operation is elementwise or a NumPy sum: additions, products,
quotients and square roots are correctly rounded on every processor, so the
same matrix gives the same floats anywhere, whatever else its batch holds.

:func:`eigh`
    eigenvalues and eigenvectors of batches of symmetric matrices, by
    cyclic Jacobi rotations;
:func:`largest_singular`
    largest singular value and its right singular vector, from ``eigh`` of
    ``A^T A``.

Results are estimates: whatever is certified from them (the bounds'
verified shifts, Rayleigh quotients) verifies them.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["eigh", "largest_singular"]

_SWEEPS = 40  # Jacobi converges quadratically: n <= 12 takes under ten sweeps
_EPS = 2.0**-52


@functools.cache
def _rounds(n: int) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """The pairs (p, q), p < q, of a Jacobi sweep in rounds of disjoint pairs (circle method)."""
    players = list(range(n + n % 2))
    rounds = []
    for _ in range(len(players) - 1):
        pairs = [
            tuple(sorted((players[k], players[-1 - k])))
            for k in range(len(players) // 2)
            if max(players[k], players[-1 - k]) < n
        ]
        if pairs:
            rounds.append(tuple(np.array(side, dtype=int) for side in zip(*pairs, strict=True)))
        players = [players[0], players[-1], *players[1:-1]]
    return tuple(rounds)


def eigh(a: np.ndarray, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenvalues and eigenvectors of symmetric float matrices, without LAPACK.

    Cyclic Jacobi (Golub and Van Loan, Matrix Computations, Sec. 8.5) in the
    parallel ordering: a sweep is n - 1 rounds of disjoint pairs ``(p, q)``
    (they commute), each pair with ``|a_pq| > eps sqrt(|a_pp a_qq|)``
    rotated to zero.  A matrix whose sweep rotates nothing is done and left
    out of further sweeps, so each matrix's floats depend on it alone (see
    the module docstring).  The accuracy is that of LAPACK or better
    (Demmel and Veselic, 1992); the results are estimates all the same, and
    every bound built on them verifies them.

    Parameters
    ----------
    a : numpy.ndarray, shape (..., n, n)
        Symmetric matrices (only the upper triangle is read); a matrix with
        a non-finite entry gets NaN eigenvalues.
    vectors : bool
        Whether to accumulate the eigenvectors.

    Returns
    -------
    eigenvalues : numpy.ndarray, shape (..., n)
        Ascending.
    vectors : numpy.ndarray, shape (..., n, n), or None
        Orthonormal columns, ``vectors[..., :, k]`` for ``eigenvalues[..., k]``.
    """
    shape = a.shape
    n = shape[-1]
    upper = np.triu_indices(n, 1)
    work = np.array(a, dtype=float).reshape(-1, n, n)
    work[:, upper[1], upper[0]] = work[:, upper[0], upper[1]]
    finite = np.isfinite(work).all(axis=(1, 2))
    basis = np.zeros_like(work)
    basis[:, np.arange(n), np.arange(n)] = 1.0
    active = np.flatnonzero(finite)
    for _ in range(_SWEEPS):
        if not active.size:
            break
        m = work[active]
        x = (m, basis[active]) if vectors else (m,)
        rotated = np.zeros(active.size, dtype=bool)
        for p, q in _rounds(n):
            apq, app, aqq = m[:, p, q], m[:, p, p], m[:, q, q]
            turn = np.abs(apq) > _EPS * np.sqrt(np.abs(app * aqq))
            rotated |= turn.any(axis=1)
            # a_pq tiny beside a_qq - a_pp overflows theta to +-inf, and t is then 0: no
            # rotation, which is the right one (the angle is below every float's)
            with np.errstate(over="ignore"):
                theta = (aqq - app) / (2.0 * np.where(turn, apq, 1.0))
                t = np.where(theta >= 0.0, 1.0, -1.0) / (np.abs(theta) + np.hypot(theta, 1.0))
            cosine = 1.0 / np.sqrt(1.0 + t * t)
            c = np.where(turn, cosine, 1.0)[:, None, :]
            s = np.where(turn, t * cosine, 0.0)[:, None, :]
            for y in x:  # columns p, q of y J
                yp, yq = y[:, :, p], y[:, :, q]
                y[:, :, p], y[:, :, q] = c * yp - s * yq, s * yp + c * yq
            c, s = np.swapaxes(c, 1, 2), np.swapaxes(s, 1, 2)
            mp, mq = m[:, p, :], m[:, q, :]  # rows p, q of J^T (A J)
            m[:, p, :], m[:, q, :] = c * mp - s * mq, s * mp + c * mq
            zero = np.where(turn, 0.0, m[:, p, q])
            m[:, p, q] = m[:, q, p] = zero
        work[active] = m
        if vectors:
            basis[active] = x[1]
        active = active[rotated]
    values = np.diagonal(work, axis1=1, axis2=2).copy()
    values[~finite] = np.nan
    order = np.argsort(values, axis=1, kind="stable")
    values = np.take_along_axis(values, order, axis=1).reshape(shape[:-1])
    if not vectors:
        return values, None
    return values, np.take_along_axis(basis, order[:, None, :], axis=2).reshape(shape)


def largest_singular(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest singular values and their right singular vectors of float matrices (..., m, n).

    From :func:`eigh` of ``A^T A`` (formed as NumPy sums, not BLAS products),
    so the same on every processor; estimates (the square loses the relative
    accuracy of small singular values, not of the largest).
    """
    gram = (a[..., :, :, None] * a[..., :, None, :]).sum(axis=-3)
    values, vectors = eigh(gram)
    return np.sqrt(np.maximum(values[..., -1], 0.0)), vectors[..., :, -1]
