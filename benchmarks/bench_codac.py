"""Benchmark against the tool a user would pick instead: Codac's inclusion functions.

Codac (IBEX's successor, ``pip install codac``; written against codac 2.x)
encloses an analytic expression over a box with its natural inclusion
function and its centred form (``EvalMode.DEFAULT`` intersects the two).
What it does not have is a solver for the constants, so the baseline here
is the branch and bound a user would write on top: best-first (a heap on
the upper bound), bisection of the widest variable, the lower end raised by
the certified enclosure at each box's midpoint (each piece's own first),
stopping at the relative gap ``(U - L) / U <= tol`` of the constant (after
its square root) or at a box cap or a CPU-time cap.  Boxes are counted as
verify counts them: one per enclosure of a box (the midpoint enclosures are
counted apart, as verify's sample points are).

The same run measures verify's :func:`~verify.bounds.compute_constants`
(cold: first call in the process; warm: the second) and prints the ratio.

Constants and how they reach Codac
----------------------------------
``l_g = sqrt(sup_q |G(q)|^2)``
    ``G`` as a Codac expression: for ``puma560-6`` by walking the
    instructions of verify's CasADi SX graph (``instruction_id``,
    ``instruction_input``, ``instruction_output``, ``instruction_constant``)
    into sympy and expanding (Codac 2.1 evaluates an expression as a tree,
    each shared node once per use, so the graph translated node for node
    costs far more per box: printed); for the closed-form ``puma560-3`` from
    its sympy expressions.  The model's decimal data enter as interval
    constants enclosing the exact rationals (as verify's tapes take them), so
    both tools bound the same number.
``g_m = sup_q ||dG/dq||_2``
    The spectral norm is not an analytic expression of the entries (Codac
    has no eigenvalue or singular value operation), so it is written as
    ``sup_{q, u} |J(q) u|^2 / |u|^2`` over ``u`` on the faces ``u_k = 1`` of
    the cube (the ratio is even and scale-free in ``u``, and ``|u|^2 >= 1``
    there, so no division by an interval containing 0): one sub-problem per
    nonzero column of ``J``, all in one heap.  That adds ``m - 1`` search
    dimensions for ``m`` nonzero columns, where verify bounds
    ``lambda_max(J^T J)`` of the interval matrix directly (a spectral
    enclosure).  ``J = dG/dq`` is the sympy derivative of the expanded ``G``.

``beta1 = inf_q lambda_min(M)``, ``beta2 = sup_q lambda_max(M)``
    (``--equal-time``) as the inf and sup of ``u^T M u / |u|^2`` over ``q``
    and ``u`` on the faces ``u_k = 1`` (:class:`GraphProblem`): 5 joints and
    5 face coordinates, 6 pieces.  M is translated node for node from the
    CasADi graph (1,262 instructions; translating the six-joint M into sympy
    and expanding it had not finished after 10 minutes), with ``q1 = 0`` and one ``2 pi`` period
    per wide wrist joint, as verify searches it.

``l_m`` and ``k_c`` are expressible the same way, ``(x^T A(u) x)^2 / (|u|^2
|x|^4)`` with ``A(u) = sum_j u_j dM/dq_j`` (14 dimensions, 30 pieces) and
``|C(q, v) x|^2 / (|v|^2 |x|^2)`` (15 dimensions, 36 pieces), but not
built: Codac 2.1 keeps each function's expression as a tree, and one entry
of ``dM/dq u`` (3,166 instructions) as an ``AnalyticFunction`` adds about
55 MB to the process, one of ``C`` (8,556) about 48 MB, so a piece of
``l_m`` (21 entries) would take about 1 GB and its 30 pieces about 35 GB;
building them was stopped unfinished at 4.4 GB (measured on puma560-6).

``--equal-time`` measures verify's four constants of ``puma560-6`` first,
cold, at the URDF default budget (``GRAPH_BUDGET``) and tolerance, then gives
Codac each constant's CPU seconds as its cap (checked before each
enclosure, the first one of each piece included: a piece not yet enclosed
leaves Codac's upper end infinite), and prints the ratio of the gaps.
For URDF models Codac's ``l_g`` and ``g_m`` boxes also hold one ``2 pi`` period of each
revolute joint (the chain reads its angles through sine and cosine), as
verify's do.

Run from the repository root::

    pip install codac        # a benchmark-only dependency; without it the script says so
    python benchmarks/bench_codac.py [--quick] [--max-boxes N] [--max-boxes-6 N]
    python benchmarks/bench_codac.py --equal-time

Codac runs in a child process of its own: importing it sets the process's
floating-point rounding mode to upward (see :class:`Prepared`), which must
not touch verify's computations.
"""

from __future__ import annotations

import argparse
import heapq
import importlib.metadata
import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from fractions import Fraction

import casadi as ca
import numpy as np
import sympy as sp

from verify.bounds import cached, compute_constants
from verify.bounds import interval as ia
from verify.bounds.branch import GRAPH_BUDGET
from verify.bounds.envelope import Envelope
from verify.bounds.graph_problems import one_period
from verify.model import load_model

TOL = 1e-3


def _enclosure(value: sp.Rational) -> tuple[float, float]:
    lo, hi = ia.const(Fraction(int(value.p), int(value.q)))
    return float(lo), float(hi)


# -- expressions --------------------------------------------------------------------------


def translate(function: ca.Function, x, data: list, unary: dict, const) -> list:
    """The outputs of an SX function of ``(x, data)`` in another algebra, column-major.

    ``x`` and ``data`` are indexable by element (the target's variables and
    constants), ``unary`` maps ``"sin"``, ``"cos"``, ``"sqr"``, ``"sqrt"`` to the
    target's functions, ``const`` makes a target constant of CasADi's own
    (small integers and halves: the model's data are inputs).  The target's
    ``+ - * /`` are used as they are.  Structural zeros of sparse outputs are None.
    """
    names = {ca.OP_SIN: "sin", ca.OP_COS: "cos", ca.OP_SQ: "sqr", ca.OP_SQRT: "sqrt"}
    binary = {
        ca.OP_ADD: lambda a, b: a + b,
        ca.OP_SUB: lambda a, b: a - b,
        ca.OP_MUL: lambda a, b: a * b,
        ca.OP_DIV: lambda a, b: a / b,
    }
    work: dict[int, object] = {}
    outputs = [[None] * function.nnz_out(k) for k in range(function.n_out())]
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        out = function.instruction_output(k)
        where = function.instruction_input(k)
        if op == ca.OP_INPUT:
            index, offset = where[:2]
            work[out[0]] = x[offset] if index == 0 else data[offset]
        elif op == ca.OP_OUTPUT:
            outputs[out[0]][out[1]] = work[where[0]]
        elif op == ca.OP_CONST:
            work[out[0]] = const(function.instruction_constant(k))
        elif op == ca.OP_ASSIGN:
            work[out[0]] = work[where[0]]
        elif op == ca.OP_NEG:
            work[out[0]] = -work[where[0]]
        elif op == ca.OP_TWICE:
            work[out[0]] = const(2.0) * work[where[0]]
        elif op in names:
            work[out[0]] = unary[names[op]](work[where[0]])
        elif op in binary:
            work[out[0]] = binary[op](work[where[0]], work[where[1]])
        else:
            raise NotImplementedError(f"CasADi operation {op} has no translation here")
    flat = []
    for k in range(function.n_out()):
        sparsity = function.sparsity_out(k)
        full = [None] * sparsity.numel()
        for position, value in zip(sparsity.find(), outputs[k], strict=True):
            full[position] = value
        flat.extend(full)
    return flat


def sympy_to_codac(codac, expr: sp.Expr, env: dict, numbers: dict):
    """A Codac expression of a sympy expression (sums, products, integer powers, sin, cos).

    ``numbers`` maps each rational of ``expr`` to its enclosure ``(lo, hi)``.
    """
    if expr.is_Symbol:
        return env[expr]
    if expr.is_zero:
        return None  # a structural zero, left out of the sums
    if expr.is_Rational:
        return codac.Interval(*numbers[expr])
    args = [sympy_to_codac(codac, a, env, numbers) for a in expr.args]
    if expr.is_Add or expr.is_Mul:
        total = args[0]
        for a in args[1:]:
            total = total + a if expr.is_Add else total * a
        return total
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        return codac.pow(args[0], int(expr.exp))
    if isinstance(expr, sp.sin):
        return codac.sin(args[0])
    if isinstance(expr, sp.cos):
        return codac.cos(args[0])
    raise NotImplementedError(f"no Codac translation of {expr.func.__name__} here")


class Prepared:
    """What the Codac expressions are built from, computed before Codac is imported.

    Importing codac switches the process's floating-point rounding to upward
    (measured: NumPy's 1/3 turns from ...555p-2 into ...556p-2), under which
    verify's exact reading of ``puma560.urdf`` refuses link 3, whose tabulated
    inertia meets the triangle inequality with no room; so the model, its
    expressions and every enclosure of a rational are made first, and Codac
    runs in a process of its own (:func:`child`).

    A URDF model's ``G`` is translated from the CasADi graph into sympy (the
    data as exact rationals) and expanded, and ``dG/dq`` is its sympy
    derivative: Codac 2.1's expressions are trees, evaluated once per *use*
    of a shared node (an expression nested d deep costs ~2^d; measured below
    in :func:`child` on the graph translated directly), so the graph's
    sharing would cost Codac more than the expanded sums.
    """

    def __init__(self, model) -> None:
        envelope = Envelope.from_model(model)
        box = [envelope.joints[j.name] for j in model.joints]
        self.n = model.n
        self.graph = None
        if model.dynamics is not None:
            graph = model.dynamics
            self.graph = ca.Function("G", [graph.q, graph.data], [graph.G])
            self.data = [_enclosure(v) for v in graph.data_values]
            q = sp.symbols(f"q1:{model.n + 1}", real=True)
            unary = {"sin": sp.sin, "cos": sp.cos, "sqr": lambda a: a**2, "sqrt": sp.sqrt}
            G = translate(self.graph, q, list(graph.data_values), unary, sp.Rational)
            Gs = sp.Matrix([sp.expand(g) for g in G])
            self.translated = (
                f"CasADi SX graph ({self.graph.n_instructions()} instructions) as expanded sympy"
            )
            symbols = q
        else:
            Gs = sp.Matrix(model.G)
            symbols = model.q
            self.translated = "sympy closed form"
        self.used = [i for i, q in enumerate(symbols) if Gs.has(q)]
        self.q = [symbols[i] for i in self.used]
        self.G = list(Gs)
        self.J = [[sp.expand(g.diff(q)) for q in self.q] for g in Gs]
        exprs = self.G + [e for row in self.J for e in row]
        rationals = set().union(*(e.atoms(sp.Rational) for e in exprs))
        self.numbers = {r: _enclosure(r) for r in rationals}
        if model.dynamics is not None:
            # a chain reads revolute angles through sin and cos: one period suffices, as in verify
            lo, hi = np.array([b[0] for b in box]), np.array([b[1] for b in box])
            periodic = np.array([j.kind == "revolute" for j in model.joints])
            box = list(zip(lo.tolist(), one_period(lo, hi, periodic).tolist(), strict=True))
        self.box = [box[i] for i in self.used]


class Problem:
    """Codac functions of a model's l_g and g_m, over the joints they depend on."""

    def __init__(self, codac, prepared: Prepared) -> None:
        self.codac = codac
        m = len(prepared.used)
        x = codac.VectorVar(m)
        env = {q: x[k] for k, q in enumerate(prepared.q)}
        numbers = prepared.numbers
        self.G = [sympy_to_codac(codac, g, env, numbers) for g in prepared.G]
        self.J = [[sympy_to_codac(codac, e, env, numbers) for e in row] for row in prepared.J]
        self.box = prepared.box
        self.x = x
        self.dims = m

    def l_g(self):
        codac = self.codac
        entries = [g for g in self.G if g is not None]
        total = codac.sqr(entries[0])
        for g in entries[1:]:
            total = total + codac.sqr(g)
        return [(codac.AnalyticFunction([self.x], total), self.box, None)]

    def g_m(self):
        """One function of (q, w) per face u_k = 1 of the cube; u is w with 1 at k."""
        codac = self.codac
        m = self.dims
        faces = []
        for k in range(m):
            w = codac.VectorVar(m - 1) if m > 1 else None
            u = [w[j if j < k else j - 1] if j != k else None for j in range(m)]
            square = None
            for row in self.J:
                # structural zeros of the CasADi Jacobian are None: left out of the sums
                terms = [
                    row[j] if j == k else row[j] * u[j] for j in range(m) if row[j] is not None
                ]
                if not terms:
                    continue
                value = terms[0]
                for t in terms[1:]:
                    value = value + t
                square = codac.sqr(value) if square is None else square + codac.sqr(value)
            norm = None
            for j in range(m):
                if j != k:
                    norm = codac.sqr(u[j]) if norm is None else norm + codac.sqr(u[j])
            ratio = square if norm is None else square / (1.0 + norm)
            args = [self.x] if w is None else [self.x, w]
            box = self.box + [(-1.0, 1.0)] * (m - 1)
            faces.append(
                (codac.AnalyticFunction(args, ratio), box, None if w is None else (m, m - 1))
            )
        return faces


class GraphPrepared:
    """The CasADi function of a URDF model's M and its box, before Codac is imported.

    M reaches Codac node for node (:func:`translate`; sympy cannot expand
    the six-joint ``M``: its expansion had not finished one entry after 10
    minutes).  ``q1 = 0`` is substituted, as verify does (moving the first
    joint moves every body rigidly: ``M`` does not depend on it), and each
    revolute joint wider than ``2 pi`` is cut to one period (verify's
    ``one_period``), so both tools search the same box of ``q2 .. qn``.
    """

    def __init__(self, model) -> None:
        graph = model.dynamics
        n = model.n
        envelope = Envelope.from_model(model)
        lo = np.array([envelope.joints[j.name][0] for j in model.joints])
        hi = np.array([envelope.joints[j.name][1] for j in model.joints])
        revolute = np.array([j.kind == "revolute" for j in model.joints])
        hi = one_period(lo, hi, revolute)
        self.n = n
        self.box = [(float(a), float(b)) for a, b in zip(lo[1:], hi[1:], strict=True)]
        self.data = [_enclosure(v) for v in graph.data_values]
        self.M = ca.Function("M", [graph.q, graph.data], [graph.M])


class GraphProblem:
    """Codac functions of beta1 and beta2 as quotients over the faces of the unit cube.

    The extreme eigenvalues of M are the inf and sup of ``u^T M u / |u|^2``,
    even and scale-free in ``u``, so ``u`` ranges over the faces ``u_k = 1``
    of the cube ``[-1, 1]^n`` (where ``|u| >= 1``: no division by an interval
    containing 0), one piece per face, all in one heap.
    """

    def __init__(self, codac, prepared: GraphPrepared) -> None:
        self.codac = codac
        self.n = prepared.n
        self.prepared = prepared
        self.data = [codac.Interval(*d) for d in prepared.data]
        self.unary = {"sin": codac.sin, "cos": codac.cos, "sqr": codac.sqr, "sqrt": codac.sqrt}

    def _matrix(self, X) -> list[list]:
        """M in Codac at ``q = (0, X)``, as rows; None: a structural zero."""
        codac = self.codac
        x = [codac.Interval(0.0)] + [X[k] for k in range(self.n - 1)]
        flat = translate(self.prepared.M, x, self.data, self.unary, codac.Interval)
        n = self.n
        return [[flat[i + n * j] for j in range(n)] for i in range(n)]

    def _face(self, m: int, k: int):
        """A vector on the face ``w_k = 1`` of ``[-1, 1]^m``: free part, entries (None: 1), norm."""
        codac = self.codac
        free = codac.VectorVar(m - 1)
        entries = [None if j == k else free[j if j < k else j - 1] for j in range(m)]
        norm = None
        for e in entries:
            if e is not None:
                norm = codac.sqr(e) if norm is None else norm + codac.sqr(e)
        return free, entries, 1.0 + norm

    def _product(self, factors: list):
        """The product of the non-None factors (None: 1)."""
        total = None
        for f in factors:
            if f is not None:
                total = f if total is None else total * f
        return total

    def _sum(self, terms: list):
        total = None
        for t in terms:
            if t is not None:
                total = t if total is None else total + t
        return total

    def _quadratic(self, A: list[list], w: list):
        """``w^T A w`` of a symmetric A (its upper triangle)."""
        terms = []
        for i in range(self.n):
            for j in range(i, self.n):
                if A[i][j] is not None:
                    term = self._product([A[i][j], w[i], w[j]])
                    terms.append(term if i == j else 2.0 * term)
        return self._sum(terms)

    def _piece(self, X, expr, frees: list) -> tuple:
        args = [X, *frees]
        sizes = (self.n - 1, *(f.size() for f in frees))
        box = list(self.prepared.box) + [(-1.0, 1.0)] * sum(sizes[1:])
        return (self.codac.AnalyticFunction(args, expr), box, sizes)

    def beta(self, sign: float) -> list:
        """``sign * u^T M u / |u|^2`` per face of u (sign -1: beta1 as the sup of -f)."""
        X = self.codac.VectorVar(self.n - 1)
        M = self._matrix(X)
        pieces = []
        for k in range(self.n):
            free, u, norm = self._face(self.n, k)
            pieces.append(self._piece(X, sign * (self._quadratic(M, u) / norm), [free]))
        return pieces


# -- best-first branch and bound -----------------------------------------------------------


def best_first(
    codac, pieces, tol: float, max_boxes: int, seconds: float | None = None, transform="sqrt"
) -> dict:
    """The sup over the union of the pieces' boxes, transformed; the gap is the transformed one.

    ``transform`` is ``"sqrt"`` (the pieces bound a square), ``"none"``, or
    ``"neg"`` (the pieces bound ``-f``: the result is the inf of ``f``).
    ``seconds`` caps the CPU seconds of this process, checked before every
    enclosure (the first enclosures of the pieces included: a piece left
    unenclosed leaves the upper end infinite); ``pieces_done`` says how many
    pieces were enclosed.
    """
    mode = codac.EvalMode.DEFAULT  # natural and centred forms, intersected
    start = time.process_time()

    def out_of_time():
        return seconds is not None and time.process_time() - start >= seconds

    def enclose(f, box, split):
        # split: None (one vector argument), or the sizes of the function's arguments
        parts, at = [], 0
        for size in (len(box),) if split is None else split:
            parts.append(box[at : at + size])
            at += size
        value = f.eval(mode, *(codac.IntervalVector([list(b) for b in p]) for p in parts))
        return value.lb(), value.ub()

    heap, lower, boxes, points, order, done = [], -math.inf, 0, 0, 0, 0
    for index, (f, box, split) in enumerate(pieces):
        if out_of_time():
            break
        _, hi = enclose(f, box, split)
        lo_point, _ = enclose(f, [(0.5 * (a + b),) * 2 for a, b in box], split)
        boxes += 1
        points += 1
        done += 1
        lower = max(lower, lo_point)
        heapq.heappush(heap, (-hi, order, index, box))
        order += 1
    while heap and done == len(pieces):
        upper = max(-heap[0][0], lower)
        if upper <= lower or _gap(lower, upper, transform) <= tol or boxes >= max_boxes:
            break
        if out_of_time():
            break
        _, _, index, box = heapq.heappop(heap)
        f, _, split = pieces[index]
        widths = [b - a for a, b in box]
        d = int(np.argmax(widths))
        mid = 0.5 * (box[d][0] + box[d][1])
        for half in ((box[d][0], mid), (mid, box[d][1])):
            child = [*box[:d], half, *box[d + 1 :]]
            _, hi = enclose(f, child, split)
            centre = [0.5 * (a + b) for a, b in child]
            lo_point, _ = enclose(f, [(c, c) for c in centre], split)
            boxes += 1
            points += 1
            lower = max(lower, lo_point)
            if hi > lower:
                heapq.heappush(heap, (-hi, order, index, child))
                order += 1
    upper = max(-heap[0][0], lower) if heap else lower
    if done < len(pieces):
        upper = math.inf  # a piece never enclosed: no upper bound yet
    low, high = _transformed(lower, upper, transform)
    return {
        "lower": low,
        "upper": high,
        "boxes": boxes,
        "points": points,
        "pieces": len(pieces),
        "pieces_done": done,
        "cpu": time.process_time() - start,
    }


def _transformed(lower: float, upper: float, transform: str) -> tuple[float, float]:
    """The constant's interval from that of the pieces' sup (``lower`` may be -inf)."""
    if transform == "sqrt":
        return math.sqrt(max(lower, 0.0)), math.sqrt(upper)
    if transform == "neg":
        return -upper, -lower
    return lower, upper


def _gap(lower: float, upper: float, transform: str = "sqrt") -> float:
    low, high = _transformed(lower, upper, transform)
    if not math.isfinite(high - low):
        return math.inf
    if high == low:
        return 0.0
    return (high - low) / abs(high) if high else math.inf


def child(name: str, max_boxes: int) -> None:
    """Codac's side for one model, in this (child) process: one JSON line per constant."""
    model = load_model(name)
    start = time.perf_counter()
    prepared = Prepared(model)
    import codac  # after every verify computation of this process (see Prepared)

    problem = Problem(codac, prepared)
    build = time.perf_counter() - start
    graph_ms = None
    if prepared.graph is not None:
        # the graph translated node for node, to show what its sharing costs in Codac
        x = codac.VectorVar(prepared.n)
        data = [codac.Interval(*d) for d in prepared.data]
        unary = {"sin": codac.sin, "cos": codac.cos, "sqr": codac.sqr, "sqrt": codac.sqrt}
        G = translate(prepared.graph, x, data, unary, codac.Interval)
        total = codac.sqr(G[0])
        for g in G[1:]:
            total = total + codac.sqr(g)
        full = Envelope.from_model(model)
        box = codac.IntervalVector([list(full.joints[j.name]) for j in model.joints])
        function = codac.AnalyticFunction([x], total)
        mark = time.perf_counter()
        function.eval(codac.EvalMode.NATURAL, box)
        graph_ms = 1e3 * (time.perf_counter() - mark)
    for constant in ("l_g", "g_m"):
        pieces = getattr(problem, constant)()
        start = time.perf_counter()
        found = best_first(codac, pieces, TOL, max_boxes)
        found["seconds"] = time.perf_counter() - start
        found.update(constant=constant, build=build, dims=problem.dims)
        found["translated"] = prepared.translated
        found["graph_ms"] = graph_ms
        print(json.dumps(found), flush=True)


EQUAL_TIME = ("beta1", "beta2", "g_m", "l_g")
TRANSFORMS = {"beta1": "neg", "beta2": "none"}  # the others are square roots of a sup


def child_equal_time(name: str, seconds: dict[str, float]) -> None:
    """Codac's side of :func:`equal_time`: each constant for its CPU seconds, a JSON line each."""
    model = load_model(name)
    start = time.perf_counter()
    prepared, graph = Prepared(model), GraphPrepared(model)
    import codac  # after every verify computation of this process (see Prepared)

    problem, forms = Problem(codac, prepared), GraphProblem(codac, graph)
    build = time.perf_counter() - start
    makers = {
        "beta1": lambda: forms.beta(-1.0),
        "beta2": lambda: forms.beta(1.0),
        "g_m": problem.g_m,
        "l_g": problem.l_g,
    }
    for constant, cap in seconds.items():
        pieces = makers[constant]()
        found = best_first(
            codac, pieces, TOL, sys.maxsize, seconds=cap, transform=TRANSFORMS.get(constant, "sqrt")
        )
        dims = len(pieces[0][1])
        found.update(constant=constant, build=build, dims=dims, cap=cap)
        print(json.dumps(found), flush=True)


def equal_time(name: str) -> None:
    """verify's six constants of ``name`` at the default budget, then Codac for the same CPU time.

    verify runs first, in this process, cold (cache off, each constant's tapes
    compiled at its first use), at the URDF default budget and tolerance;
    Codac then gets each constant's CPU seconds as its cap, in a child process.
    """
    model = load_model(name)
    envelope = Envelope.from_model(model)
    ours = {}
    for constant in EQUAL_TIME:
        start, cpu = time.perf_counter(), time.process_time()
        bound = compute_constants(model, envelope, [constant], budget=GRAPH_BUDGET)[constant]
        ours[constant] = (bound, time.perf_counter() - start, time.process_time() - cpu)
    seconds = {c: ours[c][2] for c in EQUAL_TIME}
    command = [sys.executable, __file__, "--child-equal", name, "--seconds", json.dumps(seconds)]
    out = subprocess.run(command, capture_output=True, text=True, check=True).stdout
    print(
        f"\n{name}: verify at the default budget ({GRAPH_BUDGET} boxes), Codac for verify's CPU s"
    )
    print(
        f"{'const':6s} {'tool':7s} {'certified interval':>28s} {'gap':>9s} {'boxes':>8s}"
        f" {'cpu s':>7s}  note"
    )
    for line in out.splitlines():
        found = json.loads(line)
        constant = found["constant"]
        bound, wall, cpu = ours[constant]
        theirs = _relative(found["lower"], found["upper"])
        mine = _relative(bound.lower, bound.upper)
        interval = f"[{found['lower']:.6g}, {found['upper']:.6g}]"
        print(
            f"{constant:6s} {'Codac':7s} {interval:>28s} {theirs:9.3g} {found['boxes']:8d}"
            f" {found['cpu']:7.1f}  {found['pieces_done']} of {found['pieces']} pieces enclosed,"
            f" {found['dims']} dimensions, {found['points']} midpoints"
        )
        interval = f"[{bound.lower:.6g}, {bound.upper:.6g}]"
        print(
            f"{'':6s} {'verify':7s} {interval:>28s} {mine:9.3g} {bound.boxes:8d} {cpu:7.1f}"
            f"  wall {wall:.1f} s, stopped by {bound.stopped_by}"
        )
        consistent = max(found["lower"], bound.lower) <= min(found["upper"], bound.upper)
        ratio = theirs / mine if mine > 0 else math.inf
        print(
            f"{'':6s} ratio of gaps Codac / verify at equal CPU time: {ratio:.3g};"
            f" brackets overlap: {'yes' if consistent else 'NO (one is wrong)'}"
        )


def _relative(lower: float, upper: float) -> float:
    if not math.isfinite(upper - lower):
        return math.inf
    return (upper - lower) / abs(upper) if upper else math.inf


def measure(name: str, max_boxes: int) -> list[tuple]:
    """Codac in a child process, then verify's constants here (cold, then warm)."""
    command = [sys.executable, __file__, "--child", name, "--max-boxes", str(max_boxes)]
    out = subprocess.run(command, capture_output=True, text=True, check=True).stdout
    model = load_model(name)
    rows = []
    for line in out.splitlines():
        found = json.loads(line)
        runs = []
        for _ in range(2):  # cold, then warm (tapes compiled, caches filled in this process)
            start = time.perf_counter()
            constant = found["constant"]
            bound = compute_constants(model, None, [constant], tol=TOL)[constant]
            runs.append((time.perf_counter() - start, bound))
        rows.append((name, found, runs))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="puma560-3 only")
    parser.add_argument(
        "--max-boxes", type=int, default=400_000, help="Codac's box cap on puma560-3"
    )
    parser.add_argument(
        "--max-boxes-6",
        type=int,
        default=1_000,
        help="Codac's box cap on puma560-6 (an enclosure takes 15-70 ms there)",
    )
    parser.add_argument(
        "--equal-time",
        action="store_true",
        help="puma560-6's beta1, beta2, g_m, l_g: Codac for verify's CPU seconds",
    )
    parser.add_argument("--child", metavar="MODEL", help=argparse.SUPPRESS)
    parser.add_argument("--child-equal", metavar="MODEL", help=argparse.SUPPRESS)
    parser.add_argument("--seconds", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child, args.max_boxes)
        return
    if args.child_equal:
        child_equal_time(args.child_equal, json.loads(args.seconds))
        return
    if importlib.util.find_spec("codac") is None:
        print("bench_codac: Codac is not installed; pip install codac (codac 2.x) to run it")
        return
    cached.disable()  # verify's figures are computations, never cache entries
    mode = "EvalMode.DEFAULT (natural and centred forms intersected)"
    print(f"Codac {importlib.metadata.version('codac')}: best-first branch and bound on {mode}")
    print("(Codac runs in a child process: importing it sets the rounding mode to upward)")
    if args.equal_time:
        print(
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load {os.getloadavg()[0]:.1f}"
        )
        equal_time("puma560-6")
        print(f"load at the end {os.getloadavg()[0]:.1f}")
        return
    models = ("puma560-3",) if args.quick else ("puma560-3", "puma560-6")
    caps = {"puma560-3": args.max_boxes, "puma560-6": args.max_boxes_6}
    rows = [row for name in models for row in measure(name, caps[name])]
    print(
        f"\n{'model':10s} {'const':5s} {'tool':7s} {'lower':>12s} {'upper':>12s} {'gap':>9s}"
        f" {'boxes':>8s} {'seconds':>9s}  note"
    )
    for name, found, runs in rows:
        constant = found["constant"]
        gap = (found["upper"] - found["lower"]) / found["upper"]
        reached = "tolerance" if gap <= TOL else f"BOX CAP ({caps[name]})"
        print(
            f"{name:10s} {constant:5s} {'Codac':7s} {found['lower']:12.6f} {found['upper']:12.6f}"
            f" {gap:9.2e} {found['boxes']:8d} {found['seconds']:9.3f}  {reached};"
            f" {found['dims']} joints, from the {found['translated']} (built in"
            f" {found['build']:.2f} s), {found['points']} midpoints"
        )
        if found["graph_ms"] is not None and constant == "l_g":
            print(
                f"{'':10s} {'':5s} (the graph translated node for node instead: one natural"
                f" enclosure of |G|^2 takes {found['graph_ms']:.1f} ms in Codac)"
            )
        for label, (wall, b) in zip(("cold", "warm"), runs, strict=True):
            method = "coarse one-box bracket" if b.method.startswith("coarse") else "B&B"
            print(
                f"{'':10s} {'':5s} {'verify':7s} {b.lower:12.6f} {b.upper:12.6f} {b.gap:9.2e}"
                f" {b.boxes:8d} {wall:9.3f}  {label}, {method}, stopped by {b.stopped_by}"
            )
        warm, bound = runs[1]
        consistent = max(found["lower"], bound.lower) <= min(found["upper"], bound.upper)
        print(f"{'':10s} {'':5s} brackets overlap: {'yes' if consistent else 'NO (one is wrong)'}")
        both = gap <= TOL and bound.stopped_by == "tolerance"
        verdict = "" if both else " (NOT comparable: a tool stopped short of the tolerance)"
        print(
            f"{'':10s} {'':5s} ratio Codac / verify warm: {found['seconds'] / warm:.2f}x{verdict}"
        )


if __name__ == "__main__":
    main()
