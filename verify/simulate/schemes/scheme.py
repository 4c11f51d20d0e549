"""What a scheme is, the registry of schemes, and how a theorem's scheme is made.

:class:`Scheme` is the common part of every control law: the law itself in
CasADi SX (:meth:`Scheme.law`, used inside the integrated ODE), how the
learning input stored on the grid changes from one trial (or period) to the
next (:meth:`Scheme.next_input`, numpy) and the Lyapunov-like quantity of its
theorem at the end of a trial (:meth:`Scheme.lyapunov`).  Integrals in those
quantities are integrated with the motion (the ``quad`` states), so the fast
path and CVODES integrate them alike.

Trials are numbered k = 1, 2, ... here.  Tayebi counts from k = 0, so the
paper's W_k is trial k + 1.

The registry: a scheme's module registers its class with :func:`register`
(a class decorator, under the class's ``id``); a theorem names the scheme it
runs by that id (:attr:`verify.theorems.Theorem.scheme`), and
:func:`make_scheme` builds it for a run.  The package imports every module it
holds (:mod:`verify.simulate.schemes`), so a new law is one module that
registers its class, and nothing else.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping
from typing import Literal, TypeVar

import casadi as ca
import numpy as np
from scipy.integrate import simpson

from verify.case import Case
from verify.errors import ArgumentError
from verify.simulate.loop import Context, Law
from verify.simulate.plant import Plant
from verify.theorems import Theorem, get_theorem

__all__ = [
    "FINE",
    "SCHEME_CLASSES",
    "Policy",
    "Scheme",
    "grid_quadrature",
    "make_scheme",
    "periodic",
    "quadratic",
    "register",
    "required_constants",
    "scheme_ids",
]

Policy = Literal["resetting", "alignment", "continuous"]

FINE = 10
"""Sampling of time-only suprema and bounds: this many points per grid interval."""


def grid_quadrature(values: np.ndarray, times: np.ndarray) -> tuple[float, float]:
    """``int values dt`` over the grid by Simpson's rule, and an estimate of its error.

    The estimate is the difference from Simpson's rule on every other grid
    point (the last one kept when the count of intervals is odd): for a
    smooth integrand about 15 times the error of the fine rule, and it grows
    where the integrand is not resolved by the grid.
    """
    fine = float(simpson(values, x=times))
    every_other = np.r_[0 : len(times) : 2]
    if every_other[-1] != len(times) - 1:
        every_other = np.append(every_other, len(times) - 1)
    coarse = float(simpson(values[every_other], x=times[every_other]))
    return fine, abs(fine - coarse)


def quadratic(x: ca.SX, matrix: np.ndarray) -> ca.SX:
    """The quadratic form ``x^T matrix x``."""
    return ca.dot(x, ca.DM(matrix) @ x)


class Scheme(abc.ABC):
    """Common part of the schemes.

    Parameters
    ----------
    case : Case
    plant : Plant
    times : numpy.ndarray
        The grid of one trial.
    constants : mapping of str to float
        Model constants the Lyapunov-like quantity needs
        (:func:`required_constants`).
    theorem : Theorem, optional
        The theorem whose law this runs: its id names the run in messages
        (default the scheme's own), and a theorem that declares
        ``alignment`` (Tayebi's Theorem 4) has each trial start where the
        previous one ended.

    The class attribute ``id`` is the scheme's name, the ``scheme`` a
    theorem declares (:attr:`verify.theorems.Theorem.scheme`).
    """

    id = ""
    equations = ""
    lyapunov_unit = "J"
    needs: tuple[str, ...] = ()
    n_input = 0
    n_extra = 0
    n_quad = 0
    hold = False
    restart: int | None = None
    policy: Policy = "resetting"
    plot_signals: tuple[str, ...] = ()

    def __init__(
        self,
        case: Case,
        plant: Plant,
        times: np.ndarray,
        constants: Mapping[str, float],
        theorem: Theorem | None = None,
    ) -> None:
        if theorem is not None:
            self.id = theorem.id
            # a law run period after period already starts each period where the last ended
            if theorem.alignment is not None and self.policy != "continuous":
                self.policy = "alignment"
                self.equations = f"{self.equations}; alignment condition of {theorem.alignment}"
        self.case = case
        self.plant = plant
        self.times = times
        self.n = plant.n
        missing = [name for name in self.needs if name not in constants]
        if missing:
            raise ArgumentError(
                "constants", f"{self.id} needs the model constants {', '.join(missing)}"
            )
        self.constants = {name: float(constants[name]) for name in self.needs}

    @classmethod
    def create(
        cls,
        case: Case,
        plant: Plant,
        times: np.ndarray,
        constants: Mapping[str, float],
        theorem: Theorem,
        dead_zone: float | None = None,
    ) -> Scheme:
        """The scheme for a run (:func:`make_scheme`); ``dead_zone`` is for a law that has one."""
        return cls(case, plant, times, constants, theorem)

    @classmethod
    def required(cls, case: Case) -> tuple[str, ...]:
        """The constants a run takes (:func:`required_constants`): by default ``needs``."""
        return cls.needs

    def gain(self, name: str, size: int | None = None) -> np.ndarray:
        """A gain of the case as a square matrix (n x n unless ``size``)."""
        return self.case.gain(name, size or self.n, theorem=self.id)

    def scalar(self, name: str) -> float:
        """A scalar gain of the case."""
        return self.case.scalar(name, theorem=self.id)

    @abc.abstractmethod
    def law(self, ctx: Context) -> Law:
        """The control law and internal dynamics in SX."""

    def initial_input(self) -> np.ndarray:
        """The learning input of the first trial, shape (N + 1, n_input): no estimate yet."""
        return np.zeros((len(self.times), self.n_input))

    def initial_extra(self) -> np.ndarray:
        """Initial value of the scheme's extra states."""
        return np.zeros(self.n_extra)

    def next_input(self, U: np.ndarray, Y: Mapping[str, np.ndarray]) -> np.ndarray:
        """The learning input of the next trial from this trial's input and outputs."""
        return U

    def lyapunov(self, Y: Mapping[str, np.ndarray], U_next: np.ndarray) -> float:
        """The Lyapunov-like value at the end of the trial (the ``lyap`` output at t = T)."""
        return float(Y["lyap"][-1, 0])

    def lyapunov_error(self, Y: Mapping[str, np.ndarray]) -> float:
        """An estimate of the error of :meth:`lyapunov` that the integrators share.

        0 for a value integrated with the motion: its error is the
        integrator's, which the half-step run and CVODES measure.  A value
        computed from the grid (a quadrature of recorded outputs) has the
        same quadrature error in every run on that grid, so its scheme
        estimates it here, and it joins the error estimate e_k.
        """
        return 0.0

    def settings(self) -> dict[str, float | str | list]:
        """Values the run depends on beyond the case (for the report)."""
        return {"equations": self.equations}

    def fine_times(self) -> np.ndarray:
        """The grid of one trial ``FINE`` times finer (time-only suprema and bounds)."""
        return np.linspace(self.times[0], self.times[-1], FINE * (len(self.times) - 1) + 1)

    def sup_norm(self, order: int) -> float:
        """sup over [0, T] of the Euclidean norm of the ``order``-th derivative of q_d.

        Sampled on a grid ``FINE`` times finer than the simulation's.
        """
        values = self.plant.desired_on(self.fine_times())[order]
        return float(np.max(np.linalg.norm(values, axis=1)))


SCHEME_CLASSES: dict[str, type[Scheme]] = {}
"""The implemented schemes by id, in the order registered: the ``scheme`` a theorem declares
selects one."""

S = TypeVar("S", bound=type[Scheme])


def register(cls: S) -> S:
    """Register a scheme under its ``id`` (a class decorator).

    Raises
    ------
    ValueError
        When the id is empty or taken by another class (a programming error, not an
        input one).
    """
    if not cls.id:
        raise ValueError(f"{cls.__name__} has no scheme id")
    if SCHEME_CLASSES.get(cls.id, cls) is not cls:
        raise ValueError(f"scheme id {cls.id!r} is already registered")
    SCHEME_CLASSES[cls.id] = cls
    return cls


def scheme_ids() -> tuple[str, ...]:
    """Every registered scheme id, in the order of registration."""
    return tuple(SCHEME_CLASSES)


def _scheme_of(case: Case, theorem_id: str) -> tuple[Theorem, type[Scheme]]:
    """The theorem of the case (over ``case.base_law`` for a variant) and its scheme's class.

    Raises
    ------
    InputError
        For an id the registry does not know, or a variant without its base law.
    ArgumentError
        For a theorem that declares no scheme, or one not implemented here.
    """
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    cls = SCHEME_CLASSES.get(theorem.scheme) if theorem.scheme is not None else None
    if cls is None:
        declared = "declares none" if theorem.scheme is None else f"{theorem.scheme!r} is not one"
        raise ArgumentError(
            "scheme",
            f"{theorem_id} has no simulation scheme ({declared} of {', '.join(scheme_ids())})",
        )
    return theorem, cls


def required_constants(case: Case, theorem_id: str) -> tuple[str, ...]:
    """The constants a run of the theorem's scheme takes (:mod:`verify.simulate.constants`).

    The model constants its Lyapunov-like quantity needs and, for RCL and
    HRCL, the theorem constants that set the law as Theorem 5.1 or 6.1 does
    (optional: without them the scheme runs outside its theorem and says so).

    Raises
    ------
    InputError, ArgumentError
        As :func:`make_scheme`.
    """
    return _scheme_of(case, theorem_id)[1].required(case)


def make_scheme(
    case: Case,
    theorem_id: str,
    plant: Plant,
    times: np.ndarray,
    constants: Mapping[str, float],
    dead_zone: float | None = None,
) -> Scheme:
    """The scheme object that runs a theorem of the case.

    Parameters
    ----------
    case, plant, times, constants
        See :class:`Scheme`.
    theorem_id : str
        A registered theorem id; the scheme its theorem declares runs, with
        alignment where the theorem declares it (``ailc-4`` runs
        ``case.base_law``'s law so).
    dead_zone : float, optional
        RCL only: the width eps of Remark 2's dead zone (default 0: none, the
        law of Theorem 5.1).

    Raises
    ------
    InputError
        For an id the registry does not know, or a variant without its base law.
    ArgumentError
        (parameter ``scheme``) for a theorem without a simulation scheme.
    """
    theorem, cls = _scheme_of(case, theorem_id)
    return cls.create(case, plant, times, constants, theorem, dead_zone)


def periodic(case: Case, tolerance: float = 1e-9) -> bool:
    """Whether q_d and its first two derivatives agree at 0 and T (alignment, (5.1))."""
    T = case.trajectory.T
    for order in range(3):
        start, end = case.trajectory.evaluate(np.array([0.0, T]), order)
        if not np.allclose(start, end, rtol=0.0, atol=tolerance * max(1.0, math.fabs(T))):
            return False
    return True
