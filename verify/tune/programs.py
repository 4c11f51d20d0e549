r"""The convex program of a theorem, generated from its conditions' expressions.

No program is written here: :func:`formulate` reads the theorem's
declarations (its gains, their requirements, the law's ties, which gains
the law's conditions only admit as the case's values, the feedback torque)
and translates every condition with :mod:`verify.tune.translate`; cvxpy's
DCP analysis then decides whether the program is convex.  A condition the
translator cannot state, or whose statement is not DCP, makes the theorem
"not supported" (an input error, exit code 2): no program is guessed.

The roles of the gains
----------------------
* **tied**: a gain the law sets from another, ``gain = factor base``
  (:attr:`verify.theorems.Theorem.ties`; DO-ILC's ``K_p = sigma K_v`` and
  ``eta = mu K_v``), substituted into every expression; a factor the theorem
  leaves unnamed is the case's ratio, exactly as written;
* **searched**: a scalar gain a tie multiplies another gain by (sigma): the
  tie is bilinear in it, so it is a :class:`cvxpy.Parameter` of the program
  and searched outside it (:mod:`verify.tune`);
* **held**: a gain the theorem declares the conditions nonlinear in
  (:attr:`verify.theorems.GainSpec.held`, e.g. Sadegh et al.'s lambda_p, F_p,
  dt), or one the caller searches outside (``outer``): the case's value;
* **decision**: every other gain, a cvxpy variable in the form the case
  writes it (a scalar ``g I``, a list a diagonal, rows a full symmetric
  matrix whose eigenvalue bounds are then LMIs).

The conditions
--------------
Each condition ``lhs >= rhs`` (or ``>``), with the quantities that depend on
a gain the program moves replaced by their expressions, is split into the
terms that read such a gain (``G``) and the rest (``K``, evaluated once on
the certified intervals); the translator gives a lower end of ``G`` valid
for every constant in its interval, and the program states

    lo(G) >= K_hi + m |K_hi|   when K_hi != 0 and G is not lambda_min of one gain,
    lo(G) >= K_hi + m          otherwise.

An eigenvalue bound ``lambda_min(G) >= b`` of one matrix gain is made strict
in G's own units, ``G - b I >= m I`` (Tayebi's ``K_D - alpha I``, the
requirements ``G > 0``); every other inequality relative to its bound where
that is not zero (``sigma^2 >= 2 psi (1 + m)``, ``sigma_n >= (1 + lambda_p)
b3 (1 + m)``, split_exists ``lambda_min(F_v) / beta2 >= (...)(1 + m)``), and
absolutely where it is zero (``lambda_min(K_v - sigma I) - mu
lambda_max(K_v) / 2 >= m``, ``gamma >= m``).  Besides:

* a condition that reads no gain the program moves is decided by the
  checker at the case's values: it is dropped when it holds, and makes the
  program infeasible (``impossible``, with the reason) when it does not;
* a condition that reads a quantity the theorem declares as a numeric
  function rather than an expression (Sadegh et al.'s split, hrcl's
  F_v1 and lambda_v) is left to the checker, the oracle of
  :mod:`verify.tune` (which scales a gain until the checker certifies it);
* a condition the ties make an identity (``K_p = sigma K_v``) is dropped;
* the requirement of a tied gain follows from its base's and its factor's
  (``sigma K_v > 0`` from ``K_v > 0`` and the search over sigma > 0), and the
  searched scalar's from the search's domain: neither is stated, and the
  checker re-checks both.

For example DO-ILC, for a fixed sigma, is the SDP (an LP for a diagonal K_v)

    min  objective   s.t.  sigma^2 >= 2 psi_hi (1 + m)
                           lambda_min(K_v - sigma I) >= mu lambda_max(K_v) / 2 + m
                           lambda_min(K_v) >= m

and the Sadegh laws, with lambda_p and F_p (and dt) kept, the LP in F_v,
sigma_n and the learning gains

    min  objective   s.t.  sigma_n >= ((1 + lambda_p) b3)_hi (1 + m)
                           min(lambda_min(F_v) / beta2_hi, lambda_min(F_v) / beta2_lo)
                                >= (lambda_p + (4 b1 + b3)/(4 beta1) + Q12^2 / a)_hi (1 + m)
                           [requirements]  lambda_min(F_v), sigma_n, ... >= m

(split_exists, ``d - Q12^2 / a > 0`` with ``d = lambda_min(F_v)/beta2 - ...``,
as the theorem states it).

Distance to the case's gains (the ``nearest`` objective)
-------------------------------------------------------
``|g - g0| / |g0|`` for a scalar gain, the sum of that over the entries of a
diagonal one, ``||G - G0||_F / ||G0||_F`` for a full one (a zero reference
counts as 1), summed over the gains the engineer chooses independently (the
decision gains and the searched scalar; tied gains follow).  Each term is a
norm of an affine expression, so the distance is convex; a relative rather
than a logarithmic metric because ``|log g - log g0|`` is not convex in g.

The torque objective
--------------------
The bound on the law's feedback torque over ``|e| <= e_max, |edot| <=
edot_max`` is the theorem's declaration (:attr:`verify.theorems.Theorem.torque`,
an expression in ``e_max`` and ``edot_max``), or, without one, the sum over
the gains the law declares as feedback (:attr:`GainSpec.feedback`) of
``lambda_max(G)`` times the envelope of the error it multiplies; it is
translated like a condition, at its upper end.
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
from verify.theorems import Quantities, Theorem, TheoremInstance, Value
from verify.theorems import symbolic as sy
from verify.theorems.atoms import definition
from verify.theorems.core import TORQUE_ENVELOPE, GainSpec
from verify.tune.translate import Matrix, NotFinite, Translator, Unsupported, terms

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

E_MAX, EDOT_MAX = (sy.scalar(name) for name in TORQUE_ENVELOPE)
"""The error envelope's symbols in a theorem's torque expression."""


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

    def matrix(self) -> Matrix:
        """The gain as the translator's matrix (``s I``, ``diag(v)`` or ``X``)."""
        return Matrix(self.form, self.var, self.size)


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


@dataclass
class Search:
    """A scalar gain searched outside the convex program (it enters as a parameter).

    ``derived`` are the parameters of the subtrees that read it alone
    (``sigma^2``), each with the function giving its value.
    """

    name: str
    param: cp.Parameter
    start: float
    derived: list[tuple[cp.Parameter, Callable[[float], float]]] = field(default_factory=list)

    def set(self, s: float) -> None:
        """Give the searched scalar, and every parameter derived from it, their values."""
        self.param.value = s
        for param, function in self.derived:
            param.value = function(s)


@dataclass
class Formulation:
    """A program over the gains of one theorem, its constraints tagged with condition ids.

    Attributes
    ----------
    free : dict of str to Gain
        Decision gains.
    constraints : list of (str, constraint)
        Each tagged with the theorem condition it states.
    lmax, trace : dict of str to expression
        Largest eigenvalue and trace of every tuned gain, decided, searched or tied.
    torque : expression or None
        Upper bound on the law's feedback torque over the error envelope (None
        where the theorem's torque has no convex statement: ``torque_reason``).
    torque_gains : set of str
        The tuned gains the torque bound accounts for; the others are minimised beside it.
    distance : expression
        Relative distance of the independent gains to the case's (module docstring).
    finish : callable
        Free values (and the searched scalar) -> every tuned gain in the case's form.
    search : Search or None
    impossible : dict of str to str
        Conditions no choice of the free gains can meet, with the reason.
    oracle : tuple of str
        Conditions left to the checker (they read the theorem's numeric functions).
    notes : list of str
    torque_reason : str
    """

    free: dict[str, Gain]
    constraints: list[tuple[str, cp.Constraint]]
    lmax: dict[str, cp.Expression]
    trace: dict[str, cp.Expression]
    torque: cp.Expression | None
    torque_gains: set[str]
    distance: cp.Expression
    finish: Callable[[dict[str, np.ndarray], float | None], dict[str, np.ndarray]]
    search: Search | None = None
    impossible: dict[str, str] = field(default_factory=dict)
    oracle: tuple[str, ...] = ()
    notes: list[str] = field(default_factory=list)
    torque_reason: str = ""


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


# -- the roles of the gains ------------------------------------------------------------


@dataclass(frozen=True)
class _Tie:
    gain: str
    factor: str | None
    base: str
    ratio: Fraction | None  # the case's ratio, for a factor the theorem leaves unnamed


@dataclass(frozen=True)
class _Roles:
    decision: tuple[str, ...]
    searched: str | None
    held: tuple[str, ...]
    ties: tuple[_Tie, ...]

    @property
    def moving(self) -> set[str]:
        """Every gain the program varies, tied ones included."""
        return {*self.decision, *([self.searched] if self.searched else []), *self.tied}

    @property
    def tied(self) -> set[str]:
        return {t.gain for t in self.ties}


def _unsupported(ctx: Context, reason: str) -> InputError:
    return InputError(
        str(ctx.case.path),
        "theorem",
        f"tuning is not supported for this theorem ({ctx.theorem.id}): {reason}",
    )


def _roles(ctx: Context) -> _Roles:
    theorem, case = ctx.theorem, ctx.case
    specs = {s.name: s for s in theorem.gains}
    ties = []
    for gain, factor, base in theorem.ties:
        ratio = None
        if factor is None:
            n = ctx.size(specs[base])
            written = case.exact_gain(gain, n, theorem=theorem.id)[0, 0]
            exact = written / case.exact_gain(base, n, theorem=theorem.id)[0, 0]
            ratio = Fraction(int(exact.p), int(exact.q))
        ties.append(_Tie(gain, factor, base, ratio))
    factors = list(dict.fromkeys(t.factor for t in ties if t.factor is not None))
    if len(factors) > 1:
        raise _unsupported(ctx, f"the ties are bilinear in {', '.join(factors)}: one is searched")
    searched = factors[0] if factors else None
    if searched is not None and specs[searched].size != "scalar":
        raise _unsupported(ctx, f"the tie factor {searched} is not a scalar gain")
    tied = {t.gain for t in ties}
    held = tuple(s.name for s in theorem.gains if s.held or s.name in ctx.outer)
    decision = tuple(
        s.name for s in theorem.gains if s.name not in tied | set(held) and s.name != searched
    )
    for t in ties:
        if t.base not in decision:
            raise _unsupported(ctx, f"{t.gain} is tied to {t.base}, which the program keeps")
    return _Roles(decision, searched, held, tuple(ties))


def _tie_table(ctx: Context, roles: _Roles) -> dict[sp.Basic, sp.Basic]:
    specs = {s.name: s for s in ctx.theorem.gains}
    table = {}
    for t in roles.ties:
        factor = (
            sy.scalar(t.factor) if t.factor else sp.Rational(t.ratio.numerator, t.ratio.denominator)
        )
        table[specs[t.gain].symbol] = factor * specs[t.base].symbol
    return table


def _inline(theorem: Theorem, expr: sp.Expr, moving: set[str]) -> sp.Expr | None:
    """``expr`` with each quantity that depends on a moving gain replaced by its expression,
    recursively; None when it reads such a quantity that is a numeric function."""
    table, numeric = {}, set()
    for q in theorem.quantities:
        if set(theorem.dependencies(q.id)) & moving:
            if q.expr is None:
                numeric.add(q.id)
            else:
                table[sy.scalar(q.id)] = q.expr
    # the written tree is kept, so that the gain-free parts are evaluated in the
    # conditions' own order of operations rather than a regrouped, wider one
    with sp.evaluate(False):
        for _ in range(len(table) + 1):
            replaced = expr.xreplace(table)
            if replaced == expr:
                break
            expr = replaced
    return None if set(sy.names(expr)) & numeric else expr


# -- the program ----------------------------------------------------------------------


def _eigenvalue_of_gain(expr: sp.Basic) -> bool:
    """Whether ``expr`` is the smallest eigenvalue of one matrix gain, as written."""
    smallest = getattr(definition(expr), "smallest_eigenvalue", False)
    return smallest and isinstance(expr.args[0], sp.MatrixSymbol)


class _Builder:
    """Translates one theorem's conditions and objectives on one context."""

    def __init__(self, ctx: Context, m: cp.Variable) -> None:
        self.ctx, self.m = ctx, m
        self.roles = _roles(ctx)
        specs = {s.name: s for s in ctx.theorem.gains}
        self.specs = specs
        # a gain the law takes as k I (DO-ILC's K_v) is one scalar, whatever the case writes
        self.free = {
            k: make_gain(
                k,
                "scalar" if specs[k].identity else form_of(ctx.case.gains.get(k)),
                ctx.size(specs[k]),
            )
            for k in self.roles.decision
        }
        searched = {}
        self.search = None
        if self.roles.searched:
            name = self.roles.searched
            start = ctx.case.scalar(name, theorem=ctx.theorem.id)
            if not start > 0:
                raise InputError(
                    str(ctx.case.path), f"gains.{name}", "must be positive (it is searched)"
                )
            searched[name] = cp.Parameter(nonneg=True, name=name)
            self.search = Search(name, searched[name], start)
        self.tr = Translator(
            ctx.quantities,
            {k: g.matrix() if specs[k].size != "scalar" else g.var for k, g in self.free.items()},
            searched,
            self.search.derived if self.search else [],
        )
        self.ties = _tie_table(ctx, self.roles)

    def prepare(self, expr: sp.Expr) -> sp.Expr | None:
        """Quantities inlined and the ties substituted (None: a numeric function moves)."""
        expr = _inline(self.ctx.theorem, expr, self.roles.moving)
        if expr is None:
            return None
        with sp.evaluate(False):
            return expr.xreplace(self.ties)

    def conditions(self) -> tuple[list, dict[str, str], list[str]]:
        """(tagged constraints, impossible conditions, conditions left to the oracle)."""
        theorem, roles = self.ctx.theorem, self.roles
        implied = {
            spec.condition(theorem.law).id
            for spec in theorem.gains
            if spec.requirement and (spec.name in roles.tied or spec.name == roles.searched)
        }
        constraints, impossible, oracle, fixed = [], {}, [], []
        for c in theorem.all_conditions:
            if c.id in implied:
                continue
            lhs, rhs = self.prepare(c.lhs), self.prepare(c.rhs)
            if lhs is None or rhs is None:
                oracle.append(c.id)
                continue
            items = [*terms(lhs), *terms(rhs, -1)]
            moving = [(s, t) for s, t in items if self.tr.moves(t)]
            if not moving:
                fixed.append(c.id)
                continue
            try:
                stated = self.state(c, items, moving)
            except NotFinite as exc:
                impossible[c.id] = f"a gain-free part is not finite: {exc}"
                continue
            except Unsupported as exc:
                raise _unsupported(self.ctx, f"condition {c.id}: {exc}") from None
            if isinstance(stated, str):
                impossible[c.id] = stated
            elif stated is not None:
                constraints.append((c.id, stated))
        if fixed:
            # decided by the checker at the case's values, in one evaluation
            ctx = self.ctx
            instance = TheoremInstance(ctx.theorem, ctx.case, ctx.values)
            for cid, verdict in instance.verdicts(conditions=fixed).items():
                if verdict != "holds":
                    impossible[cid] = (
                        "reads no gain the program moves, and the checker finds it "
                        f"{verdict} with the case's values"
                    )
        return constraints, impossible, oracle

    def state(self, c, items, moving) -> cp.Constraint | str | None:
        """The constraint of one condition (None: an identity of the ties; str: impossible)."""
        fixed = [
            t if s > 0 else sp.Mul(-1, t, evaluate=False) for s, t in items if not self.tr.moves(t)
        ]
        bound = -float(self.tr.constant(sp.Add(*fixed, evaluate=False)).lo.value) if fixed else 0.0
        total = None
        for s, t in moving:
            part = self.tr.scalar(t)
            part = part if s > 0 else -part
            total = part if total is None else total + part
        strict = c.relation == ">"
        if total.numeric:
            value = float(total.lo.value)
            if value > bound or (value == bound and not strict):
                return None
            return f"{value:g} against {bound:g} whatever the gains"
        # an eigenvalue bound lambda_min(G) >= b is made strict in G's own units (G - b I >= m I);
        # any other inequality relative to its bound, where that is not zero
        eigenvalue = len(moving) == 1 and moving[0][0] > 0 and _eigenvalue_of_gain(moving[0][1])
        weight = abs(bound) if not eigenvalue and bound != 0 else 1.0
        constraint = total.lo >= bound + weight * self.m
        if not constraint.is_dcp():
            raise Unsupported("its statement in the gains is not convex (not DCP)")
        return constraint

    def tied_matrix(self, tie: _Tie) -> Matrix:
        return self.tr.matrix(self.prepare(self.specs[tie.gain].symbol))

    def torque(self) -> tuple[cp.Expression | None, set[str], str]:
        """Upper bound of the theorem's feedback torque, the gains it reads, or why not."""
        theorem = self.ctx.theorem
        expr = theorem.torque
        if expr is None:
            envelope = {"position": E_MAX, "velocity": EDOT_MAX}
            parts = [
                sy.lambda_max(s.symbol) * envelope[s.feedback]
                if s.size != "scalar"
                else s.symbol * envelope[s.feedback]
                for s in theorem.gains
                if s.feedback
            ]
            if not parts:
                return None, set(), "the law declares no feedback gains"
            expr = sp.Add(*parts)
        e, ed = self.ctx.errors
        with sp.evaluate(False):
            expr = expr.xreplace({E_MAX: sp.Float(e), EDOT_MAX: sp.Float(ed)})
        expr = self.prepare(expr)
        if expr is None:
            return None, set(), "it reads a numeric function of the gains"
        try:
            hi = self.tr.scalar(expr).hi
        except (Unsupported, NotFinite) as exc:
            return None, set(), str(exc)
        if not cp.Minimize(hi).is_dcp():
            return None, set(), "it is not convex in the gains (not DCP)"
        return hi, set(sy.names(expr)) & self.roles.moving, ""

    def finish(self) -> Callable[[dict[str, np.ndarray], float | None], dict[str, np.ndarray]]:
        roles, case, ctx = self.roles, self.ctx.case, self.ctx

        def finish(values: dict[str, np.ndarray], s: float | None) -> dict[str, np.ndarray]:
            out = {k: values[k] for k in roles.decision}
            if roles.searched is not None:
                out[roles.searched] = np.array(float(s))
            if not roles.ties:
                return out
            # the checker decides the ties exactly on the decimals the case file writes: the
            # factor and the base are rounded to short decimals (the margin covers that), the
            # base on multiples of the ratios' denominators, so the products are exact too
            factor = _short_decimal(float(s)) if roles.searched is not None else None
            if factor is not None:
                out[roles.searched] = np.array(_as_float(factor))
            for base in dict.fromkeys(t.base for t in roles.ties):
                on = [t for t in roles.ties if t.base == base]
                step = math.lcm(*(t.ratio.denominator for t in on if t.ratio is not None), 1)
                value = np.asarray(values[base], dtype=float)
                n = ctx.size(self.specs[base])
                matrix = value * np.eye(n) if value.ndim == 0 else value
                matrix = np.diag(matrix) if matrix.ndim == 1 else matrix
                k = np.vectorize(
                    lambda x, step=step: _short_decimal(x, Fraction(step)) if x else Fraction(0),
                    otypes=[object],
                )(matrix)
                out[base] = as_form(_floats(k), form_of(case.gains.get(base)))
                for t in on:
                    r = t.ratio if t.ratio is not None else factor
                    out[t.gain] = as_form(_floats(k * r), form_of(case.gains.get(t.gain)))
            return out

        return finish

    def notes(self, oracle: list[str]) -> list[str]:
        notes = []
        if self.roles.ties:
            parts = [
                f"{t.gain} = {t.factor} {t.base}" if t.factor else f"{t.gain} = mu {t.base}"
                for t in self.roles.ties
            ]
            mus = [float(t.ratio) for t in self.roles.ties if t.ratio is not None]
            kept = f" with mu = {mus[0]:.6g} kept at the case's ratio" if len(mus) == 1 else ""
            notes.append(f"{' and '.join(parts)}{kept} (the law's ties)")
        kept = [k for k in self.roles.held if k not in self.ctx.outer]
        if kept:
            notes.append(f"{', '.join(kept)} kept from the case")
        if oracle:
            notes.append(
                f"{', '.join(oracle)} read numeric functions of the gains: decided by the "
                "checker as oracle, not by the program"
            )
        return notes


def _floats(x: np.ndarray) -> np.ndarray:
    return np.vectorize(_as_float, otypes=[float])(x)


def formulate(ctx: Context, m: cp.Variable) -> Formulation:
    """The program of the context's theorem, generated from its declarations.

    Raises
    ------
    InputError
        When a condition cannot be stated in cvxpy or its statement is not DCP
        (``verify tune`` answers "not supported", exit 2).
    """
    b = _Builder(ctx, m)
    constraints, impossible, oracle = b.conditions()
    lmax = {}
    trace = {}
    for spec in ctx.theorem.gains:
        k = spec.name
        if k in b.free:
            lmax[k], trace[k] = b.free[k].lmax, b.free[k].trace
        elif k == b.roles.searched:
            lmax[k] = trace[k] = b.search.param
        elif k in b.roles.tied:
            tie = next(t for t in b.roles.ties if t.gain == k)
            matrix = b.tied_matrix(tie)
            lmax[k], trace[k] = matrix.lmax(), matrix.trace(ctx.size(spec))
    torque, read, reason = b.torque()
    independent = {*b.free, *([b.roles.searched] if b.roles.searched else [])}
    distance = sum(relative_distance(g, ctx.case.gains[k]) for k, g in b.free.items())
    if b.search is not None:
        distance = distance + cp.abs(b.search.param - b.search.start) / b.search.start
    return Formulation(
        free=b.free,
        constraints=constraints,
        lmax=lmax,
        trace=trace,
        torque=torque,
        torque_gains=set(lmax) - (independent - read),
        distance=distance,
        finish=b.finish(),
        search=b.search,
        impossible=impossible,
        oracle=tuple(oracle),
        notes=b.notes(oracle),
        torque_reason=reason,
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


def as_form(matrix: np.ndarray, form: Form) -> np.ndarray:
    """A matrix in the case's form when that form can hold it, else the next general one."""
    off = matrix - np.diag(np.diag(matrix))
    diag = np.diag(matrix)
    if np.any(off != 0):
        return matrix
    if form == "scalar" and np.all(diag == diag[0]):
        return np.array(float(diag[0]))
    return diag if form != "full" else matrix
