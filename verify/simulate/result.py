"""What a simulation run returns.

A run of many trials keeps, per trial, only its summary (sup-norm errors
and the Lyapunov-like value, in preallocated arrays of
:class:`TrialSequence`) and the recorded signals of the trials the figures
need, so its memory does not grow with the grid times the number of trials.
:meth:`SimulationResult.iter_json` writes the JSON piece by piece for the
same reason.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from verify.defaults import PRINTED
from verify.jsontext import number as json_number
from verify.jsontext import plain

if TYPE_CHECKING:
    from verify.simulate.envelope import EnvelopeExit

__all__ = [
    "SimulationDiverged",
    "SimulationResult",
    "TrialRecord",
    "TrialSequence",
]


@dataclass(frozen=True)
class SimulationDiverged:
    """Where a run stopped because its state became non-finite or left the stated bound.

    Attributes
    ----------
    trial : int
        Trial (or period) number, from 1.
    time : float
        Time within the trial, s: the first grid point with a bad state.
    reason : str
    """

    trial: int
    time: float
    reason: str

    def to_json(self) -> dict[str, Any]:
        """Plain dict."""
        return {"trial": self.trial, "time": self.time, "reason": self.reason}


@dataclass
class TrialRecord:
    """One completed trial (or period).

    Attributes
    ----------
    k : int
        Trial number, from 1.
    error_sup, velocity_error_sup : numpy.ndarray
        ``sup_t |q_d,i - q_i|`` and ``sup_t |qdot_d,i - qdot_i|`` per joint, over the grid.
    lyapunov : float
        The theorem's Lyapunov-like value at the end of the trial.
    signals : dict of str to numpy.ndarray
        The recorded signals (shape (N + 1, width)) the plots use.
    """

    k: int
    error_sup: np.ndarray
    velocity_error_sup: np.ndarray
    lyapunov: float
    signals: dict[str, np.ndarray] = field(repr=False)


class TrialSequence(Sequence[TrialRecord]):
    """The completed trials, stored as arrays; items are built as :class:`TrialRecord`.

    Parameters
    ----------
    error_sup, velocity_error_sup : numpy.ndarray, shape (trials, joints)
    lyapunov : numpy.ndarray, shape (trials,)
    signals : mapping of int to dict
        Recorded signals of the trials that kept them, by trial number (from
        1); the others have empty ``signals``.
    """

    def __init__(
        self,
        error_sup: np.ndarray,
        velocity_error_sup: np.ndarray,
        lyapunov: np.ndarray,
        signals: Mapping[int, dict[str, np.ndarray]],
    ) -> None:
        self.error_sup = error_sup
        self.velocity_error_sup = velocity_error_sup
        self.lyapunov = lyapunov
        self.signals = dict(signals)

    def __len__(self) -> int:
        return len(self.lyapunov)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        i = range(len(self))[index]
        return TrialRecord(
            k=i + 1,
            error_sup=self.error_sup[i],
            velocity_error_sup=self.velocity_error_sup[i],
            lyapunov=float(self.lyapunov[i]),
            signals=self.signals.get(i + 1, {}),
        )

    def __eq__(self, other: object) -> bool:
        if isinstance(other, TrialSequence | list | tuple):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other, strict=True))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]


@dataclass
class SimulationResult:
    """Outcome of :func:`verify.simulate.simulate`.

    Attributes
    ----------
    case, scheme : str
        Case name and scheme (theorem id).
    title : str
        The case's title.
    equations : str
        Which equations of which paper were simulated.
    lyapunov_unit : str
        Unit of the Lyapunov-like values.
    joints : list of str
        Joint names, for plot labels.
    times : numpy.ndarray
        The grid of one trial, s.
    requested : int
        Number of trials asked for.
    trials : TrialSequence
        The completed trials (a sequence of :class:`TrialRecord`; signals
        are kept for the first and the last trial, and for all when they
        fit in :data:`verify.simulate.setup.SIGNAL_BUDGET`).
    verdict : str
        The verdict on the Lyapunov-like sequence: "non-increasing", "rises"
        or "not resolved" (:func:`verify.simulate.simulate`).
    resolution : float
        ``r = max_k e_k / max_k |V_k|``, e_k the measured error estimate of V_k.
    verdict_reason : str
        Why the verdict is what it is, in words.
    max_increase : float
        Largest rise ``V_{k+1} - V_k`` (0 when the sequence never rose).
    increases : list of dict
        The rises: ``{"k": k + 1, "rise", "tolerance", "significant"}``,
        every significant one and the insignificant ones up to
        :data:`verify.simulate.verdict.MAX_LISTED` entries in all.
    envelope : dict
        The joint and velocity boxes every trial was checked against (those the
        case's constants are certified over) and the check's statement of them.
    envelope_exit : EnvelopeExit or None
        The first grid point of a trial outside them.
    integrator : dict
        Method, step, eps, the CVODES and half-step deviations and the
        per-trial tolerances of the verdict (see :func:`verify.simulate.simulate`).
    seconds : float
        Wall-clock time of the whole run (checks included).
    diverged : SimulationDiverged or None
    settings : dict
        Scheme settings and model constants the run used.
    timings : dict of str to float
        Seconds spent on building, compiling, the fast path and the checks.
    """

    case: str
    scheme: str
    title: str
    equations: str
    lyapunov_unit: str
    joints: list[str]
    times: np.ndarray
    requested: int
    trials: TrialSequence
    verdict: str
    resolution: float
    verdict_reason: str
    max_increase: float
    increases: list[dict[str, Any]]
    envelope: dict[str, Any]
    envelope_exit: EnvelopeExit | None
    integrator: dict[str, Any]
    seconds: float
    diverged: SimulationDiverged | None
    settings: dict[str, Any]
    timings: dict[str, float]

    def _repr_html_(self) -> str:
        """The run and its trials as a table (the first and last ten of a longer run)."""
        from verify.tables import html_table, number

        shown = list(range(len(self.trials)))
        if len(shown) > 20:
            shown = shown[:10] + shown[-10:]
        rows = []
        for index in shown:
            t = self.trials[index]
            rows.append(
                (
                    t.k,
                    ", ".join(number(e) for e in t.error_sup),
                    ", ".join(number(e) for e in t.velocity_error_sup),
                    number(t.lyapunov),
                )
            )
        caption = (
            f"{self.case} / {self.scheme} ({self.equations}): {len(self.trials)} of "
            f"{self.requested} trials, Lyapunov-like sequence {self.verdict} "
            f"(resolution {number(self.resolution)}, largest rise {number(self.max_increase)}): "
            f"{self.verdict_reason}"
        )
        header = ("k", "sup |e| per joint", "sup |edot| per joint", f"V_k [{self.lyapunov_unit}]")
        left = len(self.trials) - len(shown)
        note = f"{left} trials between not shown" if left else None
        return html_table(header, rows, caption=caption, note=note)

    @property
    def finished(self) -> bool:
        """True when every requested trial ran without diverging."""
        return self.diverged is None and len(self.trials) == self.requested

    @property
    def lyapunov(self) -> np.ndarray:
        """The Lyapunov-like sequence, one value per completed trial."""
        return np.asarray(self.trials.lyapunov, dtype=float)

    def error_sup(self) -> np.ndarray:
        """Sup-norm position errors, shape (trials, joints)."""
        return np.asarray(self.trials.error_sup).reshape(len(self.trials), -1)

    def iter_iterations(self) -> Iterator[dict[str, Any]]:
        """The ``iterations`` entries of :meth:`to_json`, one trial at a time."""
        for t in self.trials:
            yield {
                "k": t.k,
                "error_sup": [json_number(v) for v in t.error_sup],
                "velocity_error_sup": [json_number(v) for v in t.velocity_error_sup],
                "lyapunov": json_number(t.lyapunov),
            }

    def _json_parts(self) -> dict[str, Any]:
        return {
            "case": self.case,
            "scheme": self.scheme,
            # which reading of Tayebi's sgn ran and what it confirms (None: no sign terms)
            "sign_law": self.settings.get("sign_law"),
            # the reading of record of the quantities the law took from the check
            "reading": self.settings.get("reading", PRINTED),
            "iterations": None,
            "lyapunov": self.verdict,
            "resolution": json_number(self.resolution),
            "lyapunov_reason": self.verdict_reason,
            "max_increase": json_number(self.max_increase),
            "envelope": plain(self.envelope)
            | {"exit": None if self.envelope_exit is None else self.envelope_exit.to_json()},
            "integrator": plain(self.integrator),
            "seconds": json_number(self.seconds),
        }

    def to_json(self) -> dict[str, Any]:
        """The result as plain JSON types, with exactly the documented keys."""
        return self._json_parts() | {"iterations": list(self.iter_iterations())}

    def iter_json(self, indent: int = 2) -> Iterator[str]:
        """``json.dumps(self.to_json(), indent=indent)`` in pieces, without building it whole."""
        pad = " " * indent
        yield "{"
        for n, (key, value) in enumerate(self._json_parts().items()):
            yield ("," if n else "") + f"\n{pad}{json.dumps(key)}: "
            if key != "iterations":
                yield json.dumps(value, indent=indent).replace("\n", "\n" + pad)
                continue
            first = True
            for item in self.iter_iterations():
                text = json.dumps(item, indent=indent).replace("\n", "\n" + 2 * pad)
                yield ("[" if first else ",") + f"\n{2 * pad}{text}"
                first = False
            yield "[]" if first else f"\n{pad}]"
        yield "\n}"
