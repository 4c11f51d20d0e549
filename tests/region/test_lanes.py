"""verify.region.lanes: the checker's own arithmetic along an axis, bit for bit."""

from __future__ import annotations

import sympy as sp

from verify.check import base_values
from verify.region.decide import PointChecker
from verify.region.lanes import AxisLanes, IntervalRow
from verify.region.ties import GainLaw
from verify.theorems import get_theorem
from verify.theorems import symbolic as sy


def _at(node, k):
    if isinstance(node, IntervalRow):
        return node.at(k)
    return node[k] if isinstance(node, list) else node


def _agree(lanes, exprs):
    """Each expression along the lanes is the checker's Value at each point (its ends bit for
    bit, their types, its exact number); how many came out as an interval at every point."""
    intervals = 0
    for expr in exprs:
        node = lanes.guarded(expr)
        intervals += isinstance(node, IntervalRow)
        for k, env in enumerate(lanes.envs()):
            want = sy.guarded(lambda env=env, expr=expr: sy.evaluate(expr, env))
            got = _at(node, k)
            assert (got.lo, got.hi, got.known) == (want.lo, want.hi, want.known), (expr, k)
            assert sy.exact_key(got)[1:3] == sy.exact_key(want)[1:3]
    return intervals


def test_every_side_is_the_checkers_value_at_every_point(tayebi):
    case, constants = tayebi
    theorem = get_theorem("ailc-3")
    ev = PointChecker(GainLaw(case, theorem, "K_P", "K_D"), base_values(constants, case))
    lanes = AxisLanes(ev, [(sp.Integer(1), sp.Rational(k, 4)) for k in range(-2, 12)])
    for c in theorem.all_conditions:
        lanes.derive(set(theorem.needs(c.id)))
        _agree(lanes, (c.lhs, c.rhs))


def test_mixed_exact_and_interval_arithmetic_is_the_checkers(puma, doilc_constants):
    # psi is an interval (a constant), sigma moves: the interval branch runs on all points at
    # once, the exact one point by point, the division by sigma - 2 undefined at sigma = 2
    theorem = get_theorem("doilc")
    ev = PointChecker(GainLaw(puma, theorem, "sigma", "K_v"), base_values(doilc_constants, puma))
    lanes = AxisLanes(ev, [(sp.Rational(k, 2), sp.Integer(27)) for k in range(-3, 9)])
    sigma, psi = sy.scalar("sigma"), sy.scalar("psi")
    exprs = [
        sigma * psi - sigma**2 / psi,
        -(sigma * psi) / (sigma - 2) ** 2,
        sp.Max(sigma, psi, 3 * sigma - psi) - sp.Min(psi / 2, sigma),
        sp.sqrt(psi) * sigma**3 + 1 / sp.sqrt(psi + sigma**2),
        sy.lambda_min(sy.matrix("K_v")) * psi - sigma,
    ]
    assert _agree(lanes, exprs) >= 3
