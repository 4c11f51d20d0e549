"""RODAS3 on the fast path: its order, its stability where RK4 fails, and when it is chosen.

The loops here are linear ODEs written as a :class:`ClosedLoop` by hand, so
the exact solution is known and the fast path runs them exactly as it runs a
robot's loop (tabulated signals, the input on the grid, mapaccum), in
CasADi's virtual machine (no compiler needed; the numbers are the same).
"""

from __future__ import annotations

from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.simulate import rosenbrock
from verify.simulate.integrate import (
    RK4,
    RK4_LIMIT,
    STIFF,
    STIFF_SUBSTEPS,
    FastPath,
    Functions,
    Stepping,
    sample_indices,
)
from verify.simulate.loop import ClosedLoop
from verify.simulate.run import _method

SLOPE = 0.5
"""du/dt of the test input u(t) = SLOPE t: linear, so the grid interpolation is exact."""

P = np.array([[1.0, 0.3], [-0.2, 1.0]])
"""A fixed change of variables that couples the two modes (y = P z)."""


def _symbols() -> tuple[ca.SX, ...]:
    """t, the two states y, the input u, the draw p and the signals s (sin t, cos t)."""
    return (ca.SX.sym("t"), ca.SX.sym("y", 2), ca.SX.sym("u", 1), ca.SX.sym("p"), ca.SX.sym("s", 2))


def _closed_loop(t, y, u, p, s, rhs) -> ClosedLoop:
    """The two-state loop ``y' = rhs``, its outputs y and its stiffness ||J||_inf."""
    norm = ca.mmax(ca.sum2(ca.fabs(ca.jacobian(rhs, y))))
    return ClosedLoop(
        f=ca.Function("f", [t, y, u, p, s], [rhs]),
        outputs=ca.Function("y", [t, y, u, p, s], [y]),
        stiffness=ca.Function("stiffness", [t, y, u, p, s], [norm]),
        signals=ca.Function("s", [t], [ca.vertcat(ca.sin(t), ca.cos(t))]),
        layout={"y": slice(0, 2)},
        nx=2,
        nu=1,
        ns=2,
        n_extra=0,
        n_quad=0,
        hold=False,
    )


def _loop(lam1: float, lam2: float) -> ClosedLoop:
    """y = P z with z1' = lam1 (z1 - sin t) + cos t + (u - SLOPE t), z2' = lam2 z2.

    Exact: z1 = sin t + e^{lam1 t} z1(0), z2 = e^{lam2 t} z2(0).  The first
    mode depends on time through the signals (sin t, cos t), explicitly (t)
    and through the input, so the step's f_t term is exercised; the second
    is the stiff one.  The coupling by P makes the linear systems of the
    step full 2 x 2 ones.
    """
    t, y, u, p, s = _symbols()
    z = ca.solve(ca.DM(P), y)
    zdot = ca.vertcat(lam1 * (z[0] - s[0]) + s[1] + (u - SLOPE * t), lam2 * z[1])
    rhs = ca.mtimes(ca.DM(P), zdot)
    return _closed_loop(t, y, u, p, s, rhs)


def _path(loop: ClosedLoop, steps: int, T: float) -> FastPath:
    times = np.linspace(0.0, T, steps + 1)
    functions = Functions(loop, steps, len(sample_indices(steps)), "test", compiled=False)
    return FastPath(loop, times, functions)


Z0 = np.array([0.7, 1.0])


def _exact(times: np.ndarray, lam1: float, lam2: float) -> np.ndarray:
    z = np.stack([np.sin(times) + np.exp(lam1 * times) * Z0[0], np.exp(lam2 * times) * Z0[1]])
    return (P @ z).T


def _run(path: FastPath, substeps: int, method: str) -> np.ndarray:
    U = SLOPE * path.times[:, None]
    return path.run(P @ Z0, U, 0.0, substeps, method)


def test_rodas3_is_third_order_on_a_stiff_linear_system():
    """Errors at T after steps h, h/2, h/4 fall by 2^3 = 8 each.

    On a linear constant-coefficient system a step is ``R(hA)`` on each mode
    plus the forcing's quadrature: the smooth mode (lam1 = -1) has global
    error C h^3 (1 + O(h |lam1|)); at h = 0.02 the relative correction is a
    few per cent, so the ratios lie within 8 * (1 +- 0.06).  The stiff mode
    (lam2 = -1e4, h lam2 = -200 .. -50) is damped by |R(h lam2)| <= 0.05 per
    step, as is the exact one, so after 50 steps neither contributes (on the
    first grid points it does: R(-200) = -0.012 against e^-200).  A
    missing or wrong f_t (the t, input and signal derivatives) would leave
    first or second order.
    """
    lam1, lam2 = -1.0, -1e4
    path = _path(_loop(lam1, lam2), 50, 1.0)
    exact = _exact(path.times, lam1, lam2)
    errors = [np.abs(_run(path, m, STIFF)[-1] - exact[-1]).max() for m in (1, 2, 4)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(np.abs(ratios / 2**rosenbrock.ORDER - 1) < 0.06), ratios
    assert errors[0] < 1e-5


def _stability(z: float) -> float:
    """RODAS3's R(z) from its coefficients: one step on y' = lam y with z = h lam, y0 = 1."""
    stages: list[float] = []
    for i in range(len(rosenbrock.WEIGHTS)):
        where = 1.0 + sum(a * stages[j] for j, a in enumerate(rosenbrock.STAGE_A[i]))
        rhs = z * where + sum(c * stages[j] for j, c in enumerate(rosenbrock.STAGE_C[i]))
        stages.append(rhs / (1.0 / rosenbrock.GAMMA - z))
    return 1.0 + sum(w * k for w, k in zip(rosenbrock.WEIGHTS, stages, strict=True))


def test_rodas3_is_l_stable():
    """|R(z)| < 1 on the negative real axis and R(z) -> 0 as z -> -infinity (stiffly accurate)."""
    for z in -np.logspace(-3, 8, 45):
        assert abs(_stability(z)) < 1.0
    assert abs(_stability(-1e12)) < 1e-10
    # order 3: R(z) = e^z + O(z^4)
    for z in (-1e-2, -2e-2):
        assert abs(_stability(z) - np.exp(z)) < abs(z) ** 4


def test_rodas3_decays_where_rk4_blows_up():
    """y' = -1e5 y at h = 1e-3 (h lam = -100): RK4 multiplies by 4.2e6 a step, RODAS3 by R(-100).

    RK4's factor is 1 + z + z^2/2 + z^3/6 + z^4/24 = 4.0e6 at z = -100; the
    fast path's RODAS3 states must be R(-100)^k times the start to rounding
    (a few ulps per step).
    """
    lam = -1e5
    path = _path(_loop(lam, lam), 20, 0.02)
    y0 = P @ Z0
    U = np.zeros((21, 1))
    fast = path.run(y0, U, 0.0, 1, RK4)
    assert not np.all(np.isfinite(fast)) or np.abs(fast[-1]).max() > 1e50
    rodas = path.run(y0, U, 0.0, 1, STIFF)
    factor = _stability(-100.0)
    assert abs(factor) < 0.03
    # mode 2 is unforced (mode 1 follows sin t): its states are the powers of R(-100)
    z = np.linalg.solve(P, rodas.T)
    assert np.abs(z[1, 1:] / Z0[1] - factor ** np.arange(1, 21)).max() < 1e-13


@pytest.mark.parametrize(
    ("lam", "expected"),
    [(-1e3, Stepping(RK4, 1)), (-2e4, Stepping(RK4, 8)), (-1e5, Stepping(STIFF, STIFF_SUBSTEPS))],
)
def test_the_stiffness_control_chooses_rk4_or_rodas3(lam, expected):
    """The choice from ||J||_inf = |lam| (both modes lam: J = lam I) at dt = 1 ms.

    * -1e3: h ||J|| = 1 <= 2.5, one RK4 step;
    * -2e4: 20 / 8 = 2.5, eight RK4 steps, within RK4_LIMIT = 32;
    * -1e5: 100 / 64 <= 2.5 < 100 / 32, 64 steps, above the limit and costlier
      than STIFF_SUBSTEPS RODAS3 steps: RODAS3.
    """
    path = _path(_loop(lam, lam), 100, 0.1)
    rho = path.stiffness(np.tile(P @ Z0, (101, 1)), np.zeros((101, 1)), 0.0)
    needed = path.needed(rho)
    assert (needed <= RK4_LIMIT) == (expected.method == RK4)
    X, chosen, measured = path.stable_run(
        P @ Z0, SLOPE * path.times[:, None], 0.0, Stepping(RK4, 1), lambda X: False
    )
    assert chosen == expected
    assert chosen.substeps == (needed if chosen.method == RK4 else STIFF_SUBSTEPS)
    assert np.isfinite(X).all() and measured == pytest.approx(rho)


def test_a_stiff_trial_keeps_the_stiff_method_and_the_floor_keeps_rk4():
    """The choice only climbs: a hint of RODAS3 stays RODAS3; a caller's floor of 64 keeps RK4."""
    path = _path(_loop(-1e3, -1e3), 100, 0.1)
    U = SLOPE * path.times[:, None]
    _, chosen, _ = path.stable_run(P @ Z0, U, 0.0, Stepping(STIFF, 1), lambda X: False)
    assert chosen == Stepping(STIFF, STIFF_SUBSTEPS)
    stiff = _path(_loop(-1e5, -1e5), 100, 0.1)
    _, chosen, _ = stiff.stable_run(P @ Z0, U, 0.0, Stepping(RK4, 1), lambda X: False, floor=64)
    assert chosen == Stepping(RK4, 64)


def test_the_record_names_the_method_of_each_trial():
    """One method: its description; a switch: each description with its trials."""
    functions = SimpleNamespace(method="RK4, compiled C (a)", stiff_method="RODAS3, compiled C (b)")
    assert _method(functions, ["RK4", "RK4"]) == "RK4, compiled C (a)"
    assert _method(functions, ["RODAS3"] * 3) == "RODAS3, compiled C (b)"
    assert _method(functions, ["RK4", "RK4", "RODAS3"]) == (
        "RK4, compiled C (a) on trials 1 to 2; RODAS3, compiled C (b) on trial 3"
    )


K, D = 1e4, 1e4 + 1.0
"""q'' = -K q - D q': modes -1 and -1e4 ((s + 1)(s + 1e4))."""


def _kinematic_loop() -> ClosedLoop:
    """A one-joint robot-like loop: rows (q' = v, v' = -K q - D v), q = a e^{-t} + b e^{-1e4 t}.

    The first row is the state v itself, as in every robot's loop, so the
    step eliminates it (:func:`verify.simulate.rosenbrock.stage_solver`).
    The time enters as ``(u - SLOPE t) + (s_0 - sin t)``, zero along the
    test's input and signals but not in each part, so a wrong f_t (the t,
    input and signal derivatives) shows.  Nothing forces the stiff mode: a
    forced one (Prothero and Robinson's problem) reduces RODAS3 to order 1
    with or without the elimination, as its stage order is 1.
    """
    t, y, u, p, s = _symbols()
    acceleration = -K * y[0] - D * y[1] + (u - SLOPE * t) + (s[0] - ca.sin(t))
    rhs = ca.vertcat(y[1], acceleration)
    return _closed_loop(t, y, u, p, s, rhs)


def test_rodas3_keeps_its_order_with_the_kinematic_row_eliminated():
    """Errors at T after steps h, h/2, h/4 fall by 8 each, as on the coupled system above.

    From q(0) = 0.7, v(0) = 0.3: q = a e^{-t} + b e^{-1e4 t} with a + b = 0.7
    and -a - 1e4 b = 0.3.  The slow mode's global error is C h^3 (1 + O(h));
    the stiff one is damped by R(h lam2) as the exact one decays.
    """
    loop = _kinematic_loop()
    x = ca.SX.sym("x", 2)
    assert rosenbrock._kinematic(loop, x, loop.f(0, x, 0, 0, ca.DM([0, 1]))) == 1
    path = _path(loop, 50, 1.0)
    q0, v0 = 0.7, 0.3
    b = (-v0 - q0) / (1e4 - 1.0)
    a = q0 - b
    T = path.times[-1]
    exact = np.array(
        [a * np.exp(-T) + b * np.exp(-1e4 * T), -a * np.exp(-T) - 1e4 * b * np.exp(-1e4 * T)]
    )
    U = SLOPE * path.times[:, None]
    errors = [
        np.abs(path.run(np.array([q0, v0]), U, 0.0, m, STIFF)[-1] - exact).max() for m in (1, 2, 4)
    ]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(np.abs(ratios / 2**rosenbrock.ORDER - 1) < 0.06), ratios
    assert errors[0] < 1e-5


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 4),
    extra=st.integers(0, 3),
    c=st.floats(1.0, 1e5),
)
def test_eliminating_the_kinematic_rows_solves_the_whole_system(seed, n, extra, c):
    """(c I - J) U = r solved by elimination agrees with numpy's LU to the system's condition.

    J has the kinematic rows [0 I 0] and random others (entries up to 1e4,
    as a stiff robot loop's); the agreement bound is the standard one for a
    backward-stable solve, nx eps cond(A) ||U||, with a factor 10 to spare.
    """
    rng = np.random.default_rng(seed)
    nx = 2 * n + extra
    J = rng.normal(size=(nx, nx)) * 10.0 ** rng.uniform(0, 4, size=(nx, nx))
    J[:n] = 0.0
    J[:n, n : 2 * n] = np.eye(n)
    r = rng.normal(size=nx)
    A = c * np.eye(nx) - J
    expected = np.linalg.solve(A, r)
    solved = np.asarray(rosenbrock.stage_solver(ca.DM(J), c, n)(ca.DM(r))).ravel()
    bound = 10 * nx * np.finfo(float).eps * np.linalg.cond(A) * np.abs(expected).max()
    assert np.abs(solved - expected).max() <= bound
