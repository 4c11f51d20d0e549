"""Certified bounds of the dynamics constants of a robot model.

For a :class:`~verify.model.RobotModel` and an :class:`Envelope` (boxes of
joint positions, velocities and parameters), :func:`compute_constants`
returns, for each of ``beta1``, ``beta2``, ``l_m``, ``g_m``, ``g_m_paper``,
``l_g`` and ``k_c``, a :class:`Bound` whose ``lower <= true value <=
upper`` is certified, floating-point rounding included.  The disturbance
bounds ``l_d`` take plain numbers: :func:`coulomb_viscous`,
:func:`revised_friction`, :func:`random_sine`.

Layers, bottom up:

``interval``
    vectorised interval arithmetic with outward rounding;
``value``
    :class:`~verify.bounds.value.Value`, the interval (exact where known)
    a :class:`Bound` holds and the theorem conditions compute with;
``compile``
    sympy expressions to interval tapes with forward-mode derivatives;
``spectral``
    verified eigenvalue bounds of small symmetric interval matrices;
``objective``
    box bounds of scalar and eigenvalue objectives (natural, mean-value,
    Taylor forms);
``branch``
    vectorised branch and bound to a relative gap or a budget of boxes;
``problem``
    a constant as one supremum over a box, solved with outward rounding;
``constants``, ``disturbance``
    the constants themselves;
``executor``
    where independent pieces run: serially, or on a Dask cluster.
"""

from verify.bounds import constants
from verify.bounds.branch import GRAPH_BUDGET
from verify.bounds.constants import *  # noqa: F403 - its __all__ is part of the package's
from verify.bounds.disturbance import coulomb_viscous, random_sine, revised_friction
from verify.bounds.envelope import DEFAULT_VELOCITY, Envelope
from verify.bounds.executor import DaskExecutor, Executor, SerialExecutor, open_executor
from verify.bounds.problem import (
    DEFAULT_BUDGET,
    Problem,
    ProgressCallback,
    max_eigenvalue,
    maximize_expression,
    min_eigenvalue,
    solve,
    unit_combination_norm,
)
from verify.bounds.result import Bound

__all__ = [
    "DEFAULT_BUDGET",
    "DEFAULT_VELOCITY",
    "GRAPH_BUDGET",
    "Bound",
    "DaskExecutor",
    "Envelope",
    "Executor",
    "Problem",
    "ProgressCallback",
    "SerialExecutor",
    "coulomb_viscous",
    "max_eigenvalue",
    "maximize_expression",
    "min_eigenvalue",
    "open_executor",
    "random_sine",
    "revised_friction",
    "solve",
    "unit_combination_norm",
]
__all__ += constants.__all__  # the constants' names, listed once, in their module
