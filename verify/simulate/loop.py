"""The closed loop of a scheme as one ODE, ready for the integrators.

A scheme (:mod:`verify.simulate.schemes`) writes its control law and its
internal dynamics in CasADi SX; :func:`closed_loop` assembles them with the
plant into

    xdot = f(t, x, u, p, s),   x = [q, qdot, extra, quad],

where ``u`` is the learning input stored on the time grid (interpolated
linearly between grid points, or held constant for a sampled law), ``p``
the trial's random disturbance level, and ``s`` the *time signals*: every
quantity that depends on time only (q_d and its derivatives, sin t of
Tayebi's disturbance, Sadegh's w_r(t) and W(t), Tayebi's zeta(t)).  The fast
path tabulates ``s`` once at the RK4 stage times instead of recomputing its
trigonometric functions at every step of every trial; CVODES evaluates
``s(t)`` itself.  ``extra`` are states of the controller (Sadegh's adaptive
Theta_hat) and ``quad`` the integrals of the Lyapunov-like quantities,
integrated along with the motion by the same method and reset at the start
of every trial.

A law that uses the theorems' own ``sgn`` (:meth:`verify.simulate.plant.Plant.sign`)
leaves a placeholder ``sigma`` for each sign vector; the loop then also has
``switched(t, x, u, p, s, sigma)``, the right-hand side with ``sigma`` given,
and ``selection(t, x, u, p, s, s_next, h)``, the value each fixed step of
length h holds (:mod:`verify.simulate.sliding`), and ``reference``, the law
regularised to a narrow width, which CVODES integrates; ``f`` itself has
``sigma = sign(e)``, the literal law (its Jacobian, the stiffness, sees the
smooth part).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from verify.errors import InputError
from verify.simulate.plant import Plant, smooth_sign
from verify.simulate.sliding import REFERENCE_WIDTH, select

__all__ = ["ClosedLoop", "Context", "Law", "Signals", "closed_loop"]


class Signals:
    """Registry of time-only quantities: a placeholder symbol for each expression in t."""

    def __init__(self, t: ca.SX) -> None:
        self.t = t
        self._exprs: list[ca.SX] = []
        self._syms: list[ca.SX] = []

    def add(self, name: str, expr: ca.SX) -> ca.SX:
        """Register ``expr`` (any shape, a function of t only); returns its placeholder."""
        expr = ca.SX(expr)
        flat = ca.vec(expr)
        others = [v for v in ca.symvar(flat) if not ca.is_equal(v, self.t)]
        if others:
            raise ValueError(f"signal {name} depends on {others[0]}, not on time only")
        sym = ca.SX.sym(name, flat.numel())
        self._exprs.append(flat)
        self._syms.append(sym)
        return ca.reshape(sym, expr.size1(), expr.size2())

    @property
    def expression(self) -> ca.SX:
        """All signals stacked, as expressions of t."""
        return ca.vertcat(*self._exprs) if self._exprs else ca.SX(0, 1)

    @property
    def symbol(self) -> ca.SX:
        """All placeholders stacked."""
        return ca.vertcat(*self._syms) if self._syms else ca.SX(0, 1)


@dataclass
class Context:
    """What a scheme's control law may use, in SX.

    ``q_d, qd_d, qdd_d`` are placeholders of the desired trajectory (time
    signals); ``extra`` and ``quad`` the scheme's own states; ``u`` the
    learning input at the current time; ``draw`` the trial's random level.
    """

    t: ca.SX
    q: ca.SX
    qd: ca.SX
    extra: ca.SX
    quad: ca.SX
    u: ca.SX
    draw: ca.SX
    q_d: ca.SX
    qd_d: ca.SX
    qdd_d: ca.SX
    signals: Signals


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """The assembled ODE and its outputs.

    Attributes
    ----------
    f : casadi.Function
        ``(t, x, u, p, s) -> xdot``.
    outputs : casadi.Function
        ``(t, x, u, p, s) -> y``, the signals recorded on the grid.
    stiffness : casadi.Function
        ``(t, x, u, p, s) -> ||J||_inf``, the largest absolute row sum of
        the Jacobian of the dynamic states' derivatives (plant and extra
        states; the integrals feed back into nothing, so they add only zero
        eigenvalues).  It bounds the spectral radius of the Jacobian, which
        decides the step at which explicit RK4 stays stable.
    signals : casadi.Function
        ``t -> s``.
    layout : dict of str to slice
        Where each named output sits in ``y``.
    nx, nu, ns, n_extra, n_quad : int
        Sizes; the plant occupies ``x[:2n]``.
    hold : bool
        Whether ``u`` is held constant over a grid interval (else linear).
    switched : casadi.Function or None
        ``(t, x, u, p, s, sigma) -> xdot`` for a law with set-valued sign
        vectors ``sigma`` (None without).
    selection : casadi.Function or None
        ``(t, x, u, p, s, s_next, h) -> sigma``, the sign vectors one step of
        length h holds from state x at time t (``s_next`` the signals at t + h).
    reference : casadi.Function or None
        ``(t, x, u, p, s) -> xdot`` with those sign vectors regularised to
        width :data:`~verify.simulate.sliding.REFERENCE_WIDTH`, what CVODES
        integrates (None without them: CVODES integrates ``f``).
    """

    f: ca.Function
    outputs: ca.Function
    stiffness: ca.Function
    signals: ca.Function
    layout: dict[str, slice]
    nx: int
    nu: int
    ns: int
    n_extra: int
    n_quad: int
    hold: bool
    switched: ca.Function | None = None
    selection: ca.Function | None = None
    reference: ca.Function | None = None

    def held(self, t, x, u_left, p, s_left, s_right, h) -> tuple[Callable, Callable]:
        """The right-hand side one fixed step integrates, and how to close its sign vectors.

        Without set-valued signs: ``f`` and the identity.  With them
        (:mod:`verify.simulate.sliding`): the right-hand side at a free
        ``sigma``, constant over the step (so a Jacobian of it treats the
        selection as the constant it is), and the substitution of the step's
        selection (from its start, with the signals ``s_right`` at its end and
        its length h) for that ``sigma`` in an expression.
        """
        if self.selection is None:
            return self.f, lambda value: value
        sigma = ca.SX.sym("sigma", self.selection.size1_out(0))
        chosen = self.selection(t, x, u_left, p, s_left, s_right, h)

        def field(*args):
            return self.switched(*args, sigma)

        return field, lambda value: ca.substitute(value, sigma, chosen)


@dataclass
class Law:
    """A scheme's control law and internal dynamics, in SX.

    Attributes
    ----------
    tau : casadi.SX
        Applied joint torque (n x 1).
    extra_dot, quad_dot : casadi.SX
        Time derivatives of the scheme's extra states and of its integrals.
    outputs : dict of str to casadi.SX
        Signals to record on the grid (column vectors).
    """

    tau: ca.SX
    extra_dot: ca.SX
    quad_dot: ca.SX
    outputs: dict[str, ca.SX]


def closed_loop(plant: Plant, scheme) -> ClosedLoop:
    """Assemble plant and scheme into the ODE ``xdot = f(t, x, u, p, s)``.

    Parameters
    ----------
    plant : Plant
    scheme : verify.simulate.schemes.Scheme
        Provides ``n_extra``, ``n_quad``, ``n_input``, ``hold`` and
        ``law(context) -> Law``.

    Returns
    -------
    ClosedLoop
    """
    n = plant.n
    t = ca.SX.sym("t")
    signals = Signals(t)
    desired = plant.desired(t)
    q_d, qd_d, qdd_d = (
        signals.add(name, v) for name, v in zip(("q_d", "qd_d", "qdd_d"), desired, strict=True)
    )
    nx = 2 * n + scheme.n_extra + scheme.n_quad
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", scheme.n_input)
    p = ca.SX.sym("p")
    q, qd = x[:n], x[n : 2 * n]
    extra = x[2 * n : 2 * n + scheme.n_extra]
    quad = x[2 * n + scheme.n_extra :]
    context = Context(t, q, qd, extra, quad, u, p, q_d, qd_d, qdd_d, signals)
    law = scheme.law(context)
    time = {
        name: signals.add(name, e) for name, e in plant.case.disturbance.time_signals(t).items()
    }
    qdd = plant.acceleration(time, q, qd, law.tau, p)
    rhs = ca.cse(ca.vertcat(qd, qdd, law.extra_dot, law.quad_dot))
    named = {"q": q, "qd": qd, "q_d": q_d, "qd_d": qd_d, **law.outputs}
    layout = {}
    start = 0
    for name, value in named.items():
        layout[name] = slice(start, start + value.numel())
        start += value.numel()
    y = ca.cse(ca.vertcat(*(ca.vec(v) for v in named.values())))
    s = signals.symbol
    # a law without set-valued signs leaves the three of them at their defaults (None)
    sliding: dict[str, ca.Function] = {}
    if plant.switches:
        sigma = ca.vertcat(*(v for v, _, _ in plant.switches))
        argument = ca.vertcat(*(e for _, e, _ in plant.switches))
        sliding["switched"] = ca.Function("switched", [t, x, u, p, s, sigma], [rhs])
        sliding["selection"] = _selection(plant, t, x, u, p, s, rhs, sigma, argument)
        narrow = ca.substitute(rhs, sigma, smooth_sign(argument, REFERENCE_WIDTH))
        sliding["reference"] = ca.Function("reference", [t, x, u, p, s], [ca.cse(narrow)])
        literal = ca.sign(argument)
        rhs = ca.cse(ca.substitute(rhs, sigma, literal))
        y = ca.cse(ca.substitute(y, sigma, literal))
    dynamic = 2 * n + scheme.n_extra
    jacobian = ca.jacobian(rhs[:dynamic], x[:dynamic])
    row_sums = ca.sum2(ca.fabs(jacobian))
    norm = row_sums[0]
    for i in range(1, dynamic):
        norm = ca.fmax(norm, row_sums[i])
    return ClosedLoop(
        f=ca.Function("f", [t, x, u, p, s], [rhs]),
        outputs=ca.Function("y", [t, x, u, p, s], [y]),
        stiffness=ca.Function("stiffness", [t, x, u, p, s], [ca.cse(norm)]),
        signals=ca.Function("s", [t], [signals.expression]),
        layout=layout,
        nx=nx,
        nu=scheme.n_input,
        ns=s.numel(),
        n_extra=scheme.n_extra,
        n_quad=scheme.n_quad,
        hold=scheme.hold,
        **sliding,
    )


def _selection(
    plant: Plant,
    t: ca.SX,
    x: ca.SX,
    u: ca.SX,
    p: ca.SX,
    s: ca.SX,
    rhs: ca.SX,
    sigma: ca.SX,
    argument: ca.SX,
) -> ca.Function:
    """``(t, x, u, p, s, s_next, h) -> sigma``: the implicit Euler selection of the sign vectors.

    The arguments of the signs (the velocity errors) predicted at t + h by
    an explicit Euler step with ``sigma`` left free are affine in it,
    ``e_+ = a - G sigma``; :func:`verify.simulate.sliding.select` solves
    ``sigma in Sgn(e_+)``.

    Raises
    ------
    InputError
        (field ``simulation.sign``) when a sign enters the loop non-affinely
        (a disturbance that depends on the torque), which the selection cannot solve.
    """
    h = ca.SX.sym("h")
    s_next = ca.SX.sym("s_next", s.numel())
    predicted = ca.substitute(argument, ca.vertcat(t, x, s), ca.vertcat(t + h, x + h * rhs, s_next))
    G = -ca.jacobian(predicted, sigma)
    if ca.depends_on(G, sigma):
        raise InputError(
            str(plant.case.path),
            "simulation.sign",
            "the sign terms of the law enter the closed loop non-linearly (the disturbance "
            "depends on the torque): the sgn law cannot be resolved here; choose a Remark 7 law",
        )
    a = ca.substitute(predicted, sigma, ca.DM.zeros(sigma.numel()))
    return ca.Function("selection", [t, x, u, p, s, s_next, h], [ca.cse(select(G, a))])
