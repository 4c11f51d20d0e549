"""Tayebi's sgn as the theorems define it, and how the simulator resolves its sliding modes.

Theorem 1 of Tayebi (2004) defines ``sgn(x)`` as "the vector obtained by
applying the signum function to all elements" of x, and Theorems 2 and 3
use the same sgn; the proofs need only ``x^T sgn(x) = ||x||_1 >= ||x||_2``.
Remark 7 replaces it by the saturation ``f(x) = x / max(eps, ||x||)``, a
different law whose promise is weaker: convergence to a neighbourhood of
zero that shrinks with eps, not convergence to zero.  :data:`SIGN_LAWS`
names the three laws a simulation may run: the theorem's own (the default)
and Remark 7 read on the vector (as printed) or on each element.

Why not fixed steps of ``sign``
    In every law of Tayebi the sign enters the torque as
    ``tau = tau_0(x, t) + c(x, t) sgn(e)`` with ``e = qtildedot`` and the
    scalar ``c`` the last learned parameter (beta-hat, delta-hat), which is
    continuous in the state (its update ``Gamma phi^T qtildedot`` contains
    ``sgn(e)^T e = ||e||_1``, which the laws here write as the 1-norm).  With
    ``c > 0`` the surfaces ``e_i = 0`` attract: the solution (Filippov's)
    slides on them with ``sgn(e_i)`` replaced by an "equivalent" value in
    [-1, 1].  Evaluating ``sign(e)`` at a step's start or stages does not
    find that value: the velocity error chatters across the surface with an
    amplitude of order ``h c / M`` that no half-step comparison resolves.

What the fast path does instead (an implicit, sliding-mode-aware selection)
    Each step of length h holds one value ``sigma`` of the sign vector,
    chosen by an implicit (backward) Euler step of the velocity error with
    the set-valued sign, as in Acary and Brogliato's chattering-free
    discretisation of sliding modes (Systems and Control Letters 59, 2010):

        e_+ = a - G sigma,   sigma in Sgn(e_+),

    where ``a`` is the explicit Euler prediction of e at the step's end with
    ``sigma = 0`` and ``G = -d e_+ / d sigma`` (``h c M^-1`` for Tayebi's
    laws).  For a symmetric positive definite G (``c > 0``) the selection is
    unique: it is the minimiser of ``1/2 sigma^T G sigma - a^T sigma`` over
    the box ``|sigma_i| <= 1`` (its optimality condition is exactly
    ``a - G sigma in N_box(sigma)``, i.e. ``sigma in Sgn(e_+)``), found by
    :data:`SWEEPS` sweeps of projected Gauss-Seidel and then made exact on
    the active set they find (:func:`select`).  Away from the surfaces
    ``sigma = sgn(e)``, the step is the method's own (RK4 or RODAS3) and
    keeps its order; on a surface ``sigma`` is the equivalent value to
    first order, so the sliding motion is resolved without chattering (the
    velocity error stays within O(h^2) of the surface); a step that crosses
    a surface errs by O(h^2) once, so the solution converges to Filippov's
    with order 1 where it switches.  The half-step run estimates that error
    less reliably than a smooth loop's: how much a step errs at a switch
    depends on where in the step the switch falls, not on a power of h, and
    the estimate can fall short (tayebi-thm3, three trials at 4 steps per
    interval: half-step deviation 3.3e-5, CVODES 4.0e-4), which is why the
    CVODES check below matters here.  The stiffness control sees only the
    smooth part, so such a loop takes at least :data:`SLIDING_SUBSTEPS`
    steps per grid interval.
    Where ``c <= 0`` (a repelling surface, with no unique Filippov solution;
    Tayebi's learned c never falls below 0 with a diagonal Gamma, but may with
    another) ``sigma`` is the sign of the prediction: not a resolution, and
    only the half-step and CVODES comparisons would show its error.

What CVODES does (the reference of the checks)
    CVODES cannot integrate ``sign(e)`` itself: on a sliding mode its steps
    shrink until it exceeds its step limit (measured: tayebi-thm3 stops at
    t = 6.5 ms).  It integrates the law with each sign regularised as
    ``e_i / max(w, |e_i|)`` at the narrow width ``w =``
    :data:`REFERENCE_WIDTH`, whose solutions tend to the sliding (Filippov)
    solution as w tends to 0 (the error is of order w where the sliding is
    transversal): a reference independent of the fast path's selection.
    That error is estimated, not bounded: measured on trial 1 of tayebi-thm3,
    the states of the references at w = 1e-3, 1e-4, 1e-5, 1e-6 differ
    from the fast path at 64 steps per 1 ms interval by 9.9e-4, 1.3e-4,
    5.7e-5, 5.7e-5 and the positions by 2.0e-4, 2.0e-5, 2.0e-6, 8.7e-7 rad,
    so at 1e-6 the regularisation's part is below the fast path's own error.
    Remark 7's laws are Lipschitz (slope c / eps), and CVODES integrates them
    as they are.
"""

from __future__ import annotations

import casadi as ca

from verify.case import SIGN_LAW_NAMES

__all__ = [
    "DEFAULT_SIGN_LAW",
    "REFERENCE_WIDTH",
    "SIGN_LAWS",
    "SLIDING_SUBSTEPS",
    "SWEEPS",
    "SignLaw",
    "select",
    "sign_law",
]

SWEEPS = 30
"""Projected Gauss-Seidel sweeps before the active set is solved exactly.

The sweeps only have to find which components slide (``|sigma_i| < 1``);
the linear solve on that set makes the values exact.  Gauss-Seidel on the
box QP converges for any symmetric positive definite G, at a rate set by
the condition number of M.  Measured against an exhaustive search of the 3^7
patterns, at 40 seeded states each of the bundled seven-joint arms (cond M up
to 877 on the Panda, 4.2e3 on the iiwa 14, 1.4e4 on the xArm 7) and inputs
that slide on some joints and not on others, the selection agreed to 4.5e-15;
``tests/simulate/test_sliding.py`` repeats the comparison on 3 x 3 matrices."""


SLIDING_SUBSTEPS = 4
"""Fewest fixed steps per grid interval of a loop with the sgn law's set-valued signs.

The stiffness control sees only the smooth part of such a loop (the held
sign has no Jacobian), so on the two-link arms it would take one step per
1 ms interval, where Remark 7's steep saturation made it take 4 to 8.  The
error then sits at the switches, which the stiffness cannot see.  Measured
on tayebi-thm2 (20 trials): the largest tolerance of the Lyapunov-like
value over the largest value is 1.0e-3 at 1 step, 6.1e-5 at 4 and 3.8e-6 at
16 (it falls as h^2), and the run takes 1.8, 3.1 and 6.4 s; 4 steps put it
well inside the resolution the verdict asks for, at 1.7 times the time of one."""

REFERENCE_WIDTH = 1e-6
"""Width (rad/s) of the regularised sign CVODES integrates for the sgn law (see above)."""


class SignLaw:
    """One reading of the sign terms: its name, how the output names it, what it promises.

    Parameters
    ----------
    name : str
        As written in ``simulation.sign`` or ``--sign``.
    title : str
        How the output names the law (``{theorem}``, ``{eps}`` filled in).
    promise : str
        What a run of it confirms (``{theorem}``, ``{promise}``: the theorem's own).
    resolution : str
        How the integrators treat it, and what that resolves.
    """

    def __init__(self, name: str, title: str, promise: str, resolution: str) -> None:
        self.name = name
        self.title = title
        self.promise = promise
        self.resolution = resolution

    def describe(self, theorem: str, promise: str, eps: float) -> dict[str, str]:
        """The law and the promise a run of it confirms, for the output.

        Parameters
        ----------
        theorem : str
            The theorem whose law runs ("Theorem 1").
        promise : str
            That theorem's own conclusion ("convergence of the tracking error to zero").
        eps : float
            The width of Remark 7's saturation.
        """
        return {
            "name": self.name,
            "law": self.title.format(theorem=theorem, eps=f"{eps:g}"),
            "promise": self.promise.format(theorem=theorem, promise=promise),
            "resolution": self.resolution,
        }


_LIPSCHITZ = (
    "continuous, Lipschitz with slope c / eps: the fixed steps and CVODES integrate it as "
    "any smooth loop, and the half-step run and CVODES measure their error"
)

SIGN_LAWS: dict[str, SignLaw] = {
    law.name: law
    for law in (
        SignLaw(
            "sgn",
            "sgn ({theorem}, elementwise)",
            "{promise} ({theorem})",
            "set-valued at 0 (Filippov); each fixed step holds the sign vector of an implicit "
            "Euler step, so sliding modes are resolved without chattering, to first order where "
            "the sign switches (where the half-step run can underestimate the error); the "
            f"CVODES check integrates the sign regularised to a width of {REFERENCE_WIDTH:g} "
            "rad/s, whose solution tends to the sliding one as the width tends to 0 (an "
            "estimate of the error, not a bound)",
        ),
        SignLaw(
            "remark7-vector",
            "Remark 7 saturation, eps = {eps}, vector: x / max(eps, ||x||)",
            "convergence to a neighbourhood of zero that shrinks with eps (Remark 7), "
            "not {theorem}'s {promise}",
            _LIPSCHITZ,
        ),
        SignLaw(
            "remark7-elementwise",
            "Remark 7 saturation, eps = {eps}, elementwise: x_i / max(eps, |x_i|)",
            "convergence to a neighbourhood of zero that shrinks with eps (Remark 7, read "
            "per element), not {theorem}'s {promise}",
            _LIPSCHITZ,
        ),
    )
}
"""The sign laws a simulation may run, by the name ``simulation.sign`` and ``--sign`` take."""

DEFAULT_SIGN_LAW = SIGN_LAW_NAMES[0]
"""The theorems' own law, ``sgn``."""


def sign_law(name: str) -> SignLaw:
    """The law of that name.

    Raises
    ------
    KeyError
        For a name not in :data:`SIGN_LAWS` (callers name the field).
    """
    return SIGN_LAWS[name]


def select(G: ca.SX, a: ca.SX) -> ca.SX:
    """The sign vector of one implicit step: ``sigma in Sgn(a - G sigma)``, ``|sigma_i| <= 1``.

    Parameters
    ----------
    G : casadi.SX
        n x n, ``-d e_+ / d sigma``; symmetric positive definite where the
        surfaces attract (see the module's docstring).
    a : casadi.SX
        n x 1, the predicted error with ``sigma = 0``.

    Returns
    -------
    casadi.SX
        n x 1.  Exact for a symmetric positive definite G once the sweeps
        have found the sliding set; a component with ``G_ii <= 0`` takes the
        sign of its prediction.
    """
    n = a.numel()
    attracts = [G[i, i] > 0 for i in range(n)]
    sigma = [ca.sign(a[i]) for i in range(n)]
    for _ in range(SWEEPS):
        for i in range(n):
            rest = a[i] - sum((G[i, j] * sigma[j] for j in range(n) if j != i), ca.SX(0))
            # G_ii > 0 here wherever the quotient is taken; the guard keeps 0 / 0 out of the graph
            ratio = rest / ca.if_else(attracts[i], G[i, i], 1)
            sigma[i] = ca.if_else(attracts[i], ca.fmin(1, ca.fmax(-1, ratio)), ca.sign(rest))
    # exact values on the sliding set F (|sigma_i| < 1 where G_ii > 0):
    # G_FF sigma_F = a_F - G_FA sigma_A, the others kept
    free = [ca.logic_and(attracts[i], ca.fabs(sigma[i]) < 1) for i in range(n)]
    K = ca.SX(n, n)
    rhs = ca.SX(n, 1)
    for i in range(n):
        fixed = sum((G[i, j] * sigma[j] * (1 - free[j]) for j in range(n)), ca.SX(0))
        rhs[i] = ca.if_else(free[i], a[i] - fixed, sigma[i])
        for j in range(n):
            K[i, j] = ca.if_else(
                ca.logic_and(free[i], free[j]), G[i, j], ca.SX(1.0 if i == j else 0.0)
            )
    exact = ca.solve(K, rhs)
    return ca.fmin(1, ca.fmax(-1, exact))
