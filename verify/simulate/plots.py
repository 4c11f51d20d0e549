"""Figures of a simulation, after the papers' (PNG and SVG, Agg backend).

* ``positions`` and ``velocities``: desired and actual joint positions and
  velocities at the first and the last trial (Bouakrif et al. Figs. 1-6
  and 10-15);
* ``position-errors``: the position error of every joint at the first and
  the last trial (Bouakrif et al. Figs. 7-9);
* ``error-sup``: sup-norm of the position error against the trial number
  (Tayebi Figs. 1-4);
* ``lyapunov``: the theorem's Lyapunov-like sequence, rises beyond the
  tolerance marked;
* for the laws run period after period (Sadegh et al.): ``errors-over-time``,
  the position error, the auxiliary velocity error e_v and, for the
  repetitive laws, the feedforward estimation error w_r - what_r of every
  axis over all periods (Sadegh et al. Figs. 3-8).

Figures are drawn with matplotlib's object-oriented API on the Agg canvas,
so plotting never changes pyplot's global backend.  :func:`plot` writes each
figure as PNG and SVG files (text drawn as paths, so a file shows the same
anywhere); :func:`figures` returns the figures themselves, which the report
draws once, as SVG only.
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from verify.atomic import SHARED, atomic_write, check_folder
from verify.errors import InputError
from verify.simulate.result import SimulationResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["SAVE_OPTIONS", "figures", "plot"]


# Margins and gaps of the grid of axes, inches: room for the suptitle and an axes title
# above, tick labels and an axis label below and left of each axes.  Fixed margins instead
# of matplotlib's constrained layout, which measures every text again at every save and
# took half the time of drawing the figures.  The suptitle (a case's title can be long) is
# wrapped to the figure's width, each further line adding its height above the axes; what
# still sticks out (the tick labels "6 x 10^-11" of a log axis, wider than the margin, put
# the axis label off the canvas) is kept by saving the drawing's tight bounding box.
_LEFT, _RIGHT, _TOP, _BOTTOM = 0.85, 0.2, 0.65, 0.5
# the rows share their time axis, labelled under the bottom one only: no tick labels between rows
_ROW_GAP, _COLUMN_GAP = 0.5, 0.85
_TITLE_CHARACTERS = 12  # per inch of the figure's width, a 10 pt DejaVu Sans line
_TITLE_LINE = 0.2  # inches
_DECADE = 10.0  # the least ratio of largest to smallest value drawn on a log axis

SAVE_OPTIONS = {"bbox_inches": "tight", "pad_inches": 0.08}
"""Options of every ``savefig`` of these figures (here and in the report)."""


def _figure(rows: int, cols: int, title: str) -> tuple[Figure, np.ndarray]:
    width = 5.0 * cols if cols > 1 else 8.0
    lines = textwrap.wrap(title, width=int(width * _TITLE_CHARACTERS)) or [""]
    extra = _TITLE_LINE * (len(lines) - 1)
    height = 2.4 * rows + 0.8 + extra
    axes_height = (height - _TOP - extra - _BOTTOM - _ROW_GAP * (rows - 1)) / rows
    axes_width = (width - _LEFT - _RIGHT - _COLUMN_GAP * (cols - 1)) / cols
    # imported here: a report whose figures are in the user's cache draws none, and
    # matplotlib's import (0.3 s) would delay the simulation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height))
    FigureCanvasAgg(figure)
    grid = {
        "left": _LEFT / width,
        "right": 1 - _RIGHT / width,
        "top": 1 - (_TOP + extra) / height,
        "bottom": _BOTTOM / height,
        "hspace": _ROW_GAP / axes_height,
        "wspace": _COLUMN_GAP / axes_width,
    }
    # a shared time axis is labelled below the bottom row only: the rows above would repeat
    # the same ticks (60 of the 200 texts of a six-joint figure, which the PDF draws one by one)
    axes = np.asarray(figure.subplots(rows, cols, squeeze=False, sharex=True, gridspec_kw=grid))
    figure.suptitle("\n".join(lines), fontsize="medium")
    return figure, axes


def _joint(name: str) -> str:
    """``joint q1`` for a model's coordinate, but a URDF's ``joint1`` or ``elbow_joint`` as
    it is (not ``joint joint1``)."""
    return name if "joint" in name.lower() else f"joint {name}"


def _integer_ticks():
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(integer=True)


def _save(figure: Figure, folder: Path, stem: str) -> list[Path]:
    paths = []
    for suffix in ("png", "svg"):
        path = folder / f"{stem}.{suffix}"
        atomic_write(
            path,
            lambda stream: figure.savefig(stream, format=suffix, dpi=120, **SAVE_OPTIONS),  # noqa: B023
            mode=SHARED,
            field="--plots",
        )
        paths.append(path)
    return paths


def _trials_compared(result: SimulationResult, actual: str, desired: str, unit: str, what: str):
    first, last = result.trials[0], result.trials[-1]
    shown = [first] if first is last else [first, last]
    n = len(result.joints)
    plural = {"position": "positions", "velocity": "velocities"}.get(what, what)
    figure, axes = _figure(n, len(shown), f"{result.title}: {plural}, first and last trial")
    for col, trial in enumerate(shown):
        for i in range(n):
            ax = axes[i, col]
            ax.plot(result.times, trial.signals[desired][:, i], "k--", label="desired")
            ax.plot(result.times, trial.signals[actual][:, i], "C0", label="actual")
            ax.set_title(f"{what} of {_joint(result.joints[i])}, trial k = {trial.k}")
            ax.set_ylabel(f"{what} [{unit}]")
    _label_shared(axes)
    return figure


def _label_shared(axes: np.ndarray, legend: bool = True) -> None:
    """The time label under the bottom row, and one legend, in the first axes: every axes
    draws the same lines in the same styles, so a legend in each would say the same."""
    for ax in axes[-1]:
        ax.set_xlabel("time t [s]")
    if legend:
        axes[0, 0].legend(loc="best", fontsize="small")


_NOISE = 10.0
"""Errors within this factor of the integrator's own position error estimate are noise."""


def _noise_note(result: SimulationResult, largest: float) -> str:
    """A sentence for a plot of position errors no larger than the integrator's error.

    DCCL's errors on the SCARA stay about 1e-11 rad: what the plot then shows is the
    numerical error of the integration (estimated by the half-step run and the CVODES
    check), not the law's tracking, and a reader must be told.
    """
    estimates = [
        result.integrator.get(key)
        for key in ("half_step_position_deviation", "cvodes_position_deviation")
    ]
    estimate = max((e for e in estimates if e is not None), default=None)
    if estimate is None or not largest <= _NOISE * estimate:
        return ""
    return (
        f" (numerical noise: the largest error, {largest:.3g} rad, is within {_NOISE:g} times "
        f"the integrator's error estimate {estimate:.3g} rad)"
    )


def _errors(result: SimulationResult):
    first, last = result.trials[0], result.trials[-1]
    n = len(result.joints)
    largest = max(float(np.abs(t.signals["q_d"] - t.signals["q"]).max()) for t in (first, last))
    title = f"{result.title}: position errors, first and last trial"
    figure, axes = _figure(n, 1, title + _noise_note(result, largest))
    for i in range(n):
        ax = axes[i, 0]
        for trial, style in ((first, "C3"), (last, "C0")):
            error = trial.signals["q_d"][:, i] - trial.signals["q"][:, i]
            ax.plot(result.times, error, style, label=f"k = {trial.k}")
        ax.set_title(f"position error of {_joint(result.joints[i])}")
        ax.set_ylabel("q_d - q [rad]")
    _label_shared(axes)
    return figure


def _error_sup(result: SimulationResult):
    figure, axes = _figure(1, 1, result.title)
    ax = axes[0, 0]
    ks = [t.k for t in result.trials]
    sup = result.error_sup()
    for i, name in enumerate(result.joints):
        ax.semilogy(ks, sup[:, i], "o-", label=_joint(name))
    ax.set_xlabel("trial k")
    ax.xaxis.set_major_locator(_integer_ticks())
    ax.set_ylabel("sup_t |q_d - q| [rad]")
    ax.set_title("sup-norm of the tracking error against the trial")
    # beside the axes, not in them: the curves of six or seven joints fill the axes, and
    # "best" then covers some (the saved bounding box takes the legend in)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return figure


def _lyapunov(result: SimulationResult):
    figure, axes = _figure(1, 1, result.title)
    ax = axes[0, 0]
    ks = np.array([t.k for t in result.trials])
    values = result.lyapunov
    # a log axis over less than a decade labels its minor ticks, each with the same leading
    # digits (eight labels "5.30375 x 10^-18" for sadegh-scara): the linear axis shows the
    # differences, against an offset
    label = f"Lyapunov-like value [{result.lyapunov_unit}]"
    if np.all(values > 0) and values.max() >= _DECADE * values.min():
        ax.set_yscale("log")
    elif values.max() - values.min() < 1e-3 * np.abs(values).max():
        # the axis would read "1e-24+5.3037e-18" (a scale and an offset in one corner text):
        # the differences from the first value are drawn, and that value is in the label
        label = f"V_k - V_1 [{result.lyapunov_unit}], V_1 = {values[0]:.6g}"
        values = values - values[0]
    ax.plot(ks, values, "o-", label=result.equations)
    rises = [item["k"] for item in result.increases if item["significant"]]
    if rises:
        ax.plot(
            rises,
            values[np.array(rises) - 1],
            "rx",
            markersize=10,
            label="rise beyond the error estimates",
        )
    ax.set_xlabel("trial k")
    ax.xaxis.set_major_locator(_integer_ticks())
    ax.set_ylabel(label)
    ax.set_title(f"Lyapunov-like sequence ({result.verdict})")
    ax.legend(loc="best", fontsize="small")
    return figure


def _over_time(result: SimulationResult):
    T = result.times[-1]
    rows = [("position error e = x_p - x_d", "rad", lambda s: s["q"] - s["q_d"])]
    rows.append(("auxiliary velocity error e_v", "rad/s", lambda s: s["ev"]))
    if "w_error" in result.trials[0].signals:
        rows.append(("feedforward error w_r - what_r", "N m", lambda s: -s["w_error"]))
    n = len(result.joints)
    largest = max(float(np.abs(t.signals["q"] - t.signals["q_d"]).max()) for t in result.trials)
    title = f"{result.title}: errors over {len(result.trials)} periods"
    title += _noise_note(result, largest)
    figure, axes = _figure(len(rows), n, title)
    for r, (label, unit, signal) in enumerate(rows):
        for i in range(n):
            ax = axes[r, i]
            for trial in result.trials:
                t = (trial.k - 1) * T + result.times
                ax.plot(t, signal(trial.signals)[:, i], "C0", linewidth=0.8)
            ax.set_title(f"axis {result.joints[i]}: {label}")
            ax.set_ylabel(f"[{unit}]")
    _label_shared(axes, legend=False)
    return figure


def figures(result: SimulationResult) -> dict[str, Figure]:
    """The figures of a simulation by name, in the order described above (none without trials).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    dict of str to matplotlib.figure.Figure
    """
    if not result.trials:
        return {}
    drawn = {
        "positions": _trials_compared(result, "q", "q_d", "rad", "position"),
        "velocities": _trials_compared(result, "qd", "qd_d", "rad/s", "velocity"),
        "position-errors": _errors(result),
        "error-sup": _error_sup(result),
        "lyapunov": _lyapunov(result),
    }
    if "ev" in result.trials[0].signals:
        drawn["errors-over-time"] = _over_time(result)
    return drawn


def plot(result: SimulationResult, folder: str | os.PathLike[str]) -> list[Path]:
    """Draw the figures of a simulation into ``folder`` (created if needed), each atomically.

    Parameters
    ----------
    result : SimulationResult
    folder : path

    Returns
    -------
    list of pathlib.Path
        The PNG and SVG files written (none when no trial completed).
    """
    folder = Path(folder)
    check_folder(folder, field="--plots", parents=True)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(folder), "--plots", f"cannot create: {exc.strerror}") from None
    stem = f"{result.case}-{result.scheme}"
    paths = []
    for name, figure in figures(result).items():
        paths.extend(_save(figure, folder, f"{stem}-{name}"))
    return paths
