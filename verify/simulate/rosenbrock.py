"""RODAS3: the linearly implicit one-step method of the fast path for stiff closed loops.

Why: explicit RK4 is stable only while ``h |lambda| <= 2.785`` on the
negative real axis.  A joint with a tiny inertia under a large velocity
gain (the UR5's wrist: ``K_v / I_wrist`` of order 1e5 1/s) needs steps of
about 10 us, 64 or more RK4 steps per 1 ms grid interval.  A Rosenbrock
method solves one linear system with ``I - gamma h J`` per stage instead of
iterating Newton, so it keeps the fixed-step, compile-once structure of the
RK4 path while being stable at the grid step itself.

The method is RODAS3 of Sandu, Verwer, Blom, Spee, Carmichael and Potra,
"Benchmarking stiff ODE solvers for atmospheric chemistry problems II:
Rosenbrock solvers", Atmospheric Environment 31 (1997) 3459-3472, with the
coefficients as KPP (the Kinetic PreProcessor, Sandu's ``Rodas3`` routine)
lists them: four stages, order 3, L-stable (its stability function R(z)
tends to 0 as z -> -infinity) and stiffly accurate (the new state is the
last stage's), which is what keeps its order on stiff components.  In the
transformed variables of Hairer and Wanner, Solving ODEs II, Sec. IV.7,
one step from ``(t0, y0)`` with ``J = df/dy (t0, y0)`` and ``f_t`` the total
derivative of f in t at fixed y is

    (I / (gamma h) - J) U_i = f(t0 + alpha_i h, y0 + sum_j a_ij U_j)
                              + sum_j (c_ij / h) U_j + gamma_i h f_t,
    y1 = y0 + sum_i m_i U_i.

Here f is ``f(t, x, u, p, s)`` of :class:`~verify.simulate.loop.ClosedLoop`:
its t-dependence enters explicitly, through the learning input ``u(t)``
(linear on the step from ``uL`` to ``uR``, so ``du/dt = (uR - uL) / h``; zero
when held) and through the time signals ``s(t)``, whose derivative is
tabulated beside them.  ``f_t`` is the forward directional derivative of
f along ``(1, du/dt, ds/dt)`` (``casadi.jtimes``), J the exact Jacobian
(``casadi.jacobian``), and the four systems share one symbolic QR
(``casadi.solve`` on the same matrix, merged by ``casadi.cse``).

A robot's loop starts with the kinematic rows ``qdot = v``: the first n rows
of J are ``[0 I 0]`` exactly, and with ``c = 1 / (gamma h)`` the first n rows
of ``(c I - J) U = r`` say ``U_q = (r_q + U_v) / c``.  Put into the other
rows, that leaves the system of the rest, ``r = (v, extra, quadrature)``,

    (c I - J_rr - [J_rq / c, 0]) U_r = r_r + J_rq r_q / c,

whose QR costs (7/13)^3 of the whole one for the UR5 (13 states, 6 joints):
the step falls from 29,814 operations to 26,092.  The elimination only
divides by c and adds, so it is as stable as the QR of the whole matrix.

RODAS3's stage times are ``alpha = (0, 0, 1, 1)``, so a step needs the
signals at its two ends only, and stage 2 reuses stage 1's f (``a_21 = 0``):
three f evaluations and one Jacobian per step.
"""

from __future__ import annotations

import casadi as ca

from verify.simulate.loop import ClosedLoop

__all__ = [
    "ALPHA",
    "GAMMA",
    "GAMMA_SUM",
    "NAME",
    "ORDER",
    "STAGE_A",
    "STAGE_C",
    "WEIGHTS",
    "stage_solver",
    "step",
]

NAME = "RODAS3"
"""The method's name as the integrator record gives it."""

ORDER = 3
"""Classical order of RODAS3."""

GAMMA = 0.5
"""The diagonal gamma of RODAS3: the matrix of every stage is ``I / (gamma h) - J``."""

STAGE_A = ((), (0.0,), (2.0, 0.0), (2.0, 0.0, 1.0))
"""a_ij (j < i) of the stage arguments ``y0 + sum_j a_ij U_j``."""

STAGE_C = ((), (4.0,), (1.0, -1.0), (1.0, -1.0, -8.0 / 3.0))
"""c_ij (j < i) of the stage right-hand sides ``sum_j (c_ij / h) U_j``."""

WEIGHTS = (2.0, 0.0, 1.0, 1.0)
"""m_i of ``y1 = y0 + sum_i m_i U_i`` (the last row of STAGE_A plus 1: stiffly accurate)."""

ALPHA = (0.0, 0.0, 1.0, 1.0)
"""Stage times as fractions of the step."""

GAMMA_SUM = (0.5, 1.5, 0.0, 0.0)
"""gamma_i = sum_j gamma_ij, the weights of ``h f_t`` in the stages."""


def step(loop: ClosedLoop) -> ca.Function:
    """One RODAS3 step ``(x, uL, uR, [sL; sR; sdotL; t; h], p) -> x(t + h)``.

    ``sL``, ``sR`` are the time signals at the two ends of the step and
    ``sdotL`` their time derivative at its start; ``uL``, ``uR`` the input
    there (equal when the input is held).
    """
    nx, nu, ns = loop.nx, loop.nu, loop.ns
    x = ca.SX.sym("x", nx)
    u_left = ca.SX.sym("uL", nu)
    u_right = ca.SX.sym("uR", nu)
    stat = ca.SX.sym("stat", 3 * ns + 2)
    p = ca.SX.sym("p")
    s_left, s_right, s_rate = (stat[i * ns : (i + 1) * ns] for i in range(3))
    t, h = stat[3 * ns], stat[3 * ns + 1]
    f, close = loop.held(t, x, u_left, p, s_left, s_right, h)
    start = f(t, x, u_left, p, s_left)
    jacobian = ca.jacobian(start, x)
    # d/dt f(t, x0, u(t), p, s(t)) at t0: explicit t, the input's slope, the signals' rates
    rate = ca.jtimes(
        start, ca.vertcat(t, u_left, s_left), ca.vertcat(1, (u_right - u_left) / h, s_rate)
    )
    solve = stage_solver(jacobian, 1 / (GAMMA * h), _kinematic(loop, x, start))
    stages: list[ca.SX] = []
    for i in range(len(WEIGHTS)):
        if ALPHA[i] == 0.0 and not any(STAGE_A[i]):
            value = start
        else:
            # the stage times are the step's ends, where the input and the signals are given
            u, s = (u_left, s_left) if ALPHA[i] == 0.0 else (u_right, s_right)
            where = x + sum((a * stages[j] for j, a in enumerate(STAGE_A[i]) if a), ca.SX(nx, 1))
            value = f(t + ALPHA[i] * h, where, u, p, s)
        rhs = value + sum((c / h * stages[j] for j, c in enumerate(STAGE_C[i]) if c), ca.SX(nx, 1))
        if GAMMA_SUM[i]:
            rhs = rhs + GAMMA_SUM[i] * h * rate
        stages.append(solve(rhs))
    x_next = x + sum((w * stages[i] for i, w in enumerate(WEIGHTS) if w), ca.SX(nx, 1))
    x_next = ca.cse(close(x_next))
    return ca.Function("rodas3", [x, u_left, u_right, stat, p], [x_next])


def _kinematic(loop: ClosedLoop, x: ca.SX, f: ca.SX) -> int:
    """n when the first n entries of ``f`` are the states ``x[n:2n]`` themselves, else 0.

    n is the number of joints, ``(nx - n_extra - n_quad) / 2``.  Every
    robot's loop (:func:`verify.simulate.loop.closed_loop`) has these rows;
    the comparison is of CasADi's nodes, so nothing merely equal in value counts.
    """
    n, odd = divmod(loop.nx - loop.n_extra - loop.n_quad, 2)
    if odd or n < 1:
        return 0
    return n if all(ca.is_equal(f[i], x[n + i], 0) for i in range(n)) else 0


def stage_solver(jacobian, c, n: int):
    """``r -> (c I - J)^-1 r``, eliminating the n kinematic rows of J when ``n > 0``.

    Parameters
    ----------
    jacobian : casadi.SX or casadi.DM
        J, square; when ``n > 0`` its first n rows must be ``[0 I 0]``
        (identity on columns n to 2n).
    c : casadi.SX or float
        ``1 / (gamma h)``.
    n : int
        Kinematic rows (0: solve the whole system).

    Returns
    -------
    callable
        Mapping a right-hand side to the solution, of J's type.
    """
    nx = jacobian.shape[0]
    if n == 0:
        matrix = c * ca.DM.eye(nx) - jacobian
        return lambda r: ca.solve(matrix, r)
    coupling = jacobian[n:, :n]
    reduced = (
        c * ca.DM.eye(nx - n)
        - jacobian[n:, n:]
        - ca.horzcat(coupling / c, ca.DM.zeros(nx - n, nx - 2 * n))
    )

    def solve(r):
        rest = ca.solve(reduced, r[n:] + ca.mtimes(coupling, r[:n]) / c)
        return ca.vertcat((r[:n] + rest[:n]) / c, rest)

    return solve
