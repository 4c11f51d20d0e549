"""Progress of a long command on stderr: a bar on a terminal, one line per stage otherwise.

A command that may run for more than a couple of seconds (bounds, check,
tune, region, simulate, report) tells the user what it is doing.  It names
its *stages* (``progress.stage("simulate doilc")``) and, within a stage,
reports how far it is (``progress.update(fraction, detail)``).

* On a terminal the stage, a bar and the detail are redrawn in place on
  one line (at most ten times a second: the bounds engine reports after
  every box), and the line is erased when the command is done.
* Anywhere else (a log file, a pipe, CI) each stage is one line,
  ``verify: <stage>``, written once the stage is under way (its first
  report of progress, the next stage, or the end of the command); the
  fractions are not printed, so a log holds one line per stage.  A stage
  that ends in an error before any of that writes nothing, so that bad
  input found at the start of a stage is the one line of its error.
* ``quiet=True`` (``--quiet``) writes nothing at all.

The object is also the callback the stages below take, so it can be passed
as is: ``progress(name, fraction, gap[, boxes])`` is the bounds engine's
(:data:`verify.bounds.problem.ProgressCallback`; each constant is a stage)
and :meth:`Progress.trials` is the simulator's ``progress(k, total)``.
Only what is shown depends on the clock, never what is computed.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any, TextIO

__all__ = ["Progress", "Relay"]

BAR = 30
"""Characters of the bar."""

REDRAW = 0.1
"""Least seconds between two redraws of the terminal line (the last state is always drawn)."""


class Progress:
    """Stages and a bar on a stream (default stderr).

    Parameters
    ----------
    stream : text stream, optional
        Default ``sys.stderr``.
    quiet : bool
        Write nothing.
    terminal : bool, optional
        Draw the bar (default: when ``stream`` is a terminal).
    """

    def __init__(
        self, stream: TextIO | None = None, *, quiet: bool = False, terminal: bool | None = None
    ) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.quiet = quiet
        if terminal is None:
            isatty = getattr(self.stream, "isatty", None)
            terminal = bool(isatty and isatty())
        self.terminal = terminal and not quiet
        self.current: str | None = None
        self._pending: str | None = None  # a stage line not yet written (off a terminal)
        self._width = 0
        self._drawn_at = -float("inf")

    def stage(self, name: str) -> None:
        """Start the stage ``name`` (nothing happens when it is the current one)."""
        if self.quiet or name == self.current:
            return
        self._write_pending()
        self.current = name
        if self.terminal:
            self._draw(f"{name} ...", force=True)
        else:
            self._pending = name

    def update(self, fraction: float, detail: str = "") -> None:
        """How far the current stage is (0 to 1), with a short detail; drawn on a terminal only."""
        self._write_pending()
        if not self.terminal or self.current is None:
            return
        fraction = min(max(float(fraction), 0.0), 1.0)
        filled = int(BAR * fraction)
        bar = "#" * filled + "." * (BAR - filled)
        text = f"{self.current} [{bar}] {100 * fraction:5.1f}%"
        self._draw(f"{text}  {detail}" if detail else text, force=fraction >= 1.0)

    def __call__(self, name: str, fraction: float, gap: float, boxes: int | None = None) -> None:
        """The bounds engine's callback: constant ``name`` is ``fraction`` done at ``gap``."""
        self.stage(f"bound {name}")
        detail = f"gap {gap:.2e}" + (f", {boxes} boxes" if boxes is not None else "")
        self.update(fraction, detail)

    def trials(self, k: int, total: int) -> None:
        """The simulator's callback: trial ``k`` of ``total`` is done."""
        self.update(k / total if total else 1.0, f"trial {k}/{total}")

    def close(self, failed: bool = False) -> None:
        """End the current stage; on a terminal, erase the line.

        ``failed``: the stage ended in an error, and its line is not written
        if it was not yet (off a terminal).
        """
        if not failed:
            self._write_pending()
        self._pending = None
        if self.terminal and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
            self._width = 0
        self.current = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: object, *exc: object) -> None:
        self.close(failed=kind is not None)

    def _write_pending(self) -> None:
        if self._pending is not None:
            self.stream.write(f"verify: {self._pending}\n")
            self.stream.flush()
            self._pending = None

    def _draw(self, text: str, *, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._drawn_at < REDRAW:
            return
        self._drawn_at = now
        padding = " " * max(self._width - len(text), 0)
        self.stream.write(f"\r{text}{padding}")
        self.stream.flush()
        self._width = len(text)


class Relay(Progress):
    """The progress of work in another process: each stage, and the bar at most every REDRAW
    seconds, put on a queue as ``("stage", pid, name)`` and ``("update", pid, fraction,
    detail)`` for the process that shows them.

    Parameters
    ----------
    queue : multiprocessing queue
        Any object with ``put``.
    """

    def __init__(self, queue: Any) -> None:
        super().__init__(quiet=True)
        self.queue = queue
        self._sent = -float("inf")

    def stage(self, name: str) -> None:
        if name != self.current:
            self.current = name
            self.queue.put(("stage", os.getpid(), name))

    def update(self, fraction: float, detail: str = "") -> None:
        now = time.monotonic()
        if fraction >= 1.0 or now - self._sent >= REDRAW:
            self._sent = now
            self.queue.put(("update", os.getpid(), float(fraction), detail))
