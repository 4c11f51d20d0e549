"""Harmonic enclosures: sampled angles and rotated matrices lie inside, point angles are sharp."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.bounds.harmonic import harmonic, rotate


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
    st.floats(-4.0, 4.0),
    st.floats(0.0, 2.0),
)
def test_harmonic_contains_samples(coefficients, start, width):
    a0, a1, a2 = coefficients
    radius = 0.1 * abs(a1)
    phi = (np.array([start]), np.array([start + width]))
    low, high = harmonic(
        (np.array([a0]), np.array([a0])),
        (np.array([a1 - radius]), np.array([a1 + radius])),
        (np.array([a2]), np.array([a2])),
        phi,
    )
    angles = np.linspace(start, start + width, 257)
    for b1 in (a1 - radius, a1, a1 + radius):
        values = a0 + b1 * np.cos(angles) + a2 * np.sin(angles)
        slack = 1e-12 * (1 + abs(a0) + abs(b1) + abs(a2))
        assert low[0] <= values.min() + slack
        assert values.max() - slack <= high[0]
    # exact for point coefficients: the enclosure reaches the sampled range
    if radius == 0.0 and width > 0.0:
        assert high[0] - low[0] <= (values.max() - values.min()) + 1e-6 * (1 + abs(a1) + abs(a2))


def _rotation(k: int, theta: float) -> np.ndarray:
    """The right-handed rotation by ``theta`` about coordinate axis ``k``."""
    i, j = (k + 1) % 3, (k + 2) % 3
    r = np.eye(3)
    r[i, i] = r[j, j] = np.cos(theta)
    r[j, i], r[i, j] = np.sin(theta), -np.sin(theta)
    return r


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2), st.floats(-4.0, 4.0), st.floats(0.0, 1.5), st.integers(0, 2**32 - 1))
def test_rotate_contains_rotated_matrices(k, start, width, seed):
    matrix = np.random.default_rng(seed).uniform(-2.0, 2.0, (6, 6))
    low, high = rotate(
        (matrix[None], matrix[None]), k, (np.array([start]), np.array([start + width]))
    )
    for theta in np.linspace(start, start + width, 33):
        block = np.kron(np.eye(2), _rotation(k, theta))
        rotated = block @ matrix @ block.T
        assert np.all(low[0] <= rotated + 1e-12) and np.all(rotated - 1e-12 <= high[0])
    if width == 0.0:
        assert np.all(high[0] - low[0] <= 1e-12)
