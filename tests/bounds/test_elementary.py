"""The elementary functions from basic operations: within their proven errors, the same bits
without the processor's vector and FMA paths, refereed by python-flint at 200 bits."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import flint
import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from verify.bounds import elementary as el

flint.ctx.prec = 200
U = 2.0**-53


def _largest_error(x: np.ndarray, ours: np.ndarray, exact) -> float:
    return max(
        abs(float(exact(flint.arb(float(a))) - flint.arb(float(b))))
        for a, b in zip(x, ours, strict=True)
    )


def _trig_errors(x: np.ndarray) -> tuple[float, float]:
    s, c = el.sincos(x)
    return _largest_error(x, s, flint.arb.sin), _largest_error(x, c, flint.arb.cos)


def test_sin_and_cos_are_within_their_proven_error() -> None:
    """Measured at most 1.7 u (sin) and 1.3 u (cos) absolute; the bound is 16 u."""
    rng = np.random.default_rng(11)
    x = np.concatenate(
        [
            rng.uniform(-50.0, 50.0, 6000),
            np.arange(-400, 401) * (np.pi / 2),  # near the reduction's hardest points
            np.arange(-400, 401) * (np.pi / 4),  # at the ends of the reduced range
            rng.uniform(-el.TRIG_LIMIT, el.TRIG_LIMIT, 1000),
            np.array([0.0, -0.0, 1e-300, 5e-324, el.TRIG_LIMIT, -el.TRIG_LIMIT]),
        ]
    )
    worst_s, worst_c = _trig_errors(x)
    assert worst_s <= el.TRIG_ERROR and worst_c <= el.TRIG_ERROR
    # far inside the bound: a coefficient or a reduction constant off by one unit shows here
    assert worst_s <= 4 * U and worst_c <= 4 * U, (worst_s / U, worst_c / U)


@given(st.floats(-el.TRIG_LIMIT, el.TRIG_LIMIT, allow_nan=False))
def test_sin_and_cos_property(x: float) -> None:
    worst_s, worst_c = _trig_errors(np.array([x]))
    assert worst_s <= el.TRIG_ERROR and worst_c <= el.TRIG_ERROR


def test_trig_outside_the_reduction_range_and_nan_give_nan() -> None:
    s, c = el.sincos(np.array([np.nextafter(el.TRIG_LIMIT, np.inf), -1e300, np.inf, np.nan]))
    assert np.isnan(s).all() and np.isnan(c).all()
    assert float(el.tan(0.5)) == float(el.sin(0.5)) / float(el.cos(0.5))


def _exp_error(x: np.ndarray) -> float:
    worst = 0.0
    for a, b in zip(x, el.exp(x), strict=True):
        exact = flint.arb(float(a)).exp()
        worst = max(worst, abs(float((flint.arb(float(b)) - exact) / exact)))
    return worst


def test_exp_is_within_its_proven_error() -> None:
    """Measured at most 1.5 u relative where the result is normal; the bound is 2^7 u."""
    rng = np.random.default_rng(12)
    x = np.concatenate(
        [
            rng.uniform(-708.0, 709.7, 5000),
            rng.uniform(-1.0, 1.0, 2000),
            np.arange(-1000, 1001) * np.log(2.0) / 2,  # at the reduction's ends
        ]
    )
    worst = _exp_error(x)
    assert worst <= el.EXP_ERROR
    assert worst <= 4 * U, worst / U


def test_exp_at_its_ends() -> None:
    values = el.exp(np.array([709.78, 709.8, 1e308, np.inf, -745.3, -np.inf, np.nan, 0.0]))
    assert np.isfinite(values[0]) and values[0] > 1.79e308
    assert list(values[1:4]) == [np.inf] * 3
    assert list(values[4:6]) == [0.0, 0.0] and np.isnan(values[6]) and values[7] == 1.0
    # subnormal results: within 2^-1074 of the truth
    for a in (-740.0, -744.0, -709.0):
        exact = flint.arb(a).exp()
        assert abs(float(flint.arb(float(el.exp(a))) - exact)) <= 2.0**-1074 + float(exact) * 1e-15


def test_log_within_its_measured_error_and_at_its_ends() -> None:
    rng = np.random.default_rng(13)
    x = np.concatenate([10.0 ** rng.uniform(-300, 300, 4000), rng.uniform(0.5, 2.0, 2000)])
    x = x[np.abs(x - 1.0) > 1e-3]
    worst = max(
        abs(float((flint.arb(float(b)) - flint.arb(float(a)).log()) / flint.arb(float(a)).log()))
        for a, b in zip(x, el.log(x), strict=True)
    )
    assert worst <= 4 * U, worst / U
    ends = el.log(np.array([0.0, -1.0, np.inf, np.nan, 1.0, 2.0]))
    assert ends[0] == -np.inf and np.isnan(ends[1]) and ends[2] == np.inf and np.isnan(ends[3])
    assert ends[4] == 0.0 and ends[5] == float(np.float64(0.6931471805599453))


_BITS = """
import hashlib, numpy as np
from verify.bounds import elementary as el
x = np.random.default_rng(14).uniform(-60.0, 60.0, 200003)
parts = [*el.sincos(x), el.exp(x * 11.0), el.log(np.abs(x)), el.tan(x)]
print(hashlib.sha256(b"".join(p.tobytes() for p in parts)).hexdigest())
"""

# glibc picks FMA and AVX variants of sin, cos, exp and log by the processor, NumPy SVML
# for exp and log on AVX-512: these settings turn both off, as on a processor without them.
_NO_VECTOR_PATHS = {
    "GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX,-AVX512F",
    "NPY_DISABLE_CPU_FEATURES": " ".join(
        name
        for name, present in np._core._multiarray_umath.__cpu_features__.items()
        if present and name.startswith(("AVX", "FMA", "F16C", "X86_V3", "X86_V4"))
    ),
}


def test_the_same_bits_without_the_processors_vector_and_fma_paths() -> None:
    """On this project's reference machine ``np.cos`` and ``np.exp`` give other bits under
    these settings (measured); the functions here do not."""
    x = np.random.default_rng(14).uniform(-60.0, 60.0, 200003)
    parts = [*el.sincos(x), el.exp(x * 11.0), el.log(np.abs(x)), el.tan(x)]
    here = hashlib.sha256(b"".join(p.tobytes() for p in parts)).hexdigest()
    run = subprocess.run(
        [sys.executable, "-c", _BITS],
        env={**os.environ, **_NO_VECTOR_PATHS},
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert run.stdout.strip() == here
