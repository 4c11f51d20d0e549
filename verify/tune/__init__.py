"""Stage 6: gains the checker certifies, found by convex programs.

:func:`tune` states the conditions of one theorem as a convex program over
the gains the theorem lets an engineer choose, solves it, writes a new case
file with only its ``[gains]`` table replaced, and re-checks that file: the
re-check, not the program, has the final word.  The parts:

:mod:`~verify.tune.translate`, :mod:`~verify.tune.programs`
    the theorem's expressions as cvxpy expressions, and the program they make;
:mod:`~verify.tune.solve`
    solving it (the searched scalar, the checker as oracle, the rounding);
:mod:`~verify.tune.optimise`
    the objectives and searches (the method, in its docstring): :func:`optimise`,
    asked with a :class:`TuningOptions`;
:mod:`~verify.tune.result`, :mod:`~verify.tune.casefile`
    what is returned, and the tuned case file: :func:`tune`, :func:`write_case`
(:func:`write_gains`: the tuned gains alone);
:mod:`~verify.tune.tomltext`
    the TOML text of a gains table.

This face only hands the public names on.
"""

from verify.tune.casefile import case_text, check_destination, tune, write_case, write_gains
from verify.tune.optimise import OBJECTIVES, TuningOptions, optimise, tuning_constants
from verify.tune.result import ConditionSummary, Solution, TuneResult

__all__ = [
    "OBJECTIVES",
    "ConditionSummary",
    "Solution",
    "TuneResult",
    "TuningOptions",
    "case_text",
    "check_destination",
    "optimise",
    "tune",
    "tuning_constants",
    "write_case",
    "write_gains",
]
