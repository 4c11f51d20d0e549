r"""The convex programs whose solutions are the tuned gains, one family of theorems each.

Every program is stated over the gains the theorem lets the tuner choose,
written the way the case writes them: a scalar gain ``g`` of an n x n matrix
is the variable ``g I``, a list is a diagonal variable, rows a full
symmetric variable (its eigenvalue bounds are then LMIs).  The constants
come from the checker's own quantities (:mod:`verify.theorems`) evaluated on
the certified intervals, taken at their unfavourable end: for the monotone
formulas (psi, alpha, b3) that is the formula at the upper ends of the
upper-type constants and the lower end of beta1; for Q12 of Sadegh et al.,
which has beta2 in numerator and denominator, it is the interval
enclosure's upper end, which is more conservative still.  A margin ``m``
makes every condition strict: ``lhs >= rhs (1 + m)`` on the scalar
conditions and ``lambda >= bound + m`` on the eigenvalue conditions.

Generated programs (:func:`generated`)
-------------------------------------
Where every condition of a theorem bounds one gain's smallest eigenvalue
(or one scalar gain) by a gain-free right side, the program is generated
from the conditions' expressions: ``lambda_min(G) >= rhs_hi + m`` each, an
SDP (an LP for scalar and diagonal gains).  Tayebi's ailc-1 .. ailc-4 are
of that form (their program is generated, not written)::

    min  objective   s.t.  lambda_min(K_P), lambda_min(K_D), lambda_min(Gamma) >= m
                           [ailc-3]  gamma >= m,  lambda_min(K_D) >= alpha_hi + m

A theorem of another form needs a program of its own (:data:`PROGRAMS`);
one with neither is "not supported" (an input error, exit code 2).

Bouakrif et al., doilc, with K_p = sigma K_v and eta = mu K_v (mu kept at
the case's ratio eta / K_v): for a fixed sigma an SDP in K_v::

    min  objective   s.t.  sigma^2 >= 2 psi (1 + m)
                           lambda_min(K_v) - sigma >= mu lambda_max(K_v) / 2 + m

It is not jointly convex in (sigma, K_v) because K_p = sigma K_v is
bilinear, so sigma is searched (:mod:`verify.tune`).

Distance to the case's gains (the ``nearest`` objective)
-------------------------------------------------------
Each program also states how far its gains are from the case's, relatively:
``|g - g0| / |g0|`` for a scalar gain, the sum of that over the entries of a
diagonal one, ``||G - G0||_F / ||G0||_F`` for a full one (a zero reference
counts as 1), summed over the gains the engineer chooses independently
(DO-ILC: sigma and K_v; K_p and eta follow from them by the law).  Each
term is a norm of an affine expression, so the distance is convex and the
programs stay convex; a relative rather than a logarithmic metric because
``|log g - log g0|`` is not convex in g.

Sadegh et al., dccl/dcal/rcl/hrcl, with lambda_p, F_p (and dt) kept from the
case, an LP (an SDP for a full F_v) in F_v, sigma_n and the learning gains::

    min  objective   s.t.  sigma_n >= (1 + lambda_p) b3 (1 + m)
                           lambda_min(F_v) >= beta2 s_v (1 + m)
                           [dcal] lambda_min(Gamma) >= m,  [rcl, hrcl] lambda_min(K_L), delta >= m

with ``s_v = lambda_p + (4 b1 + b3)/(4 beta1) + Q12^2 / (lambda_p - c)``: the
derivation of :mod:`verify.theorems.sadegh` shows that a split (3.22)
exists iff ``Q12^2 < a d`` with ``a = lambda_p - c`` and ``d = sigma_v -
lambda_p - (4 b1 + b3)/(4 beta1)``, i.e. iff sigma_v exceeds ``s_v``, and
sigma_v = lambda_min(F_v) / beta2, so the condition is linear in
lambda_min(F_v).  Neither bound is restated here: sigma_n's is the right
side of the condition ``sigma_n``, and ``beta2 s_v`` is the root of
``split_exists``'s margin in lambda_min(F_v), solved from the condition's
expressions (:func:`threshold_of`).  The conditions on the split the checker reports (Q-bar
definite on the intervals, and for hrcl F_v1 > 0 and lambda_v > 0, which
depend on that split) are not restated: the checker's own conditions are
the oracle of a 1-D search on the scale of F_v (:mod:`verify.tune`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import ROUND_CEILING, Decimal
from fractions import Fraction
from typing import Literal

import cvxpy as cp
import numpy as np
import sympy as sp

from verify.case import Case
from verify.errors import InputError
from verify.theorems import Condition, Quantities, Theorem, Value
from verify.theorems import symbolic as sy
from verify.theorems.core import GainSpec

__all__ = [
    "Context",
    "Formulation",
    "Gain",
    "Search",
    "formulate",
    "relative_distance",
    "round_up",
]

SIGNIFICANT = 6  # significant digits of the written gains

Form = Literal["scalar", "diagonal", "full"]


@dataclass(frozen=True)
class Context:
    """What every program is built from.

    Attributes
    ----------
    case : Case
    theorem : Theorem
    values : dict of str to Value
        The certified constants as intervals, as the checker hands them on.
    quantities : Quantities
        The theorem's quantities evaluated on ``values`` with the case's gains.
    errors : tuple of float
        ``(e_max, edot_max)``, the error envelope of the torque objective.
    outer : tuple of str
        Gains searched outside the program (fixed in it, not kept from the case).
    """

    case: Case
    theorem: Theorem
    values: dict[str, Value]
    quantities: Quantities
    errors: tuple[float, float]
    outer: tuple[str, ...] = ()

    def size(self, spec: GainSpec) -> int:
        """Matrix size of a gain (1 for a scalar gain)."""
        if spec.size == "scalar":
            return 1
        if spec.size == "n":
            return self.case.model.n
        return self.theorem.parameter_count(self.case)


@dataclass
class Gain:
    """A decision gain in the form the case writes it."""

    name: str
    form: Form
    size: int
    var: cp.Variable
    lmin: cp.Expression
    lmax: cp.Expression
    trace: cp.Expression

    def value(self) -> np.ndarray:
        """The solution in the case's form (0-d, 1-d or 2-d array)."""
        v = np.asarray(self.var.value, dtype=float)
        if self.form == "full":
            return (v + v.T) / 2
        return v if self.form == "diagonal" else np.array(float(v))


def form_of(written: np.ndarray | None) -> Form:
    """How a case writes a gain (a missing gain is taken as a scalar)."""
    if written is None or written.ndim == 0:
        return "scalar"
    return "diagonal" if written.ndim == 1 else "full"


def make_gain(name: str, form: Form, size: int) -> Gain:
    """The cvxpy variable of a gain with its eigenvalue bounds and trace."""
    if form == "scalar" or size == 1:
        s = cp.Variable(name=name)
        return Gain(name, "scalar", size, s, s, s, size * s)
    if form == "diagonal":
        v = cp.Variable(size, name=name)
        return Gain(name, form, size, v, cp.min(v), cp.max(v), cp.sum(v))
    x = cp.Variable((size, size), symmetric=True, name=name)
    return Gain(name, form, size, x, cp.lambda_min(x), cp.lambda_max(x), cp.trace(x))


@dataclass(frozen=True)
class Search:
    """A scalar gain searched outside the convex program (it enters as a parameter)."""

    name: str
    param: cp.Parameter
    square: cp.Parameter
    start: float


@dataclass
class Formulation:
    """A program over the gains of one theorem, its constraints tagged with condition ids.

    Attributes
    ----------
    free : dict of str to Gain
        Decision gains.
    constraints : list of (str, constraint)
        Each tagged with the theorem condition (or the law's requirement on a gain,
        ``NAME_pd`` / ``NAME_positive``) it states.
    lmax, trace : dict of str to expression
        Largest eigenvalue and trace of every tuned gain, decided or derived.
    torque : expression
        Bound on the feedback (PD) torque over the error envelope.
    torque_gains : set of str
        The gains the torque bound involves; the others are minimised beside it.
    distance : expression
        Relative distance of the independent gains to the case's (module docstring).
    finish : callable
        Free values (and the searched scalar) -> every tuned gain in the case's form.
    search : Search or None
    scale : str or None
        The gain scaled by the oracle search when the checker's conditions on the
        reported split need more than the program states.
    impossible : dict of str to str
        Conditions no choice of the free gains can meet, with the reason.
    notes : list of str
    """

    free: dict[str, Gain]
    constraints: list[tuple[str, cp.Constraint]]
    lmax: dict[str, cp.Expression]
    trace: dict[str, cp.Expression]
    torque: cp.Expression
    torque_gains: set[str]
    distance: cp.Expression
    finish: Callable[[dict[str, np.ndarray], float | None], dict[str, np.ndarray]]
    search: Search | None = None
    scale: str | None = None
    impossible: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _free(ctx: Context, names: list[str]) -> dict[str, Gain]:
    specs = {s.name: s for s in ctx.theorem.gains}
    return {
        k: make_gain(k, form_of(ctx.case.gains.get(k)), ctx.size(specs[k]))
        for k in names
        if k in specs
    }


def relative_distance(gain: Gain, written: np.ndarray) -> cp.Expression:
    """Relative distance of a decision gain to the value the case writes (same form)."""
    ref = np.asarray(written, dtype=float)
    if gain.form == "full":
        scale = float(np.linalg.norm(ref)) or 1.0
        return cp.norm(gain.var - ref, "fro") / scale
    # a scalar variable: the case writes a scalar (times I), or a 1 x 1 gain
    ref = ref.ravel() if gain.form == "diagonal" else np.asarray(ref.ravel()[0])
    scale = np.where(np.abs(ref) > 0, np.abs(ref), 1.0)
    return cp.sum(cp.abs(gain.var - ref) / scale)


def _distance(ctx: Context, free: dict[str, Gain]) -> cp.Expression:
    return sum(relative_distance(g, ctx.case.gains[k]) for k, g in free.items())


def _requirements(ctx: Context, free: dict[str, Gain], m: cp.Variable):
    """The law's own requirements on the free gains, strictly by the margin."""
    out = []
    for spec in ctx.theorem.gains:
        if spec.name in free and spec.requirement in ("pd", "positive"):
            tag = f"{spec.name}_pd" if spec.requirement == "pd" else f"{spec.name}_positive"
            out.append((tag, free[spec.name].lmin >= m))
    return out


def _values(free: dict[str, Gain]) -> Callable:
    def finish(values: dict[str, np.ndarray], _: float | None) -> dict[str, np.ndarray]:
        return {k: values[k] for k in free}

    return finish


def _affine_bound(ctx: Context, condition: Condition) -> tuple[str, float | None] | None:
    """A condition ``lhs >= rhs`` whose lhs is one gain's eigenvalue and whose rhs reads no gain.

    Quantities are substituted by their expressions first, so ``lmin_K_D >= alpha``
    is seen as ``lambda_min(K_D) >= k_c sup_qd``.  Returns (gain, rhs upper end),
    the certified bound below which the gain's smallest eigenvalue must not
    fall for any gains (the rhs does not depend on them), or None when the
    condition is not of that form.
    """
    theorem = ctx.theorem
    lhs = _inline(theorem, condition.lhs)
    gains = set(theorem.gain_names)
    if isinstance(lhs, sy.Declared) and type(lhs) in (sy.lambda_min, sy.definiteness):
        (argument,) = lhs.args
        gain = argument.name if isinstance(argument, sp.MatrixSymbol) else None
    elif isinstance(lhs, sp.Symbol):
        gain = lhs.name
    else:
        return None
    if gain not in gains or set(theorem.needs(condition.id)) - {gain} & gains:
        return None
    if set(sy.names(_inline(theorem, condition.rhs))) & gains:
        return None
    return gain, condition.sides(ctx.quantities)[1].hi


def _inline(theorem: Theorem, expr: sp.Expr, on: str | None = None) -> sp.Expr:
    """``expr`` with every quantity given by an expression replaced by it, recursively
    (with ``on``: only the quantities that depend on that gain)."""
    table = {
        sy.scalar(q.id): q.expr
        for q in theorem.quantities
        if q.expr is not None and (on is None or on in theorem.dependencies(q.id))
    }
    for _ in range(len(table) + 1):
        replaced = expr.xreplace(table)
        if replaced == expr:
            return expr
        expr = replaced
    return expr


def threshold_of(ctx: Context, condition_id: str, gain: str) -> Value:
    """The value of lambda_min(gain) at which a condition's margin crosses zero.

    The margin ``lhs - rhs``, with the quantities depending on the gain
    replaced by their expressions, must be affine in ``x = lambda_min(gain)``
    with a certified positive slope (so the condition holds exactly for x
    above the root); the root is solved for symbolically and evaluated on the
    context's intervals, the other quantities at their certified values.

    Raises
    ------
    ValueError
        When the margin is not of that form.
    """
    theorem = ctx.theorem
    condition = theorem.condition(condition_id)
    x = sp.Dummy("x", real=True)
    eig = sy.lambda_min(sy.matrix(gain))
    # the written tree is kept (sympy.evaluate(False)), so that the root is evaluated in
    # the conditions' own order of operations rather than a regrouped, wider one
    with sp.evaluate(False):
        margin = _inline(theorem, condition.lhs - condition.rhs, on=gain).xreplace({eig: x})
        at_zero = margin.xreplace({x: sp.Integer(0)})
    if gain in sy.names(margin):
        raise ValueError(f"{condition_id} depends on {gain} other than through lambda_min")
    slope = sp.diff(margin, x)
    if slope.has(x) or not sy.evaluate(slope, ctx.quantities).lo > 0:
        raise ValueError(f"{condition_id} is not increasing affinely in lambda_min({gain})")
    return -sy.evaluate(at_zero, ctx.quantities) / sy.evaluate(slope, ctx.quantities)


def generated(ctx: Context, m: cp.Variable) -> Formulation | None:
    """The program generated from the conditions, when every one is a bound on one gain.

    Each condition ``lambda_min(G) >= rhs`` (or ``g >= rhs``, the law's
    requirements ``> 0`` among them) with a gain-free rhs becomes
    ``lambda_min(G) >= rhs_hi + m``: an LMI (linear for scalar and diagonal
    gains).  None when some condition is not of that form (the theorem then
    needs a program of its own, :data:`PROGRAMS`).  The torque objective takes
    the gains the law declares as its position and velocity feedback.
    """
    bounds = []
    for c in ctx.theorem.all_conditions:
        found = _affine_bound(ctx, c)
        if found is None:
            return None
        bounds.append((c.id, *found))
    free = _free(ctx, list(ctx.theorem.gain_names))
    cons = [(cid, free[g].lmin >= rhs + m) for cid, g, rhs in bounds]
    e, ed = ctx.errors
    feedback = {s.name: s.feedback for s in ctx.theorem.gains if s.feedback}
    torque = sum(free[g].lmax * (e if role == "position" else ed) for g, role in feedback.items())
    return Formulation(
        free=free,
        constraints=cons,
        lmax={k: g.lmax for k, g in free.items()},
        trace={k: g.trace for k, g in free.items()},
        torque=torque,
        torque_gains=set(feedback),
        distance=_distance(ctx, free),
        finish=_values(free),
    )


def round_up(x: float, digits: int = SIGNIFICANT) -> float:
    """``x`` rounded up to ``digits`` significant digits."""
    if x == 0 or not math.isfinite(x):
        return x
    d = Decimal(repr(float(x)))
    step = Decimal(1).scaleb(d.adjusted() - (digits - 1))
    return float(d.quantize(step, rounding=ROUND_CEILING))


_TIE_DIGITS = 7  # significant digits of gains tied by the law, so their products stay exact


def _short_decimal(x: float, step: Fraction | None = None) -> Fraction:
    """``x`` as a decimal of _TIE_DIGITS significant digits (a multiple of ``step`` when given).

    With ``step = q 10^-k`` for a ratio ``p/q``, ``(p/q) x`` is itself a short
    decimal, so the law's ties ``K_p = sigma K_v``, ``eta = mu K_v`` hold exactly
    in the decimals a case file writes.
    """
    d = Decimal(repr(float(x)))
    unit = Fraction(Decimal(1).scaleb(d.adjusted() - (_TIE_DIGITS - 1)))
    if step is not None:
        # a multiple of step near the same resolution: step times a power of ten
        scale = Fraction(10) ** math.floor(math.log10(float(unit / step)))
        unit = step * scale
    return round(Fraction(d) / unit) * unit


def _as_float(x: Fraction) -> float:
    """A short decimal as the float that prints as it (exact round trip up to 15 digits)."""
    return float(Decimal(x.numerator) / Decimal(x.denominator))


def tied_gains(
    sigma: float, kv: np.ndarray, mu: Fraction
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(sigma, K_v, K_p = sigma K_v, eta = mu K_v) as floats of decimals whose ties are exact.

    The checker decides ``K_p = sigma K_v`` and ``eta = mu K_v`` exactly on the
    decimals written in the case file; sigma and the entries of K_v are
    rounded to _TIE_DIGITS digits (the program's margin covers that), K_v's on
    multiples of mu's denominator, and the products are then exact decimals
    of at most 15 digits, which floats carry through ``repr`` unchanged.
    """
    s = _short_decimal(sigma)
    step = Fraction(mu.denominator)
    k = np.vectorize(lambda x: _short_decimal(x, step) if x != 0 else Fraction(0), otypes=[object])(
        kv
    )
    to_float = np.vectorize(_as_float, otypes=[float])
    return _as_float(s), to_float(k), to_float(k * s), to_float(k * mu)


def as_form(matrix: np.ndarray, form: Form) -> np.ndarray:
    """A matrix in the case's form when that form can hold it, else the next general one."""
    off = matrix - np.diag(np.diag(matrix))
    diag = np.diag(matrix)
    if np.any(off != 0):
        return matrix
    if form == "scalar" and np.all(diag == diag[0]):
        return np.array(float(diag[0]))
    return diag if form != "full" else matrix


def _doilc(ctx: Context, m: cp.Variable) -> Formulation:
    case, n = ctx.case, ctx.case.model.n
    free = _free(ctx, ["K_v"])
    kv = free["K_v"]
    # the case's ratio, exactly as written
    exact_eta = case.exact_gain("eta", n, theorem=ctx.theorem.id)
    exact_kv = case.exact_gain("K_v", n, theorem=ctx.theorem.id)
    ratio = exact_eta[0, 0] / exact_kv[0, 0]
    mu_exact = Fraction(int(ratio.p), int(ratio.q))
    mu = float(mu_exact)
    sigma = cp.Parameter(nonneg=True, name="sigma")
    square = cp.Parameter(nonneg=True, name="sigma_squared")
    # the right side of sigma^2 >= 2 psi from the condition itself, at its certified upper end
    two_psi = ctx.theorem.condition("sigma2_ge_2psi").sides(ctx.quantities)[1].hi
    cons = [
        ("sigma2_ge_2psi", two_psi * (1 + m) <= square),
        ("kv_sigma_eta", kv.lmin - sigma >= mu / 2 * kv.lmax + m),
        *_requirements(ctx, free, m),
    ]
    e, ed = ctx.errors
    beta2 = ctx.values["beta2"].hi
    sigma0 = case.scalar("sigma", theorem=ctx.theorem.id)
    forms = {k: form_of(case.gains.get(k)) for k in ("K_p", "eta")}

    def finish(values: dict[str, np.ndarray], s: float | None) -> dict[str, np.ndarray]:
        kv_value = np.asarray(values["K_v"], dtype=float)
        matrix = kv_value * np.eye(n) if kv_value.ndim == 0 else kv_value
        matrix = np.diag(matrix) if matrix.ndim == 1 else matrix
        sigma, kv, kp, eta = tied_gains(float(s), matrix, mu_exact)
        return {
            "sigma": np.array(sigma),
            "K_v": as_form(kv, form_of(kv_value)),
            "K_p": as_form(kp, forms["K_p"]),
            "eta": as_form(eta, forms["eta"]),
        }

    return Formulation(
        free=free,
        constraints=cons,
        lmax={"sigma": sigma, "K_v": kv.lmax, "K_p": sigma * kv.lmax, "eta": mu * kv.lmax},
        trace={"sigma": sigma, "K_v": kv.trace, "K_p": sigma * kv.trace, "eta": mu * kv.trace},
        # the law's PD part sits inside M(q)[K_v edot + K_p e]: |.| <= beta2 (...)
        torque=beta2 * (sigma * kv.lmax * e + kv.lmax * ed),
        torque_gains={"sigma", "K_v", "K_p", "eta"},
        # sigma is searched outside the program: its term is a constant of each inner program
        distance=_distance(ctx, free) + cp.abs(sigma - sigma0) / sigma0,
        finish=finish,
        search=Search("sigma", sigma, square, case.scalar("sigma", theorem=ctx.theorem.id)),
        notes=[
            f"K_p = sigma K_v and eta = mu K_v with mu = {mu:.6g} kept at the case's ratio",
        ],
    )


def _sadegh(ctx: Context, m: cp.Variable) -> Formulation:
    case, q = ctx.case, ctx.quantities
    free = _free(ctx, ["F_v", "sigma_n", "Gamma", "K_L", "delta"])
    lam = q.lambda_p
    theorem = ctx.theorem
    # both bounds come from the conditions' own expressions: sigma_n's right side, and the
    # lambda_min(F_v) at which split_exists's margin (increasing in it) crosses zero
    a = theorem.condition("split_a_positive").sides(q)[0]
    cons = [
        ("sigma_n", free["sigma_n"].lmin >= theorem.condition("sigma_n").sides(q)[1].hi * (1 + m)),
        *_requirements(ctx, free, m),
    ]
    impossible = {}
    if a.lo > 0:
        threshold = threshold_of(ctx, "split_exists", "F_v").hi
        cons.append(("split_exists", free["F_v"].lmin >= threshold * (1 + m)))
    else:
        impossible["split_exists"] = (
            f"lambda_p - c = {a.lo:.6g} <= 0: no F_v gives a split for lambda_p = {lam.est:g}"
        )
    e, ed = ctx.errors
    ev = ed + lam.est * e
    fp = float(np.max(np.linalg.eigvalsh(case.gain("F_p", case.model.n, theorem=ctx.theorem.id))))
    names = {s.name for s in ctx.theorem.gains}
    kept = [k for k in ("lambda_p", "F_p", "dt") if k in names and k not in ctx.outer]
    return Formulation(
        free=free,
        constraints=cons,
        lmax={k: g.lmax for k, g in free.items()},
        trace={k: g.trace for k, g in free.items()},
        # F_v e_v + F_p e + sigma_n |e|^2 e_v with e_v = edot + lambda_p e
        torque=free["F_v"].lmax * ev + fp * e + free["sigma_n"].lmax * e**2 * ev,
        torque_gains={"F_v", "sigma_n"},
        distance=_distance(ctx, free),
        finish=_values(free),
        scale="F_v",
        impossible=impossible,
        notes=[f"{', '.join(kept)} kept from the case"],
    )


PROGRAMS: dict[str, Callable[[Context, cp.Variable], Formulation]] = {
    "doilc": _doilc,
    **dict.fromkeys(("dccl", "dcal", "rcl", "hrcl"), _sadegh),
}
"""Programs written out for theorems whose conditions are not all bounds on one gain
(:func:`generated`), by theorem id."""


def formulate(ctx: Context, m: cp.Variable) -> Formulation:
    """The program of the context's theorem: generated from its conditions, else its own.

    Raises
    ------
    InputError
        When the theorem has neither (``verify tune`` answers "not supported", exit 2).
    """
    found = generated(ctx, m)
    if found is not None:
        return found
    program = PROGRAMS.get(ctx.theorem.id)
    if program is None:
        raise InputError(
            str(ctx.case.path),
            "theorem",
            f"tuning is not supported for this theorem ({ctx.theorem.id}): its conditions are "
            "not all bounds on one gain, and it has no program of its own",
        )
    return program(ctx, m)
