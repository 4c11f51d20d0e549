"""Disturbance models of a case: one class per model, one registry.

A case's ``[disturbance]`` table names a model by its ``kind``; the class
registered under that kind is the only place that knows the model.  Every
stage asks the instance instead of testing the kind:

=============  ===========================================================
stage          what the model provides
=============  ===========================================================
case           :meth:`Disturbance.from_table` (read and validate the
               table), :meth:`~Disturbance.to_json`
bounds         :meth:`~Disturbance.bound`: the certified ``l_d = sup ||d||``
               over the envelope, with the assumptions it rests on
theorems       :attr:`~Disturbance.repetitive` and
               :meth:`~Disturbance.repetition` (the same function of t on
               every trial), :meth:`~Disturbance.known_part` and
               :meth:`~Disturbance.compensation` (whether a law that
               compensates a known model d_m cancels it exactly)
simulate       :meth:`~Disturbance.time_signals`, :meth:`~Disturbance.torque`
               (CasADi), :meth:`~Disturbance.draws`,
               :meth:`~Disturbance.sup_on` (sampled, for a stand-in constant)
report         :meth:`~Disturbance.rows` as plain data
=============  ===========================================================

A new model is one subclass with :func:`register`; nothing else changes.
The subclasses' methods keep the signatures, types and documentation of
:class:`Disturbance`'s, which are not repeated on each override.

Layering: this module imports the closed forms of
:mod:`verify.bounds.disturbance` (which know nothing of cases), the
interval type :class:`~verify.bounds.result.Bound` and CasADi (a library);
:mod:`verify.case` imports it to read the table.  It imports nothing from
``verify.case``, ``verify.check``, ``verify.simulate`` or
``verify.report``: those call its methods, with what they need passed in
(velocity ranges, the simulator's smoothing of ``sgn``).

The models of the papers
------------------------
``none``
    d = 0.
``friction`` (Bouakrif et al. (1), (30)-(34))
    On the torque side, opposing the motion: ``d = c1 sgn(qdot) + c2
    qdot``; with ``l`` and ``K`` the revised model (33)-(34) ``d_r = d +
    (T_r - d) exp(-(qdot/l)^2)`` with ``T_r = sat_K(tau)`` componentwise
    (``tau`` the applied torque).  In the simulation ``sgn`` appears in d_r
    multiplied by ``1 - exp(-(qdot/l)^2)``, which vanishes at qdot = 0, so
    d_r is continuous and ``sgn`` is kept exact; the plain model (30) is
    discontinuous and its per-joint ``sgn`` is replaced by the simulator's
    per-joint ramp (each joint's friction opposes that joint's own velocity,
    so the smoothing is per component, not Tayebi's Remark 7 on the vector).
``tayebi`` (Tayebi (1), Sec. 4)
    ``d_k(t) = r_k a sin(t)`` on every joint, added to the torque, with
    ``r_k`` uniform in [0, 1], one draw per trial from the case's ``seed``
    and ``a`` the case's ``amplitude``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, ClassVar, Protocol, TypeVar

import casadi as ca
import numpy as np

from verify.bounds.disturbance import coulomb_viscous, random_sine, revised_friction, scaled
from verify.bounds.result import Bound
from verify.bounds.value import Value
from verify.errors import InputError

__all__ = [
    "DISTURBANCES",
    "CaseFileReader",
    "Disturbance",
    "Friction",
    "NoDisturbance",
    "RandomSine",
    "read_disturbance",
    "register",
]

COMMON_KEYS = frozenset({"kind", "description"})
"""Keys of the ``[disturbance]`` table every model accepts."""

_EXP_FLOOR = 700.0

Sign = Callable[[ca.SX, str], ca.SX]
"""The simulator's stand-in for a per-joint ``sgn(x)``: ``sign(x, what it is used for)``."""


class CaseFileReader(Protocol):
    """What a disturbance model reads its table with: the case file's reader (numbers checked,
    errors naming the case file)."""

    def fail(self, field_name: str, reason: str) -> InputError:
        """The InputError naming the case file, ``field_name`` and ``reason``."""
        ...

    def number(self, value: Any, field_name: str, *, positive: bool = False) -> float:
        """A finite number of sane magnitude (positive if asked)."""
        ...

    def vector(self, value: Any, field_name: str, n: int) -> np.ndarray:
        """A list of ``n`` such numbers."""
        ...


@dataclass(frozen=True, kw_only=True)
class Disturbance(ABC):
    """A disturbance model of a case (see the module docstring for the stages).

    Subclasses set :attr:`kind`, :attr:`keys` and :attr:`repetitive`, and
    implement :meth:`from_table`, :meth:`bound`, :meth:`torque` and
    :meth:`rows`; the other methods have the defaults of a disturbance that
    depends on time only, is unknown to the laws and has no random draw.

    Attributes
    ----------
    description : str
        Free text of the case file.
    """

    kind: ClassVar[str]
    """The ``kind`` a case file names the model by."""
    keys: ClassVar[frozenset[str]] = frozenset()
    """The table's keys the model reads, besides ``kind`` and ``description``."""
    repetitive: ClassVar[bool]
    """Whether d is the same function of t on every trial (iteration-invariant)."""

    description: str = ""

    @classmethod
    @abstractmethod
    def from_table(
        cls, table: Mapping[str, Any], reader: CaseFileReader, n: int, description: str
    ) -> Disturbance:
        """The model of a ``[disturbance]`` table whose keys are among :attr:`keys`.

        Raises
        ------
        InputError
            Through ``reader.fail``, naming ``disturbance.<key>``.
        """

    @abstractmethod
    def bound(
        self, *, n: int, T: float, velocity: Sequence[tuple[float, float]], source: str
    ) -> tuple[Bound, list[str]]:
        """The certified ``l_d = sup ||d||`` and the assumptions it rests on.

        Parameters
        ----------
        n : int
            Number of joints.
        T : float
            Horizon of a trial.
        velocity : sequence of (float, float)
            The envelope's velocity range per joint.
        source : str
            The case file, for errors.
        """

    def repetition(self, l_d: float) -> tuple[bool, str]:
        """Whether d is repetitive, and why (``l_d`` the upper end of its certified bound)."""
        if self.repetitive:
            return True, f"the {self.kind} disturbance is the same function of t on every trial"
        return False, f"the {self.kind} disturbance changes from trial to trial"

    def known_part(self, qd: ca.SX, sign: Sign) -> ca.SX:
        """The part d_m of the disturbance a law that knows the model compensates (none)."""
        return ca.SX.zeros(qd.numel())

    def compensation(self) -> tuple[bool, str]:
        """Whether d equals :meth:`known_part` (Sadegh et al.'s d_u = 0), and why."""
        return False, (
            f"d_u != 0: the {self.kind} disturbance is unknown to the law, which compensates "
            "only a known d_m"
        )

    def time_signals(self, t: ca.SX) -> dict[str, ca.SX]:
        """Functions of time alone that :meth:`torque` reads, by name (tabulated once)."""
        return {}

    @abstractmethod
    def torque(
        self,
        *,
        qd: ca.SX,
        tau: ca.SX,
        draw: ca.SX,
        signals: Mapping[str, ca.SX],
        sign: Sign,
    ) -> ca.SX:
        """The torque the disturbance adds on the actuator side, as a CasADi expression.

        Parameters
        ----------
        qd : joint velocities
        tau : the applied torque
        draw : the trial's random level (:meth:`draws`)
        signals : the :meth:`time_signals`, as the simulator tabulates them
        sign : the simulator's per-joint stand-in for ``sgn``
        """

    def draws(self, trials: int) -> np.ndarray:
        """The random level of each trial (none: zeros)."""
        return np.zeros(trials)

    def sup_on(self, n: int, times: np.ndarray) -> float | None:
        """sup over trials and ``times`` of ||d_k(t)||, sampled; None when d depends on the
        motion (then no such number exists without a trajectory of the closed loop)."""
        return None

    def parameters(self) -> dict[str, Any]:
        """The model's parameters by key (the fields besides ``description``)."""
        values = asdict(self)
        values.pop("description")
        return values

    def to_json(self) -> dict[str, Any]:
        """``kind``, the parameters and ``description`` as JSON types."""
        values = {"kind": self.kind}
        for key, value in self.parameters().items():
            values[key] = list(value) if isinstance(value, tuple) else value
        values["description"] = self.description
        return values

    def rows(self) -> list[tuple[str, str | float | tuple[float, ...]]]:
        """The report's rows: (label, text or number or numbers), kind first."""
        rows: list[tuple[str, str | float | tuple[float, ...]]] = [("kind", self.kind)]
        rows += self.parameter_rows()
        if self.description:
            rows.append(("description", self.description))
        return rows

    @abstractmethod
    def parameter_rows(self) -> list[tuple[str, str | float | tuple[float, ...]]]:
        """The rows of the parameters (between ``kind`` and ``description``)."""


DISTURBANCES: dict[str, type[Disturbance]] = {}
"""The disturbance models by kind, in the order registered."""

D = TypeVar("D", bound=type[Disturbance])


def register(cls: D) -> D:
    """Register a disturbance model under its ``kind`` (a class decorator).

    Raises
    ------
    ValueError
        When the kind is taken or a key clashes with ``kind``/``description``
        (a programming error, not an input one).
    """
    if cls.kind in DISTURBANCES and DISTURBANCES[cls.kind] is not cls:
        raise ValueError(f"disturbance kind {cls.kind!r} is already registered")
    if cls.keys & COMMON_KEYS:
        raise ValueError(f"keys {sorted(cls.keys & COMMON_KEYS)} are common to every model")
    DISTURBANCES[cls.kind] = cls
    return cls


def read_disturbance(table: Mapping[str, Any], reader: CaseFileReader, n: int) -> Disturbance:
    """The model of a ``[disturbance]`` table.

    Raises
    ------
    InputError
        For an unknown kind, a key the kind does not use, or a bad value.
    """
    kind = table.get("kind", "none")
    if not isinstance(kind, str) or kind not in DISTURBANCES:
        names = list(DISTURBANCES)
        expected = ", ".join(names[:-1]) + f" or {names[-1]}" if len(names) > 1 else names[0]
        raise reader.fail("disturbance.kind", f"expected {expected}, got {kind!r}")
    cls = DISTURBANCES[kind]
    extra = sorted(set(table) - COMMON_KEYS - cls.keys)
    if extra:
        if any(extra[0] in other.keys for other in DISTURBANCES.values()):
            raise reader.fail(f"disturbance.{extra[0]}", f"not used by kind = {kind!r}")
        allowed = ", ".join(sorted(COMMON_KEYS | cls.keys))
        raise reader.fail(f"disturbance.{extra[0]}", f"unknown key (allowed: {allowed})")
    return cls.from_table(table, reader, n, str(table.get("description", "")))


@register
@dataclass(frozen=True, kw_only=True)
class NoDisturbance(Disturbance):
    """d = 0."""

    kind: ClassVar[str] = "none"
    repetitive: ClassVar[bool] = True

    @classmethod
    def from_table(cls, table, reader, n, description):
        return cls(description=description)

    def bound(self, *, n, T, velocity, source):
        return Bound("l_d", Value(0.0, 0.0, 0.0), {}, "no disturbance"), []

    def repetition(self, l_d):
        return True, "no disturbance: d = 0 is repetitive and bounded"

    def compensation(self):
        return True, "d_u = 0: the case has no disturbance"

    def torque(self, *, qd, tau, draw, signals, sign):
        return ca.SX.zeros(qd.numel())

    def sup_on(self, n, times):
        return 0.0

    def parameter_rows(self):
        return []


@register
@dataclass(frozen=True, kw_only=True)
class Friction(Disturbance):
    """Coulomb and viscous friction (30)-(32), revised by (33)-(34) when ``l`` and ``K`` are given.

    Attributes
    ----------
    c1, c2 : tuple of float
        Coulomb level and viscous coefficient per joint, nonnegative.
    l, K : float or None
        Velocity width and torque saturation of the revised model, both or neither.
    """

    kind: ClassVar[str] = "friction"
    keys: ClassVar[frozenset[str]] = frozenset({"c1", "c2", "l", "K"})
    # d(qdot_k) follows the trial's own velocity, which differs from trial to trial
    repetitive: ClassVar[bool] = False

    c1: tuple[float, ...]
    c2: tuple[float, ...]
    l: float | None = None  # noqa: E741 - the paper's name
    K: float | None = None

    @classmethod
    def from_table(cls, table, reader, n, description):
        for key in ("c1", "c2"):
            if key not in table:
                raise reader.fail(f"disturbance.{key}", "missing (friction needs c1 and c2)")
        c1 = reader.vector(table["c1"], "disturbance.c1", n)
        c2 = reader.vector(table["c2"], "disturbance.c2", n)
        if np.any(c1 < 0) or np.any(c2 < 0):
            raise reader.fail("disturbance.c1", "friction coefficients must not be negative")
        width = reader.number(table["l"], "disturbance.l", positive=True) if "l" in table else None
        sat = reader.number(table["K"], "disturbance.K", positive=True) if "K" in table else None
        if (width is None) != (sat is None):
            raise reader.fail("disturbance.K", "the revised friction model needs both l and K")
        return cls(
            c1=tuple(float(x) for x in c1),
            c2=tuple(float(x) for x in c2),
            l=width,
            K=sat,
            description=description,
        )

    def bound(self, *, n, T, velocity, source):
        if self.K is not None:
            found = revised_friction(self.c1, self.c2, velocity, self.K, self.l, source=source)
            return found, [
                f"revised friction (33)-(34) with l = {self.l:g}, saturation K = {self.K:g}"
            ]
        return coulomb_viscous(self.c1, self.c2, velocity, source=source), []

    def repetition(self, l_d):
        return False, (
            "the friction d(qdot_k) = c1 sign(qdot_k) + c2 qdot_k depends on the trial's own "
            "velocity, so d is not the same function of t on every trial as A1 and the proof's "
            f"step (21) require (it is bounded: |d| <= l_d <= {l_d:.6g} on the envelope)"
        )

    def known_part(self, qd, sign):
        coulomb = sign(qd, "Coulomb friction compensation d_m")
        return ca.DM(self.c1) * coulomb + ca.DM(self.c2) * qd

    def compensation(self):
        if self.K is None:
            return True, (
                "d_u = 0: the friction c1 sgn(xdot_p) + c2 xdot_p is the known d_m of (3.7), "
                "which the law compensates exactly"
            )
        return False, (
            "d_u != 0: the revised friction (33)-(34) saturates at K and is not the d_m = "
            "c1 sgn(xdot_p) + c2 xdot_p the law (3.7) compensates"
        )

    def torque(self, *, qd, tau, draw, signals, sign):
        c1 = ca.SX(np.array(self.c1))
        c2 = ca.SX(np.array(self.c2))
        if self.l is None:
            return -(c1 * sign(qd, "friction (30)") + c2 * qd)
        coulomb = c1 * ca.sign(qd) + c2 * qd
        # sat_K(tau) = (|tau + K| - |tau - K|) / 2: fabs compiles to one instruction,
        # fmin/fmax to library calls (they must honour NaN), inside every RK4 stage.
        stiction = 0.5 * (ca.fabs(tau + self.K) - ca.fabs(tau - self.K))
        ratio = (qd / self.l) ** 2
        # exp(-min(ratio, 700)): beyond 700 the weight is below 1e-304, so its effect on
        # d_r is below 1e-301 N m, but libm's exp takes a slow path for underflowing
        # results, which would otherwise dominate the cost of every fast trial.
        weight = ca.exp(-0.5 * (ratio + _EXP_FLOOR - ca.fabs(ratio - _EXP_FLOOR)))
        return -(coulomb + (stiction - coulomb) * weight)

    def parameter_rows(self):
        rows = [("c1 (Coulomb)", self.c1), ("c2 (viscous)", self.c2)]
        if self.l is not None:
            rows += [("l", self.l), ("K", self.K)]
        return rows


@register
@dataclass(frozen=True, kw_only=True)
class RandomSine(Disturbance):
    """Tayebi's ``d_k(t) = r_k a sin t`` on every joint, ``r_k`` uniform in [0, 1] per trial.

    Attributes
    ----------
    amplitude : float
        ``a``.
    seed : int
        Seed of the generator of the draws ``r_k``.
    """

    kind: ClassVar[str] = "tayebi"
    keys: ClassVar[frozenset[str]] = frozenset({"amplitude", "seed"})
    repetitive: ClassVar[bool] = False

    amplitude: float = 1.0
    seed: int = 0

    @classmethod
    def from_table(cls, table, reader, n, description):
        amplitude = reader.number(table.get("amplitude", 1.0), "disturbance.amplitude")
        seed = table.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise reader.fail("disturbance.seed", "expected an integer")
        return cls(amplitude=amplitude, seed=seed, description=description)

    def bound(self, *, n, T, velocity, source):
        # ||d_k(t)|| = |a| r_k |sin t| sqrt(n): the norm scales by the amplitude's magnitude
        a = abs(self.amplitude)
        what = "the amplitude" if self.amplitude >= 0 else "the magnitude of the amplitude"
        found = scaled(random_sine(n, T, source=source), a, what)
        return found, [
            f"the disturbance {self.amplitude:g} rand(k) sin t has rand(k) in [0, 1] on every joint"
        ]

    def repetition(self, l_d):
        return False, (
            f"the {self.kind} disturbance changes from trial to trial (rand(k)), so it is not "
            "repetitive"
        )

    def compensation(self):
        return False, (
            f"d_u != 0: the {self.kind} disturbance (rand(k) sin t) is unknown to the law, which "
            "compensates only a known d_m"
        )

    def time_signals(self, t):
        return {"sin_t": ca.sin(t)}

    def torque(self, *, qd, tau, draw, signals, sign):
        return self.amplitude * draw * signals["sin_t"] * ca.SX.ones(qd.numel())

    def draws(self, trials):
        return np.random.default_rng(self.seed).random(trials)

    def sup_on(self, n, times):
        return abs(self.amplitude) * float(np.sqrt(n)) * float(np.max(np.abs(np.sin(times))))

    def parameter_rows(self):
        return [("amplitude", self.amplitude), ("seed", str(self.seed))]
