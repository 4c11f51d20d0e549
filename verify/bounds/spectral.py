"""Certified eigenvalue bounds for small symmetric interval matrices, batched.

All functions take interval matrices as pairs ``(lo, hi)`` of arrays of
shape ``(..., n, n)`` and treat them as the set of *symmetric* real
matrices between the bounds; the leading axes are a batch.

Eigenvalues of float matrices are Jacobi's (:func:`verify.linalg.eigh`),
not LAPACK's, so that they are the same on every processor.

Upper bounds of lambda_max
    :func:`max_eig_upper` computes the top eigenvalue ``lam`` of the
    midpoint (:func:`top_eigenvalue`), adds the slack
    ``delta = n 2^-44 ||mid||_F`` and *verifies* the result: it proves
    ``mu I - A`` positive definite for every member ``A`` with
    :func:`is_positive_definite`, an interval LDL^T factorisation whose
    pivots all have positive lower bounds (by inclusion monotonicity each
    member's Gaussian elimination has pivots inside the interval pivots;
    positive pivots mean positive leading principal minors, Sylvester's
    criterion).  No error bound of the eigenvalue routine is trusted: where the check
    fails (it has not been seen to), the Gershgorin bound is used instead.
    The closed forms of :func:`top_eigenvalue` are used only where they are
    well conditioned (for n = 3, away from a double top eigenvalue, see
    :func:`closed_form_is_reliable`); elsewhere Jacobi's value is verified,
    so that the bound is ``up(lam + delta)`` with ``lam`` Jacobi's, not a
    closed form that overestimates by ``sqrt(eps)`` and still passes the
    verification.

Lower bounds of lambda_max
    :func:`rayleigh_lower`: ``lambda_max(A) >= x^T A x / x^T x`` for any
    ``x != 0``, evaluated in interval arithmetic with the computed top
    eigenvector ``x`` of the midpoint; valid for every member.

Norms of nonnegative matrices
    :func:`nonnegative_norm_upper` bounds the spectral radius (= 2-norm)
    of an entrywise nonnegative symmetric matrix by the smaller of its
    Frobenius norm and its largest row sum, both rounded upward.  It bounds
    ``||R||_2`` for any symmetric ``R`` with ``|R| <= P`` entrywise, since
    ``||R||_2 = rho(R) <= rho(|R|) <= rho(P)`` (Perron-Frobenius).
"""

from __future__ import annotations

import numpy as np

from verify.bounds import interval as ia
from verify.linalg import eigh

__all__ = [
    "SLACK",
    "assemble",
    "closed_form_is_reliable",
    "gershgorin_upper",
    "is_positive_definite",
    "max_eig_upper",
    "nonnegative_norm_upper",
    "rayleigh_lower",
    "sum_up",
    "top_eigenvalue",
]

SLACK = 2.0**-44
"""Relative slack of the verified shift: ``mu = up(lam + n SLACK (||mid||_F + 1e-300))``."""
_SLACK = SLACK
_DOUBLE_TOP = 2.0**-10  # 1 + det(B)/2 below this: the top two eigenvalues nearly coincide
_NEWTON_STEPS = 12  # from t = 2, 10 reach 1.3e-15 of the root where 1 + r >= _DOUBLE_TOP


def assemble(upper: np.ndarray, n: int) -> np.ndarray:
    """Symmetric matrices from their upper triangles.

    Parameters
    ----------
    upper : numpy.ndarray, shape (..., n (n + 1) / 2)
        Entries in the row-major order of ``numpy.triu_indices(n)``.
    n : int
        Matrix size.

    Returns
    -------
    numpy.ndarray, shape (..., n, n)
    """
    rows, cols = np.triu_indices(n)
    out = np.empty((*upper.shape[:-1], n, n))
    out[..., rows, cols] = upper
    out[..., cols, rows] = upper
    return out


def sum_up(terms: np.ndarray, axis: int = -1) -> np.ndarray:
    """Upper bound of the exact sum of ``terms`` along ``axis`` (each addition rounded up)."""
    terms = np.moveaxis(terms, axis, -1)
    total = terms[..., 0]
    for j in range(1, terms.shape[-1]):
        total = ia.up(total + terms[..., j])
    return total


def gershgorin_upper(a: ia.Interval) -> np.ndarray:
    """Gershgorin bound ``max_i (a_ii + sum_{j != i} |a_ij|)`` over the interval matrix."""
    lo, hi = a
    n = lo.shape[-1]
    magnitude = np.maximum(-lo, hi)
    eye = np.eye(n, dtype=bool)
    terms = np.where(eye, hi, magnitude)
    return sum_up(terms, axis=-1).max(axis=-1)


def nonnegative_norm_upper(p: np.ndarray) -> np.ndarray:
    """Upper bound of the spectral radius of nonnegative symmetric matrices ``p`` (..., n, n)."""
    n = p.shape[-1]
    row_sum = sum_up(p, axis=-1).max(axis=-1)
    squares = ia.up(p * p).reshape(*p.shape[:-2], n * n)
    frobenius = ia.up(np.sqrt(sum_up(squares, axis=-1)))
    return np.minimum(row_sum, frobenius)


def is_positive_definite(a: ia.Interval) -> np.ndarray:
    """True where every symmetric member of the interval matrix is proven positive definite.

    Interval LDL^T on the upper triangle; see the module docstring.
    """
    lo, hi = a
    n = lo.shape[-1]
    # Work on copies of the upper triangle, entry by entry, as 1-d batched intervals.
    entries = {
        (i, j): (lo[..., i, j].copy(), hi[..., i, j].copy()) for i in range(n) for j in range(i, n)
    }
    ok = np.ones(lo.shape[:-2], dtype=bool)
    for k in range(n):
        pivot = entries[(k, k)]
        ok &= pivot[0] > 0.0
        if k == n - 1:
            break
        # A pivot that is not positive already failed; 1 keeps the remaining arithmetic finite.
        safe = (np.where(ok, pivot[0], 1.0), np.where(ok, pivot[1], 1.0))
        scaled = {j: ia.div(entries[(k, j)], safe) for j in range(k + 1, n)}
        for i in range(k + 1, n):
            for j in range(i, n):
                if i == j:
                    update = ia.div(ia.sqr(entries[(k, i)]), safe)
                else:
                    update = ia.mul(entries[(k, i)], scaled[j])
                entries[(i, j)] = ia.sub(entries[(i, j)], update)
    return ok


def top_eigenvalue(a: np.ndarray) -> np.ndarray:
    """Approximate largest eigenvalues of symmetric float matrices (..., n, n).

    Closed forms for n <= 3 (a vectorised formula is ten times faster than
    LAPACK's per-matrix calls); they lose accuracy when the two largest
    eigenvalues nearly coincide, which verification detects.  Only basic
    operations and ``sqrt`` enter (correctly rounded), so the value, which
    becomes a certified bound once verified, has the same bits on every
    processor: for n = 3 the largest root of Smith's cubic by Newton's
    method, not through ``arccos`` and ``cos``, whose bits depend on the
    processor (:mod:`verify.bounds.elementary`).
    """
    n = a.shape[-1]
    if n == 1:
        return a[..., 0, 0].copy()
    if n == 2:
        x, y, z = a[..., 0, 0], a[..., 0, 1], a[..., 1, 1]
        half = 0.5 * (x - z)
        return 0.5 * (x + z) + np.sqrt(half * half + y * y)
    if n == 3:
        q, p, r = _smith(a)
        return np.where(p > 0.0, q + p * _largest_root(np.clip(r, -1.0, 1.0)), q)
    return eigh(a, vectors=False)[0][..., -1]


def _largest_root(r: np.ndarray) -> np.ndarray:
    """The largest root ``t`` of ``t^3 - 3 t = 2 r`` for ``|r| <= 1`` (``2 cos(arccos(r) / 3)``).

    Newton's method from ``t = 2``, where the cubic is at least 0: right of
    its largest root the cubic is increasing and convex, so the iterates
    decrease to the root, quadratically once near it; the steps stop
    changing within ``_NEWTON_STEPS`` wherever the closed form is
    reliable (the two largest roots apart by at least 0.05).
    """
    t = np.full_like(r, 2.0)
    for _ in range(_NEWTON_STEPS):
        slope = 3.0 * (t * t - 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = (t * (t * t - 3.0) - 2.0 * r) / slope
        t = np.where(slope > 0.0, np.maximum(t - step, 1.0), t)
    return t


def _smith(a: np.ndarray):
    """Smith's parametrisation of symmetric 3 x 3 matrices: ``q, p, det(B) / 2``."""
    x, y, z = a[..., 0, 0], a[..., 1, 1], a[..., 2, 2]
    u, v, w = a[..., 0, 1], a[..., 0, 2], a[..., 1, 2]
    q = (x + y + z) / 3.0
    off = u * u + v * v + w * w
    p = np.sqrt(((x - q) ** 2 + (y - q) ** 2 + (z - q) ** 2 + 2.0 * off) / 6.0)
    scale = np.where(p > 0.0, p, 1.0)
    bx, by, bz = (x - q) / scale, (y - q) / scale, (z - q) / scale
    bu, bv, bw = u / scale, v / scale, w / scale
    det = bx * (by * bz - bw * bw) - bu * (bu * bz - bw * bv) + bv * (bu * bw - by * bv)
    return q, p, 0.5 * det


def closed_form_is_reliable(a: np.ndarray) -> np.ndarray:
    """Where :func:`top_eigenvalue`'s closed form is well conditioned, for matrices (..., n, n).

    For n = 3 the top eigenvalue is ``q + 2 p cos(arccos(r) / 3)``; near
    ``r = -1`` (a double top eigenvalue) ``arccos`` amplifies the rounding
    of ``r`` by ``1 / sqrt(1 - r^2)``, so an error of order ``sqrt(eps) p``
    results.  With ``1 + r >= 2^-10`` the amplification is at most about 23,
    far inside the verification slack ``n 2^-44 ||A||_F`` (``2^-44`` is 256
    ulps).  Sizes 1 and 2 are always reliable; larger ones use Jacobi anyway.
    """
    if a.shape[-1] != 3:
        return np.ones(a.shape[:-2], dtype=bool)
    _, p, r = _smith(a)
    return (p == 0.0) | (1.0 + np.clip(r, -1.0, 1.0) >= _DOUBLE_TOP)


def _verified_shift(a: ia.Interval, centre: np.ndarray, top: np.ndarray):
    """``mu = top + slack`` and whether ``mu I - A`` is proven positive definite."""
    lo, hi = a
    n = lo.shape[-1]
    frobenius = np.sqrt((centre * centre).sum(axis=(-2, -1)))
    mu = ia.up(top + n * _SLACK * (frobenius + 1e-300))
    shifted_lo = -hi
    shifted_hi = -lo
    diagonal = np.arange(n)
    shifted_lo[..., diagonal, diagonal] = ia.down(mu[..., None] - hi[..., diagonal, diagonal])
    shifted_hi[..., diagonal, diagonal] = ia.up(mu[..., None] - lo[..., diagonal, diagonal])
    return mu, is_positive_definite((shifted_lo, shifted_hi))


def max_eig_upper(a: ia.Interval) -> np.ndarray:
    """Verified upper bound of lambda_max over the symmetric members of ``a`` (..., n, n)."""
    lo, hi = a
    shape = lo.shape[:-2]
    n = lo.shape[-1]
    flat_lo = lo.reshape(-1, n, n)
    flat_hi = hi.reshape(-1, n, n)
    centre = ia.mid((flat_lo, flat_hi))
    with np.errstate(all="ignore"):
        finite = np.isfinite(centre).all(axis=(-2, -1))
        centre = np.where(finite[:, None, None], centre, 0.0)
        mu, verified = _verified_shift((flat_lo, flat_hi), centre, top_eigenvalue(centre))
        retry = np.flatnonzero(finite & ~(verified & closed_form_is_reliable(centre)))
        if retry.size:  # the closed form was not (known to be) accurate enough: ask Jacobi
            top = eigh(centre[retry], vectors=False)[0][:, -1]
            mu[retry], verified[retry] = _verified_shift(
                (flat_lo[retry], flat_hi[retry]), centre[retry], top
            )
        bound = np.where(finite & verified, mu, gershgorin_upper((flat_lo, flat_hi)))
    return bound.reshape(shape)


def rayleigh_lower(a: ia.Interval, x: np.ndarray) -> np.ndarray:
    """Lower bound of ``x^T A x / x^T x`` over the members, hence of their lambda_max.

    Parameters
    ----------
    a : interval matrices, shape (..., n, n)
    x : numpy.ndarray, shape (..., n)
        Nonzero vectors (e.g. approximate top eigenvectors).
    """
    lo, hi = a
    n = lo.shape[-1]
    numerator = (np.zeros(lo.shape[:-2]), np.zeros(lo.shape[:-2]))
    denominator = (np.zeros(lo.shape[:-2]), np.zeros(lo.shape[:-2]))
    for i in range(n):
        xi = (x[..., i], x[..., i])
        denominator = ia.add(denominator, ia.sqr(xi))
        numerator = ia.add(numerator, ia.mul(ia.sqr(xi), (lo[..., i, i], hi[..., i, i])))
        for j in range(i + 1, n):
            xx = ia.mul(xi, (x[..., j], x[..., j]))
            term = ia.mul(xx, (lo[..., i, j], hi[..., i, j]))
            numerator = ia.add(numerator, ia.add(term, term))
    return ia.sanitize(ia.div(numerator, denominator))[0]
