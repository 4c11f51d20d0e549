"""Compilation of sympy expressions into vectorised interval evaluators.

A :class:`Tape` is a straight-line program built by walking the sympy trees
once with hash-consing: structurally equal subtrees (the ``cos(q2)``
shared by several matrix entries) are computed once.  Constant subtrees
are enclosed at compile time with the interval primitives themselves, so
a coefficient such as 2.57, which is no binary float, enters as the two
floats around it.  No expression text is generated or executed.

The program runs on ``N`` boxes at once (arrays ``lo, hi`` of shape
``(N, d)``) in one of four modes:

* :meth:`Tape.floats`: plain float values at points (sampling, local search);
* :meth:`Tape.enclose` with ``order=0``: interval enclosures (natural form);
* ``order=1``: also enclosures of the gradient over the box, by
  forward-mode automatic differentiation in interval arithmetic;
* ``order=2``: also the Hessian (upper triangle, packed as in
  :func:`hessian_pairs`).

Automatic differentiation needs no symbolic derivatives (sympy's ``diff``
of the PUMA's ``C(q, v)^T C(q, v)`` took about a second), and it handles
``Abs`` and ``sign`` exactly where they are smooth: on a box where their
argument keeps one sign their derivatives are ``+-1`` and ``0``; where it
may change sign the derivative enclosures are ``[-inf, inf]``, which only
disables the derivative-based forms there.  Each derivative enclosure
contains the derivative at every point of the box, by inclusion
isotonicity of the chain and product rules evaluated in interval
arithmetic.  Each register carries derivatives only with respect to the
variables it depends on (known at compile time) and is re-indexed when it
meets a register depending on more: a ``cos(q2)`` costs one gradient and
one Hessian entry, not ``d`` and ``d (d + 1) / 2``.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import casadi as ca
import numpy as np
import sympy as sp

from verify.bounds import elementary
from verify.bounds import interval as ia
from verify.errors import ComputationError

__all__ = ["Jets", "Tape", "hessian_pairs"]

_UNBOUNDED = (-np.inf, np.inf)


@functools.cache  # one per dimension; compiling a tape asks once per operation
def hessian_pairs(d: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(j, k)``, ``j <= k``, of the packed Hessian of ``d`` variables."""
    return np.triu_indices(d)


@dataclass(frozen=True)
class Jets:
    """Enclosures of values and derivatives of K outputs over N boxes.

    Attributes
    ----------
    value : (numpy.ndarray, numpy.ndarray), shape (N, K)
    gradient : (numpy.ndarray, numpy.ndarray), shape (N, K, d), or None
    hessian : (numpy.ndarray, numpy.ndarray), shape (N, K, P), or None
        ``P = d (d + 1) / 2`` entries ordered as :func:`hessian_pairs`.
    """

    value: ia.Interval
    gradient: ia.Interval | None = None
    hessian: ia.Interval | None = None


@dataclass(frozen=True)
class _Const:
    value: tuple[float, float]


@dataclass(frozen=True)
class _Reg:
    index: int


_Operand = _Const | _Reg


# -- float semantics ---------------------------------------------------------------------

_FLOAT = {
    "add": np.add,
    "sub": np.subtract,
    "mul": np.multiply,
    "neg": np.negative,
    "sqr": np.square,
    "recip": np.reciprocal,
    "sqrt": np.sqrt,
    "exp": elementary.exp,
    "sin": elementary.sin,
    "cos": elementary.cos,
    "tan": elementary.tan,
    "abs": np.abs,
    "sign": np.sign,
}

_CASADI_UNARY = {
    ca.OP_NEG: "neg",
    ca.OP_SQ: "sqr",
    ca.OP_SQRT: "sqrt",
    ca.OP_SIN: "sin",
    ca.OP_COS: "cos",
    ca.OP_TAN: "tan",
    ca.OP_EXP: "exp",
    ca.OP_FABS: "abs",
    ca.OP_SIGN: "sign",
    ca.OP_INV: "recip",
}
_CASADI_BINARY = {ca.OP_ADD: "add", ca.OP_SUB: "sub", ca.OP_MUL: "mul"}

# -- interval semantics ------------------------------------------------------------------

_ONE = (1.0, 1.0)


def _recip(a: ia.Interval) -> ia.Interval:
    return ia.div(_ONE, a)


_INTERVAL = {
    "add": ia.add,
    "sub": ia.sub,
    "mul": ia.mul,
    "neg": ia.neg,
    "sqr": ia.sqr,
    "recip": _recip,
    "sqrt": ia.sqrt,
    "exp": ia.exp,
    "sin": ia.sin,
    "cos": ia.cos,
    "tan": ia.tan,
    "abs": ia.abs_,
    "sign": ia.sign,
}

_UNARY_SYMPY = {
    sp.sin: "sin",
    sp.cos: "cos",
    sp.tan: "tan",
    sp.exp: "exp",
    sp.Abs: "abs",
    sp.sign: "sign",
}


class _Jet:
    """Value, gradient and packed Hessian enclosures of one register (None = zero)."""

    __slots__ = ("g", "h", "v")

    def __init__(self, v, g=None, h=None):
        self.v = v
        self.g = g
        self.h = h


def _col(a: ia.Interval) -> ia.Interval:
    return np.asarray(a[0])[..., None], np.asarray(a[1])[..., None]


def _add_opt(a, b):
    if a is None:
        return b
    if b is None:
        return a
    return ia.add(a, b)


def _scaled(a, c):
    """``c * a`` for a derivative ``a`` (may be None) and a per-box interval ``c``."""
    return None if a is None else ia.mul(_col(c), a)


@functools.cache  # registers share a few variable sets; the maps are read only
def _lift_map(inner: tuple[int, ...], outer: tuple[int, ...]):
    """Positions of the derivatives in ``inner`` variables among those in ``outer``.

    None when the variable sets agree.  Otherwise ``(gradient positions, packed
    Hessian positions, size of outer, packed size of outer)``.
    """
    if inner == outer:
        return None
    where = {v: i for i, v in enumerate(outer)}
    gpos = np.array([where[v] for v in inner], dtype=int)
    m = len(outer)
    table = np.full((m, m), -1, dtype=int)
    rows, cols = hessian_pairs(m)
    table[rows, cols] = np.arange(rows.size)
    a, b = hessian_pairs(len(inner))
    return gpos, table[gpos[a], gpos[b]], m, rows.size


def _scatter(part, positions: np.ndarray, size: int):
    if part is None:
        return None
    lo = np.zeros((part[0].shape[0], size))
    hi = np.zeros((part[1].shape[0], size))
    lo[:, positions] = part[0]
    hi[:, positions] = part[1]
    return lo, hi


def _lift(jet, mapping, order: int):
    """The jet with its derivatives re-indexed to a larger variable set (zeros elsewhere)."""
    if mapping is None or not isinstance(jet, _Jet):
        return jet
    gpos, hpos, m, p = mapping
    return _Jet(jet.v, _scatter(jet.g, gpos, m), _scatter(jet.h, hpos, p) if order >= 2 else None)


class Tape:
    """Interval evaluator of a list of expressions, with derivatives on request.

    Parameters
    ----------
    exprs : sequence of sympy.Expr
        The outputs.
    variables : sequence of sympy.Symbol
        The inputs, in the column order of the boxes.

    Raises
    ------
    ComputationError
        If an expression uses a symbol outside ``variables`` or a function
        or power the interval arithmetic does not provide.
    """

    def __init__(self, exprs: Sequence[sp.Expr], variables: Sequence[sp.Symbol]) -> None:
        self.variables = tuple(variables)
        self._index = {v: i for i, v in enumerate(self.variables)}
        self._memo: dict[sp.Expr, _Operand] = {}
        self._program: list[tuple[str, tuple[int, ...], int, object]] = []
        self._constants: dict[int, tuple[float, float]] = {}
        self._n_regs = len(self.variables)
        # Variables each register depends on: derivatives are kept for these only.
        self._deps: dict[int, tuple[int, ...]] = {j: (j,) for j in range(self._n_regs)}
        self._outputs = [self._visit(sp.sympify(e)) for e in exprs]
        del self._memo
        self._finish()

    @classmethod
    def from_casadi(
        cls,
        function: ca.Function,
        variables: Sequence[sp.Symbol],
        data: Sequence[tuple[float, float]] = (),
    ) -> Tape:
        """The tape of a CasADi SX function, one instruction per SX operation.

        Parameters
        ----------
        function : casadi.Function
            SX function of two dense column inputs ``(x, data)`` (or of ``x``
            alone); its outputs, flattened column by column, are the tape's.
        variables : sequence of sympy.Symbol
            Names of the box variables, one per element of ``x``.
        data : sequence of (float, float)
            Enclosures of the elements of ``data`` (constants of the tape):
            numbers that must not be rounded, such as the decimal data of a
            model file, enter the graph as inputs and are enclosed here.

        Raises
        ------
        ComputationError
            For an operation the interval arithmetic does not provide.

        Notes
        -----
        CasADi's constants (small integers and the 0.5 of its derivative rules,
        exact in binary) enter as points.  Division becomes a product with the
        enclosed reciprocal, which contains the quotient.
        """
        if not function.is_a("SXFunction"):
            raise ComputationError("Tape.from_casadi needs an SX function")
        tape = cls.__new__(cls)
        tape.variables = tuple(variables)
        tape._index = {v: i for i, v in enumerate(tape.variables)}
        tape._program = []
        tape._constants = {}
        tape._n_regs = len(tape.variables)
        tape._deps = {j: (j,) for j in range(tape._n_regs)}
        if function.nnz_in(0) != len(tape.variables):
            raise ComputationError("one variable name per element of the first input")
        if function.n_in() > 1 and function.nnz_in(1) != len(data):
            raise ComputationError("one enclosure per element of the data input")
        work: dict[int, _Operand] = {}
        outputs: list[list[_Operand | None]] = [
            [None] * function.nnz_out(k) for k in range(function.n_out())
        ]
        for k in range(function.n_instructions()):
            op = function.instruction_id(k)
            out = function.instruction_output(k)
            where = function.instruction_input(k)
            if op == ca.OP_INPUT:
                index, offset = where[:2]
                if index == 0:
                    work[out[0]] = _Reg(offset)
                else:
                    work[out[0]] = _Const(tuple(float(v) for v in data[offset]))
                continue
            if op == ca.OP_OUTPUT:
                outputs[out[0]][out[1]] = work[where[0]]
                continue
            args = [work[i] for i in where if i >= 0]
            if op == ca.OP_CONST:
                value = Fraction(function.instruction_constant(k))
                work[out[0]] = _Const(ia.const(value))
            elif op == ca.OP_ASSIGN:
                work[out[0]] = args[0]
            elif op in _CASADI_UNARY:
                work[out[0]] = tape._emit(_CASADI_UNARY[op], args[:1])
            elif op == ca.OP_TWICE:
                work[out[0]] = tape._times_constant(args[0], (2.0, 2.0))
            elif op == ca.OP_DIV:
                work[out[0]] = tape._emit("mul", [args[0], tape._emit("recip", [args[1]])])
            elif op in _CASADI_BINARY:
                work[out[0]] = tape._emit(_CASADI_BINARY[op], args[:2])
            else:
                raise ComputationError(f"no interval enclosure for CasADi operation {op}")
        zero = _Const((0.0, 0.0))
        # structural zeros of sparse outputs are exact zeros
        dense: list[_Operand] = []
        for k in range(function.n_out()):
            sparsity = function.sparsity_out(k)
            values = outputs[k]
            full = [zero] * sparsity.numel()
            for position, nz in zip(sparsity.find(), range(len(values)), strict=True):
                full[position] = values[nz]
            dense.extend(full)
        tape._outputs = dense
        tape._finish()
        return tape

    def _finish(self) -> None:
        self._free_after = self._liveness()
        self._lifts = [
            (
                hessian_pairs(len(self._deps[out])),
                tuple(_lift_map(self._deps[a], self._deps[out]) for a in args),
            )
            for _, args, out, _ in self._program
        ]
        self._output_lifts = [
            _lift_map(self._deps[o.index], tuple(range(self.dim))) if isinstance(o, _Reg) else None
            for o in self._outputs
        ]

    @property
    def n_outputs(self) -> int:
        """Number of output expressions K."""
        return len(self._outputs)

    @property
    def dim(self) -> int:
        """Number of variables d."""
        return len(self.variables)

    @property
    def n_operations(self) -> int:
        """Number of operations per evaluation (after sharing and constant folding)."""
        return len(self._program)

    # -- evaluation --------------------------------------------------------------------

    def floats(self, x: np.ndarray) -> np.ndarray:
        """Float values (not rounded outward) at the points ``x`` of shape (N, d); (N, K)."""
        n = x.shape[0]
        regs: list = [None] * self._n_regs
        for j in range(self.dim):
            regs[j] = np.ascontiguousarray(x[:, j])
        for index, value in self._constants.items():
            regs[index] = ia.mid(value)
        with np.errstate(all="ignore"):
            for step, (kind, args, out, param) in enumerate(self._program):
                if kind == "scale":
                    regs[out] = ia.mid(param) * regs[args[0]]
                elif kind == "pow":
                    regs[out] = regs[args[0]] ** param
                else:
                    regs[out] = _FLOAT[kind](*(regs[a] for a in args))
                for dead in self._free_after[step]:
                    regs[dead] = None
        out = np.empty((n, self.n_outputs))
        for k, operand in enumerate(self._outputs):
            out[:, k] = (
                ia.mid(operand.value) if isinstance(operand, _Const) else regs[operand.index]
            )
        return out

    def enclose(self, lo: np.ndarray, hi: np.ndarray, order: int = 0) -> Jets:
        """Enclosures of the outputs (and derivatives up to ``order``) over the boxes.

        Parameters
        ----------
        lo, hi : numpy.ndarray, shape (N, d)
            Corners of the boxes (``lo == hi`` for points).
        order : {0, 1, 2}
            Highest derivative order.

        Returns
        -------
        Jets
            A bound that could not be established is infinite.
        """
        n, d = lo.shape[0], self.dim
        regs: list = [None] * self._n_regs
        unit = np.ones((1, 1))
        for j in range(d):
            value = (np.ascontiguousarray(lo[:, j]), np.ascontiguousarray(hi[:, j]))
            regs[j] = value if order == 0 else _Jet(value, (unit, unit))
        for index, value in self._constants.items():
            regs[index] = value if order == 0 else _Jet(value)
        with np.errstate(all="ignore"):
            for step, (kind, args, out, param) in enumerate(self._program):
                if order == 0:
                    regs[out] = self._interval(kind, [regs[a] for a in args], param)
                else:
                    pairs, lifts = self._lifts[step]
                    operands = [_lift(regs[a], m, order) for a, m in zip(args, lifts, strict=True)]
                    regs[out] = self._jet(kind, operands, param, order, pairs)
                for dead in self._free_after[step]:
                    regs[dead] = None
            return self._collect(regs, n, order, d, d * (d + 1) // 2)

    def _collect(self, regs, n: int, order: int, d: int, p: int) -> Jets:
        k = self.n_outputs
        value = (np.empty((n, k)), np.empty((n, k)))
        gradient = (np.zeros((n, k, d)), np.zeros((n, k, d))) if order >= 1 else None
        hessian = (np.zeros((n, k, p)), np.zeros((n, k, p))) if order >= 2 else None
        for i, operand in enumerate(self._outputs):
            if isinstance(operand, _Const):
                value[0][:, i], value[1][:, i] = operand.value
                continue
            reg = regs[operand.index]
            jet = _lift(reg, self._output_lifts[i], order) if order >= 1 else None
            v = jet.v if jet is not None else reg
            value[0][:, i], value[1][:, i] = v
            if jet is not None and jet.g is not None:
                gradient[0][:, i], gradient[1][:, i] = jet.g
            if order >= 2 and jet.h is not None:
                hessian[0][:, i], hessian[1][:, i] = jet.h
        return Jets(
            ia.sanitize(value),
            None if gradient is None else ia.sanitize(gradient),
            None if hessian is None else ia.sanitize(hessian),
        )

    @staticmethod
    def _interval(kind: str, operands, param):
        if kind == "scale":
            return ia.scale(operands[0], param)
        if kind == "pow":
            return ia.pow_int(operands[0], param)
        return _INTERVAL[kind](*operands)

    @staticmethod
    def _jet(kind: str, operands, param, order: int, pairs) -> _Jet:
        """Forward-mode rule of one operation (see the module docstring)."""
        if kind in ("add", "sub"):
            a, b = operands
            op = ia.add if kind == "add" else ia.sub
            v = op(a.v, b.v)
            if kind == "sub":
                b = _Jet(
                    b.v, None if b.g is None else ia.neg(b.g), None if b.h is None else ia.neg(b.h)
                )
            return _Jet(v, _add_opt(a.g, b.g), _add_opt(a.h, b.h) if order >= 2 else None)
        if kind == "neg":
            (a,) = operands
            return _Jet(
                ia.neg(a.v),
                None if a.g is None else ia.neg(a.g),
                None if a.h is None else ia.neg(a.h),
            )
        if kind == "scale":
            (a,) = operands
            return _Jet(
                ia.scale(a.v, param),
                None if a.g is None else ia.scale(a.g, param),
                None if a.h is None else ia.scale(a.h, param),
            )
        if kind == "mul":
            a, b = operands
            v = ia.mul(a.v, b.v)
            g = _add_opt(_scaled(a.g, b.v), _scaled(b.g, a.v))
            h = None
            if order >= 2:
                h = _add_opt(_scaled(a.h, b.v), _scaled(b.h, a.v))
                if a.g is not None and b.g is not None:
                    j, k = pairs
                    cross = ia.add(
                        ia.mul((a.g[0][:, j], a.g[1][:, j]), (b.g[0][:, k], b.g[1][:, k])),
                        ia.mul((b.g[0][:, j], b.g[1][:, j]), (a.g[0][:, k], a.g[1][:, k])),
                    )
                    h = _add_opt(h, cross)
            return _Jet(v, g, h)
        (a,) = operands
        v, first, second = _unary(kind, a.v, param, order)
        if a.g is None:
            return _Jet(v)
        g = ia.mul(_col(first), a.g)
        h = None
        if order >= 2:
            h = _scaled(a.h, first)
            j, k = pairs
            gj = (a.g[0][:, j], a.g[1][:, j])
            gk = (a.g[0][:, k], a.g[1][:, k])
            product = ia.mul(gj, gk)
            squares = ia.sqr(gj)  # tighter than the product on the diagonal
            diagonal = j == k
            outer = (
                np.where(diagonal, squares[0], product[0]),
                np.where(diagonal, squares[1], product[1]),
            )
            h = _add_opt(h, ia.mul(_col(second), outer))
        return _Jet(v, g, h)

    # -- compilation -------------------------------------------------------------------

    def _liveness(self) -> list[list[int]]:
        """Registers that are no longer needed after each step."""
        last: dict[int, int] = {}
        for step, (_, args, _, _) in enumerate(self._program):
            for a in args:
                last[a] = step
        keep = {o.index for o in self._outputs if isinstance(o, _Reg)}
        free: list[list[int]] = [[] for _ in self._program]
        for reg, step in last.items():
            if reg not in keep and reg >= self.dim:
                free[step].append(reg)
        return free

    def _emit(self, kind: str, operands: Sequence[_Operand], param=None) -> _Operand:
        if all(isinstance(o, _Const) for o in operands):
            values = [(np.float64(o.value[0]), np.float64(o.value[1])) for o in operands]
            with np.errstate(all="ignore"):
                lo, hi = ia.sanitize(self._interval(kind, values, param))
            return _Const((float(lo), float(hi)))
        args = []
        for o in operands:
            if isinstance(o, _Const):
                index = self._n_regs
                self._n_regs += 1
                self._constants[index] = o.value
                self._deps[index] = ()
                args.append(index)
            else:
                args.append(o.index)
        out = self._n_regs
        self._n_regs += 1
        self._program.append((kind, tuple(args), out, param))
        self._deps[out] = tuple(sorted(set().union(*(self._deps[a] for a in args))))
        return _Reg(out)

    def _visit(self, expr: sp.Expr) -> _Operand:
        cached = self._memo.get(expr)
        if cached is None:
            cached = self._compile(expr)
            self._memo[expr] = cached
        return cached

    def _compile(self, expr: sp.Expr) -> _Operand:
        if isinstance(expr, sp.Symbol):
            if expr not in self._index:
                raise ComputationError(f"symbol {expr} has no range in this computation")
            return _Reg(self._index[expr])
        if isinstance(expr, sp.Rational):
            return _Const(ia.const(Fraction(int(expr.p), int(expr.q))))
        if isinstance(expr, sp.Float):
            exact = sp.Rational(expr)  # the exact binary value of the Float
            return _Const(ia.const(Fraction(int(exact.p), int(exact.q))))
        if expr is sp.pi:
            return _Const((ia.PI_LO, ia.PI_HI))
        if expr is sp.E:
            return self._emit("exp", [_Const(_ONE)])
        if isinstance(expr, sp.Add):
            return self._sum(expr.args)
        if isinstance(expr, sp.Mul):
            return self._product(expr)
        if isinstance(expr, sp.Pow):
            return self._power(expr)
        kind = _UNARY_SYMPY.get(type(expr))
        if kind is not None:
            return self._emit(kind, [self._visit(expr.args[0])])
        raise ComputationError(
            f"no interval enclosure for {type(expr).__name__} in {sp.sstr(expr)[:80]}"
        )

    def _sum(self, terms: Sequence[sp.Expr]) -> _Operand:
        operands = [self._visit(t) for t in terms]
        operands.sort(key=lambda o: not isinstance(o, _Const))  # constants fold first
        total = operands[0]
        for o in operands[1:]:
            total = self._emit("add", [total, o])
        return total

    def _times_constant(self, operand: _Operand, c: tuple[float, float]) -> _Operand:
        if c == _ONE:
            return operand
        if c == (-1.0, -1.0):
            return self._emit("neg", [operand])
        if c[0] * c[1] >= 0.0 and isinstance(operand, _Reg):
            return self._emit("scale", [operand], c)
        return self._emit("mul", [operand, _Const(c)])

    def _product(self, expr: sp.Mul) -> _Operand:
        coeff, rest = expr.as_coeff_Mul()
        product: _Operand | None = None
        for f in sp.Mul.make_args(rest):
            operand = self._visit(f)
            if product is None:
                product = operand
            elif isinstance(operand, _Const):
                product = self._times_constant(product, operand.value)
            elif isinstance(product, _Const):
                product = self._times_constant(operand, product.value)
            else:
                product = self._emit("mul", [product, operand])
        return self._times_constant(product, self._visit(coeff).value)

    def _power(self, expr: sp.Pow) -> _Operand:
        base, exponent = expr.args
        if not isinstance(exponent, sp.Rational):
            raise ComputationError(f"non-constant exponent in {sp.sstr(expr)[:80]}")
        b = self._visit(base)
        p, q = int(exponent.p), int(exponent.q)
        if q == 2:
            b = self._emit("sqrt", [b])
        elif q != 1:
            raise ComputationError(f"no interval enclosure for the power {exponent}")
        k = abs(p)
        if k == 2:
            result = self._emit("sqr", [b])
        elif k > 1:
            result = self._emit("pow", [b], k)
        else:
            result = b
        return self._emit("recip", [result]) if p < 0 else result


def _unary(kind: str, a: ia.Interval, param, order: int):
    """Value, first and second derivative enclosures of a unary operation at ``a``."""
    if kind == "sin":
        v = ia.sin(a)
        return v, ia.cos(a), (ia.neg(v) if order >= 2 else None)
    if kind == "cos":
        v = ia.cos(a)
        return v, ia.neg(ia.sin(a)), (ia.neg(v) if order >= 2 else None)
    if kind == "exp":
        v = ia.exp(a)
        return v, v, v
    if kind == "sqr":
        return ia.sqr(a), ia.scale(a, (2.0, 2.0)), (np.full_like(a[0], 2.0),) * 2
    if kind == "pow":
        k = param
        lower = ia.pow_int(a, k - 1)
        first = ia.scale(lower, (float(k), float(k)))
        second = None
        if order >= 2:  # k >= 3: squares compile to "sqr"
            second = ia.scale(ia.pow_int(a, k - 2), (float(k * (k - 1)),) * 2)
        return ia.pow_int(a, k), first, second
    if kind == "recip":
        v = _recip(a)
        first = ia.neg(ia.sqr(v))
        second = ia.scale(ia.pow_int(v, 3), (2.0, 2.0)) if order >= 2 else None
        return v, first, second
    if kind == "sqrt":
        v = ia.sqrt(a)
        first = _recip(ia.scale(v, (2.0, 2.0)))
        second = ia.neg(ia.mul(first, _recip(ia.scale(a, (2.0, 2.0))))) if order >= 2 else None
        return v, first, second
    if kind == "tan":
        v = ia.tan(a)
        first = ia.add(_ONE, ia.sqr(v))
        second = ia.scale(ia.mul(v, first), (2.0, 2.0)) if order >= 2 else None
        return v, first, second
    # abs and sign: derivatives exist exactly where the argument keeps its sign.
    positive = a[0] > 0.0
    negative = a[1] < 0.0
    unknown = ~(positive | negative)
    if kind == "abs":
        slope = np.where(positive, 1.0, -1.0)
        first = (np.where(unknown, -np.inf, slope), np.where(unknown, np.inf, slope))
        v = ia.abs_(a)
    else:
        first = (np.where(unknown, -np.inf, 0.0), np.where(unknown, np.inf, 0.0))
        v = ia.sign(a)
    second = (np.where(unknown, -np.inf, 0.0), np.where(unknown, np.inf, 0.0))
    return v, first, second
