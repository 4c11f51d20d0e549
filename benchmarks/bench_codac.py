"""Benchmark against the tool a user would pick instead: Codac's inclusion functions.

Codac (IBEX's successor, ``pip install codac``; written against codac 2.x)
encloses an analytic expression over a box with its natural inclusion
function and its centred form (``EvalMode.DEFAULT`` intersects the two).
What it does not have is a solver for the constants, so the baseline here
is the branch and bound a user would write on top: best-first (a heap on
the upper bound), bisection of the widest variable, the lower end raised by
the certified enclosure at each box's midpoint, stopping at the relative
gap ``(U - L) / U <= tol`` of the constant (after its square root) or at a
box cap.  Boxes are counted as verify counts them: one per enclosure of a
box (the midpoint enclosures are counted apart, as verify's sample points are).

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

The other constants (beta1, beta2, l_m, k_c) need extreme eigenvalues or
norms of matrices of up to 6 x 6 that Codac can reach only through the same
unit-vector reformulation in up to 11 dimensions; they are not measured.
Only the joints an expression depends on are searched (for ``puma560-6`` the
expanded ``G`` keeps ``q1`` through ``sin^2 + cos^2`` terms: Codac searches it).

Run from the repository root::

    pip install codac        # a benchmark-only dependency; without it the script says so
    python benchmarks/bench_codac.py [--quick] [--max-boxes N] [--max-boxes-6 N]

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
import subprocess
import sys
import time
from fractions import Fraction

import casadi as ca
import numpy as np
import sympy as sp

from verify.bounds import cached, compute_constants
from verify.bounds import interval as ia
from verify.bounds.envelope import Envelope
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
            faces.append((codac.AnalyticFunction(args, ratio), box, None if w is None else m))
        return faces


# -- best-first branch and bound -----------------------------------------------------------


def best_first(codac, pieces, tol: float, max_boxes: int) -> dict:
    """``sqrt(sup)`` over the union of the pieces' boxes; the gap is that of the square root."""
    mode = codac.EvalMode.DEFAULT  # natural and centred forms, intersected

    def enclose(f, box, split):
        parts = [box] if split is None else [box[:split], box[split:]]
        value = f.eval(mode, *(codac.IntervalVector([list(b) for b in p]) for p in parts))
        return value.lb(), value.ub()

    heap, lower, boxes, points, order = [], 0.0, 0, 0, 0
    for index, (f, box, split) in enumerate(pieces):
        _, hi = enclose(f, box, split)
        boxes += 1
        heapq.heappush(heap, (-hi, order, index, box))
        order += 1
    while heap:
        upper = max(-heap[0][0], lower)
        if upper <= lower or _gap(lower, upper) <= tol or boxes >= max_boxes:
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
    return {"lower": math.sqrt(lower), "upper": math.sqrt(upper), "boxes": boxes, "points": points}


def _gap(lower: float, upper: float) -> float:
    root_lo, root_hi = math.sqrt(max(lower, 0.0)), math.sqrt(upper)
    return (root_hi - root_lo) / root_hi if root_hi > 0 else 0.0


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
    parser.add_argument("--child", metavar="MODEL", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child, args.max_boxes)
        return
    if importlib.util.find_spec("codac") is None:
        print("bench_codac: Codac is not installed; pip install codac (codac 2.x) to run it")
        return
    cached.disable()  # verify's figures are computations, never cache entries
    mode = "EvalMode.DEFAULT (natural and centred forms intersected)"
    print(f"Codac {importlib.metadata.version('codac')}: best-first branch and bound on {mode}")
    print("(Codac runs in a child process: importing it sets the rounding mode to upward)")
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
