"""Plain constants shared by the bounds engine, the theorems and the command line.

They live in a module that imports nothing, so that building the command
line's parser (every command, ``verify models`` and ``--help`` included)
loads neither sympy nor casadi; :mod:`verify.bounds` and
:mod:`verify.theorems` hand them on under their own names.
"""

from __future__ import annotations

__all__ = ["DEFAULT_BUDGET", "GRAPH_BUDGET", "PRINTED", "READINGS"]

DEFAULT_BUDGET = 400_000
"""Boxes per constant.  The bundled cases reach ``tol = 1e-3`` with at most 194 246
boxes (sadegh-scara's beta1; see ``benchmarks/bench_bounds.py``), about 5 s on the
2-core reference machine.  Models with a CasADi graph (URDF arms) default to
:data:`GRAPH_BUDGET` instead (:func:`verify.bounds.constants.default_budget`)."""

GRAPH_BUDGET = 4_096
"""Default boxes per constant for a model with a CasADi dynamics graph (a URDF arm).

Chosen from measured throughput, so that ``verify bounds`` and ``verify check`` of a
bundled six- or seven-joint arm finish in minutes by default: on the six-joint PUMA
(load 4 on 2 cores) l_m bounds 124 boxes/s and k_c 57 boxes/s (their tapes carry the
derivatives of M), the other constants over 1,000 boxes/s; at this budget (a step may
overshoot it by up to 4,096 children) k_c stops after at most about 8,000 boxes, two
minutes, and every constant of the arm takes about four.  The six-dimensional
eigenvalue and norm problems of these arms do not reach ``tol`` at such budgets (l_m,
k_c, beta2 of the PUMA stay at relative gaps above 0.1), so their bounds say
``stopped_by = "budget"``; ``--budget`` raises it.  It counts boxes, never seconds, so
the bounds do not depend on the machine or its load."""

PRINTED = "printed"
"""The reading of record: the formula as the paper prints it."""

READINGS = (PRINTED, "derived")
"""The readings a theorem may declare: as printed, and as the toolkit re-derives it."""
