"""M(q) positive definite for every q, from the bodies of a serial chain (decided exactly).

The articulated-body recursion is the reverse LDL^T factorisation of M: its
pivots are ``D_i = s_i^T I^A_i s_i + a_i``, where the articulated inertia
``I^A_i`` is body i's spatial inertia ``I_i`` plus what its child passes on,
``X^T (I^A - U U^T / D) X``, positive semidefinite when ``I^A`` is
(Cauchy-Schwarz).  So for physical bodies (mass >= 0, inertia about the centre
of mass >= 0, i.e. ``I_i >= 0``) ``I^A_i >= I_i`` and ``D_i >= s_i^T I_i s_i +
a_i``: the inertia of body i about its own joint axis (its mass, for a
prismatic joint) plus the armature.  Each is decided positive exactly, so every
pivot is positive and M is positive definite at every q, whatever the joint
ranges.  This is the structural half of Tayebi's P1; the conditions still use
beta1's certified number (:mod:`verify.bounds.inertia`).

Every decision is exact: the chain's numbers are exact sympy values (a float
that reaches here is taken as the exact binary number it is, never rounded to a
nearby simple fraction), and a sign sympy cannot decide leaves the property
undecided, never "holds".
"""

from __future__ import annotations

from itertools import combinations

import sympy as sp

from verify.model.chain import Body, ChainModel

__all__ = ["positive_by_structure"]


def _exact(value: object) -> sp.Expr:
    """``value`` with every float replaced by the rational it is exactly."""
    expr = sp.sympify(value)
    return sp.simplify(expr.xreplace({f: sp.Rational(f) for f in expr.atoms(sp.Float)}))


def _physical(body: Body) -> bool:
    """Mass >= 0 and inertia about the centre of mass positive semidefinite, decided exactly."""
    m = _exact(body.mass)
    h = sp.Matrix([_exact(v) for v in body.first_moment])
    inertia = sp.Matrix(body.inertia).applyfunc(_exact)
    if m.is_nonnegative is not True:
        return False
    if m == 0:
        if any(e != 0 for e in h):
            return False
        central = inertia
    else:
        central = inertia - ((h.T * h)[0, 0] * sp.eye(3) - h * h.T) / m
    # a symmetric matrix is positive semidefinite iff all its principal minors are >= 0
    minors = [
        central.extract(list(rows), list(rows)).det()
        for k in (1, 2, 3)
        for rows in combinations(range(3), k)
    ]
    return all(_exact(v).is_nonnegative is True for v in minors)


def positive_by_structure(chain: ChainModel) -> tuple[bool | None, str]:
    """Whether every articulated-body pivot of ``chain`` is proved positive, and why.

    Returns
    -------
    holds : True or None
        True when proved; None when not decided (interval parameters, a body
        not proved physical, an axial inertia plus armature not proved positive).
    detail : str
    """
    for joint in chain.joints:
        body = joint.body
        values = [body.mass, *body.first_moment, *body.inertia, joint.armature]
        if any(sp.sympify(v).free_symbols for v in values):
            return None, f"not decided: body of {joint.name} has interval parameters"
        if not _physical(body):
            return None, f"not decided: body of {joint.name} is not proved physical"
        axis = sp.Matrix(joint.axis)
        own = (
            sp.sympify(body.mass)
            if joint.kind == "prismatic"
            else (axis.T * sp.Matrix(body.inertia) * axis)[0, 0]
        )
        armature = _exact(joint.armature)
        if armature.is_nonnegative is not True or _exact(own + armature).is_positive is not True:
            return None, (
                f"not decided: the inertia of {joint.name}'s body about its axis plus its "
                "armature is not proved positive"
            )
    return True, (
        "holds by construction: every body is physical (mass >= 0, inertia about the "
        "centre of mass >= 0) and each joint's own body has positive inertia about its "
        "axis plus armature, so every articulated-body pivot D_i >= s_i^T I_i s_i + a_i > 0 "
        f"({chain.n} joints)"
    )
