"""Integrating one trial: the fast fixed-step path and the CVODES reference.

Both integrate the same ODE ``xdot = f(t, x, u(t), p, s(t))`` of a
:class:`~verify.simulate.loop.ClosedLoop` over one trial, from the grid's
first time to its last, with the learning input ``u`` given on the grid
(linear between grid points, or held) and return the state at every grid
point.

:class:`FastPath`
    A fixed number of equal steps per grid interval of one of two
    one-step methods, the steps accumulated with ``Function.mapaccum`` and
    compiled to C (:mod:`verify.simulate.compiled`); the time signals are
    tabulated once at the stage times.

    * Classical RK4 with m steps per interval, m the smallest power of two
      that keeps the step inside RK4's stability region where the loop is
      stiff (usually 1);
    * RODAS3 (:mod:`verify.simulate.rosenbrock`), L-stable, with
      :data:`STIFF_SUBSTEPS` steps per interval, for a loop so stiff that RK4
      would need more than :data:`RK4_LIMIT` steps per interval and those
      would cost more (or would exceed :data:`MAX_SUBSTEPS`).  Its library is
      built the first time a trial needs it, so loops that never do compile
      and run exactly what they did before it existed.

    The half-step run uses the same method with twice the steps; its
    difference from the main run measures that method's integration error.
    It runs on a FastPath of its own, in a thread beside the main run's
    (:func:`verify.simulate.run.simulate`): both call the same compiled
    library, whose calls release the GIL and keep no state between them.
    CasADi's own objects are not made to be shared between threads, so
    everything that builds or evaluates one (a stage table, the RODAS3
    library, a CVODES run) holds :data:`CASADI`, and the half-step run's
    tables are built by the main run before it hands a trial over
    (:meth:`FastPath.prepare`).
:class:`CvodesPath`
    CasADi's ``cvodes`` integrator (BDF, Newton) with absolute and relative
    tolerances 1e-10 by default, the input given interval by interval and
    the integration restarted where a held input jumps.  Its right-hand
    side and that function's Jacobian are compiled to C like the fast path
    (:func:`verify.simulate.compiled.compile_external`) and handed to CasADi
    as an external function: CVODES spends nearly all its time in them (a
    UR5 trial: 159,463 right-hand sides and 32,421 Jacobians, 4.3 of its
    4.6 s in CasADi's virtual machine).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from verify.resources import require
from verify.simulate import rosenbrock
from verify.simulate.compiled import PORTABLE_FLAGS, compile_external, compile_functions
from verify.simulate.loop import ClosedLoop
from verify.simulate.sliding import REFERENCE_WIDTH, SLIDING_SUBSTEPS

__all__ = [
    "CASADI",
    "CVODES_TOLERANCE",
    "MAX_CVODES_STEPS",
    "MAX_SUBSTEPS",
    "RK4",
    "RK4_LIMIT",
    "SAMPLES",
    "STABILITY",
    "STIFF",
    "STIFF_SUBSTEPS",
    "CvodesPath",
    "FastPath",
    "Functions",
    "Stepping",
    "sample_indices",
]

CASADI = threading.RLock()
"""Held while building or evaluating CasADi objects, so that only one thread does at a time."""

CVODES_TOLERANCE = 1e-10
"""Absolute and relative tolerance of the CVODES reference."""

MAX_CVODES_STEPS = 20_000
"""CVODES steps allowed per grid interval: a smooth 1 ms interval takes tens; a
discontinuous right-hand side (Remark 2's dead zone) can take unboundedly many,
and then the reference fails and says so instead of grinding on."""


RK4 = "RK4"
"""Name of classical RK4 in the integrator record."""

STIFF = rosenbrock.NAME
"""Name of the stiff method (RODAS3) in the integrator record."""


def _rk4_step(loop: ClosedLoop) -> ca.Function:
    """One RK4 step ``(x, uL, uR, [sL; sM; sR; t; h], p) -> x(t + h)``.

    Sign vectors of the sgn law are held at the step's selection
    (:meth:`~verify.simulate.loop.ClosedLoop.held`).
    """
    x = ca.SX.sym("x", loop.nx)
    u_left = ca.SX.sym("uL", loop.nu)
    u_right = ca.SX.sym("uR", loop.nu)
    stat = ca.SX.sym("stat", 3 * loop.ns + 2)
    p = ca.SX.sym("p")
    s_left, s_mid, s_right = (stat[i * loop.ns : (i + 1) * loop.ns] for i in range(3))
    t, h = stat[3 * loop.ns], stat[3 * loop.ns + 1]
    f, close = loop.held(t, x, u_left, p, s_left, s_right, h)
    u_mid = 0.5 * (u_left + u_right)
    k1 = f(t, x, u_left, p, s_left)
    k2 = f(t + h / 2, x + h / 2 * k1, u_mid, p, s_mid)
    k3 = f(t + h / 2, x + h / 2 * k2, u_mid, p, s_mid)
    k4 = f(t + h, x + h * k3, u_right, p, s_right)
    x_next = ca.cse(close(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
    return ca.Function("rk4", [x, u_left, u_right, stat, p], [x_next])


@dataclass(frozen=True)
class Stepping:
    """How a trial was integrated: the method (RK4 or RODAS3) and its steps per grid interval."""

    method: str
    substeps: int

    def halved(self) -> Stepping:
        """The same method at half the step (the half-step run's)."""
        return Stepping(self.method, 2 * self.substeps)


class Functions:
    """The compiled (or, without a C compiler, interpreted) functions of a closed loop.

    ``accumulate(x0, uL, uR, stat, p)`` runs ``steps`` RK4 steps;
    ``record(t, x, u, p, s)`` evaluates the outputs at ``steps + 1`` points;
    ``stiffness(t, x, u, p, s)`` the Jacobian bound at ``samples`` points;
    ``stiff_accumulate(x0, uL, uR, stat, p)`` runs ``steps`` RODAS3 steps,
    from a second library built on its first call (a loop that never needs
    it costs nothing more).  All arrays are in the (columns, rows) layout of
    :class:`verify.simulate.compiled.CompiledFunction`.

    Parameters
    ----------
    loop : ClosedLoop
    steps : int
        Grid intervals per trial.
    samples : int
        Points at which the stiffness is sampled per trial.
    stem : str
        Name prefix of the generated C file.
    compiled : bool
        Try to compile to C (default); False forces CasADi's virtual machine.
    """

    def __init__(
        self, loop: ClosedLoop, steps: int, samples: int, stem: str, compiled: bool = True
    ) -> None:
        self._loop, self._steps, self._stem, self._compiled = loop, steps, stem, compiled
        self._rk4 = _rk4_step(loop)
        accumulate = self._rk4.mapaccum("accumulate", steps)
        record = loop.outputs.map("record", "serial", steps + 1, [], [])
        stiffness = loop.stiffness.map("stiffness", "serial", samples, [], [])
        self._casadi = (accumulate, record, stiffness)
        native, how = compile_functions(self._casadi, stem) if compiled else (None, "not requested")
        self._native = native
        self.method = _described(RK4, native is not None, how)
        self._stiff_step: ca.Function | None = None
        self._stiff: tuple[ca.Function, list | None] | None = None
        self.stiff_method: str | None = None
        self.stiff_seconds = 0.0

    @property
    def native(self) -> bool:
        """Whether the functions run as compiled C (else in CasADi's virtual machine)."""
        return self._native is not None

    def _call(self, index: int, *inputs: np.ndarray) -> list[np.ndarray]:
        if self._native is not None:
            return self._native[index](*inputs)
        return _interpreted(self._casadi[index], inputs)

    def accumulate(self, *inputs: np.ndarray) -> np.ndarray:
        """States after each RK4 step, shape (steps, nx)."""
        return self._call(0, *inputs)[0]

    def record(self, *inputs: np.ndarray) -> np.ndarray:
        """Outputs at each point, shape (steps + 1, ny)."""
        return self._call(1, *inputs)[0]

    def stiffness(self, *inputs: np.ndarray) -> np.ndarray:
        """Jacobian bound at each sample point, shape (samples,)."""
        return self._call(2, *inputs)[0].ravel()

    def cost(self, method: str) -> int:
        """Operations of one step of ``method`` (CasADi's instruction count: deterministic)."""
        if method == RK4:
            return self._rk4.n_instructions()
        if self._stiff_step is None:
            self._stiff_step = rosenbrock.step(self._loop)
        return self._stiff_step.n_instructions()

    def stiff_accumulate(self, *inputs: np.ndarray) -> np.ndarray:
        """States after each RODAS3 step, shape (steps, nx); builds the library on first use."""
        self.prepare_stiff()
        function, native = self._stiff
        if native is not None:
            return native[0](*inputs)[0]
        return _interpreted(function, inputs)[0]

    def prepare_stiff(self) -> None:
        """Build (or load) the RODAS3 library, if not done yet."""
        with CASADI:
            if self._stiff is not None:
                return
            clock = time.perf_counter()
            self.cost(rosenbrock.NAME)
            function = self._stiff_step.mapaccum("accumulate_rodas3", self._steps)
            native, how = (
                compile_functions([function], f"{self._stem}-rodas3")
                if self._compiled
                else (None, "not requested")
            )
            self._stiff = (function, native)
            self.stiff_method = _described(rosenbrock.NAME, native is not None, how)
            self.stiff_seconds = time.perf_counter() - clock


def _interpreted(function: ca.Function, inputs) -> list[np.ndarray]:
    """``function`` in CasADi's virtual machine, in the (columns, rows) layout."""
    args = [
        np.reshape(np.asarray(v, dtype=float), (function.size2_in(i), function.size1_in(i))).T
        for i, v in enumerate(inputs)
    ]
    return [np.asarray(r).T.copy() for r in function.call(args)]


_METHODS = {
    RK4: RK4,
    STIFF: f"{rosenbrock.NAME} (Sandu et al. 1997: L-stable Rosenbrock, order 3)",
}


def _described(method: str, native: bool, how: str) -> str:
    name = _METHODS[method]
    if native:
        return f"{name}, compiled C ({how})"
    return f"{name}, CasADi virtual machine (no compiled C: {how})"


STABILITY = 2.5
"""Largest ``h ||J||_inf`` accepted: inside RK4's stability region, which reaches
2.785 on the negative real axis and 2.828 on the imaginary axis."""

MAX_SUBSTEPS = 64
"""Most RK4 steps per grid interval the stiffness control will take."""

RK4_LIMIT = 32
"""Most RK4 steps per grid interval the stiffness control takes before it weighs RODAS3.

Up to here RK4 runs as it always did: it resolves every mode of the loop
(``h |lambda| <= STABILITY``), which RODAS3 at the grid step would damp if
the mode oscillates, and its fourth-order error at the finer step is the
smaller one.  The bundled cases that are not stiff take at most 32
(tayebi-thm4; tayebi-thm3 16, tayebi-thm1 and tayebi-thm2 8), so all of them
run exactly as before.  Beyond it a trial runs RODAS3 when RK4's steps
would cost more than STIFF_SUBSTEPS RODAS3 steps (CasADi's instruction
counts: a RODAS3 step of the UR5's loop costs 2.95 RK4 steps) or when even
MAX_SUBSTEPS would leave RK4 outside its stability region."""

STIFF_SUBSTEPS = 4
"""RODAS3 steps per grid interval.

RODAS3 is linearly implicit: each stage takes one Newton-like step on the
linearization at the step's start.  It is stable at any step on a linear
stiff loop, but the bundled stiff loops are stiff through steep saturations
(Tayebi's sgn terms at eps = 0.05 under a growing deltahat, the stiction of
Bouakrif's friction on the UR5's light wrist), whose Jacobian changes within
a 1 ms step: there a step overshoots the saturation and the next one swings
back.  Measured on tayebi-thm2-panda (20 periods, RODAS3 from period 5): one
step per interval diverges in period 15, two leave a half-step deviation of
0.94, four 2.2e-4 with the positions within 1.3e-6 rad of CVODES."""

SAMPLES = 50
"""Points per trial at which the stiffness is sampled (evenly over the grid)."""


def sample_indices(steps: int) -> np.ndarray:
    """Grid indices at which the stiffness is sampled: about SAMPLES, evenly, ends included."""
    return np.unique(np.linspace(0, steps, SAMPLES).round().astype(int))


class FastPath:
    """Fixed steps over a trial, a whole number of them per grid interval: RK4, or RODAS3.

    :meth:`run` integrates with a given method and number of steps;
    :meth:`stable_run` chooses them.  RK4 takes the smallest power of two m
    with ``(dt / m) ||J||_inf <= STABILITY`` at the sampled points of the
    trial actually computed (and no divergence), starting from a hint, so the
    explicit method never runs outside its stability region where the
    closed loop is stiff (Tayebi's current-trial feedback
    ``phi Gamma phi^T qtildedot`` and the saturated sign terms are).  Where m
    would exceed :data:`RK4_LIMIT` and RK4 would cost more than RODAS3 (or
    would exceed :data:`MAX_SUBSTEPS`), the trial runs RODAS3 with
    :data:`STIFF_SUBSTEPS` steps per interval, and so do the trials after it
    (the choice only climbs, trial after trial, as m does).

    Parameters
    ----------
    loop : ClosedLoop
    times : numpy.ndarray
        The uniform grid, shape (N + 1,).
    functions : Functions
        Built for ``N`` steps and ``len(samples)`` stiffness samples.
    where : (str, str)
        The file and field that set the grid, named when a finer step
        would exceed the memory limit (:func:`verify.resources.require`).
    """

    def __init__(
        self,
        loop: ClosedLoop,
        times: np.ndarray,
        functions: Functions,
        where: tuple[str, str] = ("<simulation>", "simulation.dt"),
    ) -> None:
        self.where = where
        self.loop = loop
        self.times = times
        self.functions = functions
        self.steps = len(times) - 1
        self.dt = (times[-1] - times[0]) / self.steps
        self._tables: dict[tuple[str, int], np.ndarray] = {}
        self._weights: dict[int, tuple] = {}
        self.samples = sample_indices(self.steps)
        self._grid_signals = self._signals(times)
        self._p = np.empty(self.steps)
        t = ca.SX.sym("t")
        self._rates = ca.Function("rates", [t], [ca.jacobian(loop.signals(t), t)])

    def _signals(self, t: np.ndarray) -> np.ndarray:
        return np.asarray(self.loop.signals.map(len(t))(t[None, :])).T

    def _table(self, m: int, method: str = RK4) -> np.ndarray:
        """The per-step ``stat`` rows of ``method`` for m steps per grid interval.

        RK4's are the signals at the step's start, middle and end, the
        start time and the step; RODAS3's the signals at the start and the
        end, their time derivative at the start, the start time and the step.
        """
        key = (method, m)
        if key in self._tables:
            return self._tables[key]
        with CASADI:
            steps, ns = self.steps, self.loop.ns
            # what the finer step costs: the signals at three stage times, the inputs, the states
            width = 4 * ns + 5 + 2 * self.loop.nu + 2 * self.loop.nx
            what = f"{method} with {m} substeps per grid step (the stiffness control's choice)"
            require(8.0 * (m * steps + 1) * width, *self.where, what)
            h = self.dt / m
            fine = self.times[0] + h * np.arange(m * steps + 1)
            nodes = self._signals(fine)
            if method == RK4:
                columns = [nodes[:-1], self._signals(fine[:-1] + h / 2), nodes[1:]]
            else:
                rates = np.asarray(self._rates.map(m * steps)(fine[None, :-1])).T
                columns = [nodes[:-1], nodes[1:], rates]
            self._tables[key] = np.hstack([*columns, fine[:-1, None], np.full((m * steps, 1), h)])
        return self._tables[key]

    def prepare(self, stepping: Stepping) -> None:
        """Build what :meth:`run` with ``stepping`` needs that CasADi computes (its stage table)."""
        self._table(stepping.substeps, stepping.method)
        if stepping.method == STIFF:
            self.functions.prepare_stiff()

    def _fractions(self, m: int) -> tuple:
        """For fine step j: its grid interval j // m and how far into it it starts and ends."""
        if m not in self._weights:
            offset = np.arange(m * self.steps) % m
            index = np.arange(m * self.steps) // m
            self._weights[m] = (index, (offset / m)[:, None], ((offset + 1) / m)[:, None])
        return self._weights[m]

    def _inputs(self, U: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
        """Input at the left and right end of every step."""
        U = np.ascontiguousarray(U, dtype=float)
        if m == 1:
            # Views, no copy: rows 0..N-1 and 1..N of a C-contiguous array are contiguous.
            return U[:-1], (U[:-1] if self.loop.hold else U[1:])
        index, w_left, w_right = self._fractions(m)
        left = U[index]
        if self.loop.hold:
            return left, left
        slope = U[index + 1] - left
        return left + w_left * slope, left + w_right * slope

    def run(
        self, x0: np.ndarray, U: np.ndarray, draw: float, substeps: int = 1, method: str = RK4
    ) -> np.ndarray:
        """States on the grid, shape (N + 1, nx), from ``x0`` under the input ``U`` (N + 1, nu).

        ``method`` is :data:`RK4` or :data:`STIFF`, with ``substeps`` steps
        per grid interval.
        """
        steps, m = self.steps, substeps
        stat = self._table(m, method)
        u_left, u_right = self._inputs(U, m)
        accumulate = self.functions.accumulate if method == RK4 else self.functions.stiff_accumulate
        p = self._p[:steps]
        p.fill(draw)
        x = np.asarray(x0, dtype=float)
        if m == 1:
            return np.vstack([x[None, :], accumulate(x, u_left, u_right, stat, p)])
        chunks = []
        for chunk in range(m):
            rows = slice(chunk * steps, (chunk + 1) * steps)
            chunks.append(accumulate(x, u_left[rows], u_right[rows], stat[rows], p))
            x = chunks[-1][-1]
        # Fine state (i + 1) m - 1 is grid point i + 1.
        return np.vstack([np.asarray(x0, dtype=float)[None, :], np.vstack(chunks)[m - 1 :: m]])

    def stiffness(self, X: np.ndarray, U: np.ndarray, draw: float) -> float:
        """Largest sampled ``||J||_inf`` along the grid states ``X`` under ``U``."""
        i = self.samples
        values = self.functions.stiffness(
            self.times[i], X[i], U[i], np.full(len(i), draw), self._grid_signals[i]
        )
        with np.errstate(invalid="ignore"):
            return float(np.nanmax(values)) if np.isfinite(values).any() else np.inf

    def needed(self, rho: float) -> int:
        """Smallest power of two m with ``(dt / m) rho <= STABILITY`` (capped)."""
        if not np.isfinite(rho):
            return MAX_SUBSTEPS
        m = 1
        while m < MAX_SUBSTEPS and self.dt / m * rho > STABILITY:
            m *= 2
        return m

    def prefers_stiff(self, m: int, rho: float, limit: int = RK4_LIMIT) -> bool:
        """Whether RODAS3 replaces RK4 that needs m steps per interval where ``||J||_inf = rho``.

        Only above ``limit`` RK4 steps; then when those cost more than
        STIFF_SUBSTEPS RODAS3 steps, or when RK4 would be unstable even at
        MAX_SUBSTEPS (an infinite or NaN rho, from a diverged run, counts as
        such).
        """
        if m <= limit:
            return False
        beyond_cap = not self.dt / MAX_SUBSTEPS * rho <= STABILITY
        rk4 = m * self.functions.cost(RK4)
        return beyond_cap or rk4 > STIFF_SUBSTEPS * self.functions.cost(STIFF)

    def stable_run(
        self, x0: np.ndarray, U: np.ndarray, draw: float, hint: Stepping, bad, floor: int = 1
    ) -> tuple[np.ndarray, Stepping, float]:
        """Integrate with the method and the fewest steps that keep it stable.

        RK4 climbs from ``max(hint.substeps, floor)`` as the class says; when
        it would climb past ``max(RK4_LIMIT, floor)`` to steps that
        :meth:`prefers_stiff`, the trial runs RODAS3 instead.  When the
        stiffness at the trial's first state alone already asks for that,
        RODAS3 runs straight away: every sampled stiffness of the trial is
        at least that one (the first grid point is a sample), so RK4 would
        get there anyway, and skipping the runs that must be rejected
        changes no result.  Should RODAS3 diverge, RK4 runs at
        MAX_SUBSTEPS, as it did before RODAS3 existed (and the next trials
        with it): the stiff method never turns a finished run into a
        diverged one.

        Parameters
        ----------
        x0, U, draw
            As for :meth:`run`.
        hint : Stepping
            What the previous trial took.
        bad : callable
            ``bad(X) -> bool``: whether the states diverged.
        floor : int
            Fewest RK4 steps per interval (the caller's ``substeps``; at least
            :data:`~verify.simulate.sliding.SLIDING_SUBSTEPS` for a loop with
            the sgn law's set-valued signs, whose error the stiffness does not see).

        Returns
        -------
        (numpy.ndarray, Stepping, float)
            The grid states, the method and steps used and the sampled stiffness.
        """
        if self.loop.selection is not None:
            floor = max(floor, SLIDING_SUBSTEPS)
        limit = max(RK4_LIMIT, floor)
        m = max(hint.substeps, floor)
        stiff = hint.method == STIFF or self._stiff_from_start(x0, U, draw, m, limit)
        while True:
            if stiff:
                X = self.run(x0, U, draw, STIFF_SUBSTEPS, STIFF)
                if not bad(X):
                    return X, Stepping(STIFF, STIFF_SUBSTEPS), self.stiffness(X, U, draw)
                # RODAS3 diverged: RK4 at its cap, as before RODAS3 existed, has the last word
                stiff, m = False, max(m, MAX_SUBSTEPS)
            X = self.run(x0, U, draw, m)
            diverged = bad(X)
            rho = self.stiffness(X, U, draw) if not diverged else np.inf
            if m >= MAX_SUBSTEPS or (not diverged and self.needed(rho) <= m):
                return X, Stepping(RK4, m), rho
            # A diverged run says nothing about the stiffness of the true motion: halve the step.
            m = 2 * m if diverged else max(self.needed(rho), 2 * m)
            stiff = self.prefers_stiff(m, rho, limit)

    def _stiff_from_start(self, x0, U, draw, m: int, limit: int) -> bool:
        """Whether the stiffness at the first grid point alone makes the trial a RODAS3 one."""
        count = len(self.samples)

        def first(row: np.ndarray) -> np.ndarray:
            return np.repeat(np.asarray(row, dtype=float)[None, :], count, axis=0)

        values = self.functions.stiffness(
            np.full(count, self.times[0]),
            first(x0),
            first(U[0]),
            np.full(count, draw),
            first(self._grid_signals[0]),
        )
        rho = float(values[0])
        if np.isnan(rho):
            # the runs' nanmax would pass over it: no shortcut
            return False
        needed = self.needed(rho)
        return needed > m and self.prefers_stiff(needed, rho, limit)

    def record(self, X: np.ndarray, U: np.ndarray, draw: float) -> np.ndarray:
        """The loop's outputs at the grid points, shape (N + 1, ny)."""
        p = np.full(len(self.times), draw)
        return self.functions.record(self.times, X, U, p, self._grid_signals)


class CvodesPath:
    """CVODES over a trial with the same input interpretation as :class:`FastPath`.

    The trial is integrated in segments of ``segment`` grid intervals: within
    a segment the input enters as CasADi piecewise-constant controls (its
    value and slope on each grid interval), which CVODES's error control
    handles where the input only bends; a new segment starts a fresh CVODES
    integration from the state the previous one reached.  A held input
    (HRCL) jumps at its sampling instants, where a running CVODES would step
    across the jump, so such loops restart there.  Restarts are not free:
    each integration's error is bounded by the tolerances separately, so
    they accumulate over the restarts.

    Parameters
    ----------
    loop, times
        As for :class:`FastPath`.
    tolerance : float
        CVODES ``abstol`` and ``reltol``.
    segment : int, optional
        Grid intervals per CVODES integration; must divide N (default N).
    stem : str
        Name prefix of the generated C file.
    compiled : bool
        Compile the right-hand side and its Jacobian to C (default); False
        (or no working C compiler) evaluates them in CasADi's virtual machine.
    """

    def __init__(
        self,
        loop: ClosedLoop,
        times: np.ndarray,
        tolerance: float = CVODES_TOLERANCE,
        segment: int | None = None,
        stem: str = "cvodes",
        compiled: bool = True,
    ) -> None:
        self.loop = loop
        self.times = times
        self.tolerance = tolerance
        steps = len(times) - 1
        segment = steps if segment is None else segment
        if steps % segment:
            raise ValueError(f"segment {segment} does not divide the {steps} grid intervals")
        self.segment = segment
        dt = (times[-1] - times[0]) / steps
        nu = loop.nu
        x = ca.SX.sym("x", loop.nx)
        local = ca.SX.sym("t")
        p = ca.SX.sym("p", 2)
        control = ca.SX.sym("u", 2 * nu + 1)
        draw, start = p[0], p[1]
        u_left, u_right, t_left = control[:nu], control[nu : 2 * nu], control[2 * nu]
        t = start + local
        u = u_left + (t - t_left) / dt * (u_right - u_left)
        # the sgn law's discontinuity stops CVODES on a sliding mode: it integrates the
        # narrow regularisation instead (verify.simulate.sliding, "What CVODES does")
        ode = (loop.reference or loop.f)(t, x, u, draw, loop.signals(t))
        dae, how = _cvodes_dae({"t": local, "x": x, "p": p, "u": control}, ode, stem, compiled)
        piece = ca.integrator(
            "piece",
            "cvodes",
            dae,
            0.0,
            [dt * (i + 1) for i in range(segment)],
            {"abstol": tolerance, "reltol": tolerance, "max_num_steps": MAX_CVODES_STEPS},
        )
        self._trial = piece.mapaccum("reference", steps // segment)
        restarts = "" if segment == steps else f", restarted every {segment} grid intervals"
        regularised = (
            ""
            if loop.reference is None
            else f", the sgn law's signs regularised as x_i / max({REFERENCE_WIDTH:g}, |x_i|)"
        )
        self.method = f"CVODES (abstol = reltol = {tolerance:g}){restarts}{regularised}, {how}"

    def run(self, x0: np.ndarray, U: np.ndarray, draw: float) -> np.ndarray:
        """States on the grid, shape (N + 1, nx).

        Raises
        ------
        RuntimeError
            When CVODES fails (CasADi's error is passed on).
        """
        steps = len(self.times) - 1
        right = U[:-1] if self.loop.hold else U[1:]
        control = np.hstack([U[:-1], right, self.times[:-1, None]]).T
        starts = self.times[: -1 : self.segment]
        p = np.vstack([np.full(len(starts), draw), starts])
        with CASADI:
            states = np.asarray(self._trial(x0=x0, p=p, u=control)["xf"]).T
        return np.vstack([np.asarray(x0, dtype=float)[None, :], states.reshape(steps, -1)])


def _cvodes_dae(
    inputs: dict[str, ca.SX], ode: ca.SX, stem: str, compiled: bool
) -> tuple[dict, str]:
    """The DAE dictionary CVODES integrates, and how its right-hand side is evaluated.

    ``inputs`` are the SX symbols t, x, p and u of the right-hand side
    ``ode``.  Compiled, that function and its Jacobian (all input blocks, as
    ``Function.jacobian`` defines it: CasADi takes the x block for CVODES's
    Newton matrix) become one external library, called from an MX
    expression of the same inputs; otherwise CVODES gets the SX expression.
    """
    rhs = ca.Function("cvodes_rhs", list(inputs.values()), [ode], list(inputs), ["ode"])
    external, how = (
        compile_external([rhs, rhs.jacobian()], f"{stem}-cvodes", PORTABLE_FLAGS)
        if compiled
        else (None, "not requested")
    )
    if external is None:
        how = f"right-hand side in CasADi's virtual machine (no compiled C: {how})"
        return {**inputs, "ode": ode}, how
    symbols = {name: ca.MX.sym(name, value.sparsity()) for name, value in inputs.items()}
    dae = {**symbols, "ode": external(*symbols.values())}
    return dae, f"right-hand side and Jacobian compiled C ({how})"
